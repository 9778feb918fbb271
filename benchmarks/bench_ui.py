"""Figures for the desktop app (docs/performance-ui.md). Run on demand, never as a timed test:

    xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/bench_ui.py

1. start-up: a fresh process per run, from spawning it to the main window's first expose
   (and to the document being ready), median of several runs;
2. dragging a point: the mouse moves at 120 Hz for 3 s over a 6-second project on the default
   avatar; how many times per second the sketch and the avatar view repaint with a new pose;
   then the same FK drag of the hand, and a drag of the root handle, on a 10-minute project
   with 120 keys (the wave's keys repeated, a key every 150 frames);
3. playback: the same project played for 3 s; frames shown per second against its fps.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STARTUP_CHILD = r"""
import json, sys, time
from PySide6.QtCore import QEvent, QObject, QTimer
from PySide6.QtGui import QWindow
from stickanimator import app

result = {}

class Watch(QObject):
    def eventFilter(self, obj, event):
        if event.type() == QEvent.Type.Expose and "shown" not in result:
            if isinstance(obj, QWindow) and obj.isExposed():
                result["shown"] = time.time()
        return False

qapp = app.create_application(sys.argv)
watch = Watch()
qapp.installEventFilter(watch)

def ready_check():
    windows = [w for w in qapp.topLevelWidgets() if getattr(w, "doc", None) is not None]
    if windows and "ready" not in result:
        result["ready"] = time.time()
        print(json.dumps(result), flush=True)
        qapp.quit()
    else:
        QTimer.singleShot(5, ready_check)

QTimer.singleShot(0, ready_check)
sys.exit(app.run_app(sys.argv))
"""


def bench_startup(runs: int = 5) -> dict:
    shown, ready = [], []
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(
            os.environ,
            XDG_CONFIG_HOME=f"{tmp}/config",
            XDG_DATA_HOME=f"{tmp}/data",
            XDG_STATE_HOME=f"{tmp}/state",
            STICKANIMATOR_AUTOSAVE_DIR=f"{tmp}/autosave",
        )
        for _ in range(runs):
            start = time.time()
            done = subprocess.run(
                [sys.executable, "-c", STARTUP_CHILD],
                capture_output=True,
                text=True,
                env=env,
                timeout=120,
            )
            line = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
            if done.returncode != 0 or not line:
                raise RuntimeError(f"start-up run failed:\n{done.stdout}\n{done.stderr}")
            result = json.loads(line[-1])
            shown.append(result["shown"] - start)
            ready.append(result["ready"] - start)
    return {
        "window_shown_s": statistics.median(shown),
        "window_shown_max_s": max(shown),
        "document_ready_s": statistics.median(ready),
        "runs": runs,
    }


def _long_keys(keys: dict, count: int = 120, gap: int = 150) -> dict:
    """`count` keys `gap` frames apart, cycling through the given keys' poses."""
    poses = [keys[f] for f in sorted(keys)]
    return {i * gap: poses[i % len(poses)] for i in range(count)}


def _window(tmp: str, minutes: float = 0.1):
    """A shown main window on a copy of the wave example: 6 seconds with its own keys, or
    `minutes` long with 120 keys."""
    from PySide6.QtCore import QSettings

    from stickanimator.app import create_application
    from stickanimator.core.project import Project, Settings
    from stickanimator.document.document import ProjectDocument
    from stickanimator.io.stickfile import read_project, write_project
    from stickanimator.resources import resource_path
    from stickanimator.ui.main_window import MainWindow

    qapp = create_application(sys.argv)
    wave = read_project(resource_path("examples", "wave.stick"))
    frames = round(minutes * 60 * 30)
    keys = wave.keys if frames <= 180 else _long_keys(wave.keys)
    path = Path(tmp) / f"{frames}-frames.stick"
    write_project(Project(settings=Settings(fps=30, duration_frames=frames), keys=keys), path)
    window = MainWindow(QSettings(f"{tmp}/settings.ini", QSettings.Format.IniFormat))
    window.resize(1400, 860)
    window.show()
    window.set_document(ProjectDocument(autosave_dir=f"{tmp}/autosave"))
    window.files.open_path(path, ask=False)
    for _ in range(20):
        qapp.processEvents()
        time.sleep(0.01)
    return qapp, window


def _run_for(qapp, seconds: float) -> None:
    """Run the event loop for `seconds` (a local loop: QApplication.quit would close the
    windows)."""
    from PySide6.QtCore import QEventLoop, QTimer

    loop = QEventLoop()
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec()


def bench_drag(qapp, window, seconds: float = 3.0, frame: int = 14, point=("left_arm", 4)) -> dict:
    import numpy as np
    from PySide6.QtCore import QPoint, Qt, QTimer
    from PySide6.QtTest import QTest

    from stickanimator.core.pose import PART_INDEX
    from stickanimator.ui.geometry import scene_from_canvas

    sketch, avatar = window.sketch, window.avatar_view
    window.state.set_frame(frame)
    qapp.processEvents()
    viewport = sketch.viewport()
    hand = sketch.pose.parts[PART_INDEX[point[0]], point[1]]
    centre = sketch.mapFromScene(scene_from_canvas(hand))
    commands = window.doc.undo_stack.count()
    QTest.mousePress(viewport, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, centre)
    moves = {"n": 0, "handler": []}
    start = time.perf_counter()

    def move() -> None:
        t = time.perf_counter() - start
        offset = QPoint(round(40 * np.cos(3 * t)) - 40, round(40 * np.sin(3 * t)))
        begin = time.perf_counter()
        QTest.mouseMove(viewport, centre + offset)
        moves["handler"].append(time.perf_counter() - begin)
        moves["n"] += 1

    timer = QTimer()
    timer.setInterval(8)  # about 120 Hz, faster than any display refresh
    timer.timeout.connect(move)
    sketch_paints, avatar_paints = sketch.paint_count, avatar.paint_count
    timer.start()
    _run_for(qapp, seconds)
    timer.stop()
    elapsed = time.perf_counter() - start
    sketch_paints = sketch.paint_count - sketch_paints
    avatar_paints = avatar.paint_count - avatar_paints
    QTest.mouseRelease(
        viewport, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, centre + QPoint(-40, 0)
    )
    qapp.processEvents()
    return {
        "mouse_moves_per_s": moves["n"] / elapsed,
        "sketch_fps": sketch_paints / elapsed,
        "avatar_fps": avatar_paints / elapsed,
        "move_handler_ms_median": 1000 * statistics.median(moves["handler"]),
        "move_handler_ms_p95": 1000 * sorted(moves["handler"])[int(0.95 * len(moves["handler"]))],
        "undo_commands_added": window.doc.undo_stack.count() - commands,
        "undo_text": window.doc.undo_stack.undoText(),
    }


def bench_playback(qapp, window, seconds: float = 3.0) -> dict:
    # play the whole duration (a new project's range ends at its last key, frame 76 here,
    # which would stop the player inside the measured 3 s)
    window.doc.set_playback(end=window.doc.frame_count - 1)
    window.state.set_frame(0)
    avatar_paints, sketch_paints = window.avatar_view.paint_count, window.sketch.paint_count
    window.player.play()
    start = time.perf_counter()
    _run_for(qapp, seconds)
    elapsed = time.perf_counter() - start
    shown = window.player.frames_shown
    window.player.pause()
    fps = window.doc.settings.fps
    return {
        "project_fps": fps,
        "frames_shown_per_s": shown / elapsed,
        "avatar_fps": (window.avatar_view.paint_count - avatar_paints) / elapsed,
        "sketch_fps": (window.sketch.paint_count - sketch_paints) / elapsed,
    }


def main() -> int:
    if not os.environ.get("DISPLAY") and os.environ.get("QT_QPA_PLATFORM") != "xcb":
        print("needs a display: run under xvfb-run -a", file=sys.stderr)
        return 2
    figures = {"startup": bench_startup()}
    with tempfile.TemporaryDirectory() as tmp:
        qapp, window = _window(tmp)
        figures["drag"] = bench_drag(qapp, window)
        figures["playback"] = bench_playback(qapp, window)
        window.doc.undo_stack.setClean()
        window.close()
    with tempfile.TemporaryDirectory() as tmp:
        qapp, window = _window(tmp, minutes=10.0)
        figures["drag_10min_120keys"] = bench_drag(qapp, window, frame=9014)
        figures["root_drag_10min_120keys"] = bench_drag(
            qapp, window, frame=9014, point=("torso", 4)
        )
        window.doc.undo_stack.setClean()
        window.close()
    for section, values in figures.items():
        print(f"[{section}]")
        for name, value in values.items():
            print(
                f"  {name:26s} {value:8.3f}"
                if isinstance(value, float)
                else f"  {name:26s} {value}"
            )
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
