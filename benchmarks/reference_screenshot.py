"""The user guide's picture of a traced reference: a photo from ../shared/media under the
sketch with the key Trace Pose made from it (needs the video extra).

    xvfb-run -a .venv-video/bin/python -m benchmarks.reference_screenshot [PHOTO] [-o PNG]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_PHOTO = ROOT.parent / "shared" / "media" / "p03_warrior_lunge_arms_out.jpg"
DEFAULT_OUT = ROOT / "docs" / "images" / "reference_traced.png"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("photo", nargs="?", type=Path, default=DEFAULT_PHOTO)
    parser.add_argument("-o", "--output", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)

    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication

    from stickanimator.document.document import ProjectDocument
    from stickanimator.ui.main_window import MainWindow

    app = QApplication.instance() or QApplication(sys.argv[:1])
    with tempfile.TemporaryDirectory() as folder:
        settings = QSettings(str(Path(folder) / "s.ini"), QSettings.Format.IniFormat)
        window = MainWindow(settings)
        window.resize(1400, 860)
        window.show()
        window.set_document(ProjectDocument(autosave_dir=Path(folder) / "autosave"))
        window.ask_reference_path = lambda: str(args.photo)
        window.named_actions["load_reference"].trigger()
        window.doc.set_reference_placement(opacity=0.6)
        window.named_actions["trace_pose"].trigger()
        for _ in range(20):
            app.processEvents()
        print(window.statusBar().currentMessage())
        for _ in range(20):
            app.processEvents()
        from PySide6.QtCore import Qt

        rect = window.reference.layer.item.sceneBoundingRect()
        window.sketch.fitInView(rect, Qt.AspectRatioMode.KeepAspectRatio)
        app.processEvents()
        image = window.sketch.grab()
        args.output.parent.mkdir(parents=True, exist_ok=True)
        image.save(str(args.output))
        print(f"saved {args.output} ({image.width()}x{image.height()})")
        window.doc.autosave.discard()
        window.doc.undo_stack.setClean()
        window.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
