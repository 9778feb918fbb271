"""Render the app icon (resources/icons/stickanimator.svg) to the PNG sizes desktops look for:
resources/icons/png/stickanimator-N.png for N in ICON_SIZES. The SVG is the source; run this
after changing it and commit the PNGs:

    python packaging/make_icons.py
"""

from __future__ import annotations

import sys
from pathlib import Path

ICONS = Path(__file__).resolve().parents[1] / "resources" / "icons"
#: the hicolor theme's usual sizes, 16 to 512 pixels
ICON_SIZES = (16, 22, 24, 32, 48, 64, 128, 256, 512)


def main() -> int:
    from PySide6.QtCore import Qt
    from PySide6.QtGui import QGuiApplication, QImage, QPainter
    from PySide6.QtSvg import QSvgRenderer

    # QPainter on images needs a GUI application; no screen is needed
    app = QGuiApplication.instance() or QGuiApplication(["make_icons", "-platform", "offscreen"])
    renderer = QSvgRenderer(str(ICONS / "stickanimator.svg"))
    if not renderer.isValid():
        print(f"cannot read {ICONS / 'stickanimator.svg'}", file=sys.stderr)
        return 1
    out = ICONS / "png"
    out.mkdir(exist_ok=True)
    for size in ICON_SIZES:
        image = QImage(size, size, QImage.Format.Format_ARGB32)
        image.fill(Qt.GlobalColor.transparent)
        painter = QPainter(image)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        renderer.render(painter)
        painter.end()
        if not image.save(str(out / f"stickanimator-{size}.png")):
            print(f"cannot write {out}", file=sys.stderr)
            return 1
    app.quit()
    print(f"wrote {len(ICON_SIZES)} PNG icons to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
