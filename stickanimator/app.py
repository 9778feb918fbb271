"""Start the desktop app: the window first, then the engine.

The window is put on screen before scipy, the document, pyqtgraph and PyOpenGL are imported
(together about a second here), so the user sees it at once; the document is created and
the project opened on the next turn of the event loop.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import time
from pathlib import Path

from PySide6.QtCore import QCoreApplication, QTimer
from PySide6.QtGui import QSurfaceFormat
from PySide6.QtWidgets import QApplication

log = logging.getLogger("stickanimator")

#: set by run_app: seconds from run_app's start to the window being shown, exposed on screen,
#: and the document being ready; read by benchmarks/bench_ui.py
TIMINGS: dict[str, float] = {}


def _configure_logging() -> None:
    from platformdirs import user_log_dir

    folder = Path(user_log_dir("StickAnimator", appauthor=False))
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handler: logging.Handler = logging.FileHandler(
            folder / "stickanimator.log", encoding="utf-8"
        )
    except OSError:
        handler = logging.StreamHandler()
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    log.addHandler(handler)
    log.setLevel(logging.INFO)


def create_application(argv: list[str]) -> QApplication:
    """The QApplication with the app's names (QSettings keys use them) and GL format."""
    app = QApplication.instance()
    if isinstance(app, QApplication):
        return app
    from .ui.avatar_view import surface_format

    QSurfaceFormat.setDefaultFormat(surface_format())
    QCoreApplication.setOrganizationName("StickAnimator")
    QCoreApplication.setOrganizationDomain("stickanimator.org")
    QCoreApplication.setApplicationName("StickAnimator")
    app = QApplication(list(argv))
    app.setApplicationDisplayName("StickAnimator")
    app.setDesktopFileName("org.stickanimator.StickAnimator")
    return app


def load_document(window, project_path: str | os.PathLike | None) -> None:
    """Create the document (importing the engine), offer crash recovery, open the project."""
    from .document.document import ProjectDocument

    window.set_document(ProjectDocument())
    start_session(window, project_path)


def start_session(window, project_path: str | os.PathLike | None) -> None:
    """Offer the newest autosave of a run that did not close properly, then open
    `project_path` if given. Recovered work of that very file is kept instead of the file
    (it is newer); over other recovered work, opening asks whether to save it first."""
    recovered = _offer_recovery(window, window.doc)
    if project_path is None:
        return
    path = Path(project_path)
    if recovered is not None and _same_file(recovered.original_path, path):
        return
    window.files.open_path(path, ask=recovered is not None)


def _same_file(a: Path | None, b: Path) -> bool:
    try:
        return a is not None and a.resolve() == b.resolve()
    except OSError:
        return False


def _offer_recovery(window, doc):
    """If autosaves from runs that did not close properly exist, offer the newest; the
    `RecoveredProject` when the user took it, else None."""
    try:
        found = doc.autosave.find_recovered()
    except OSError:
        log.exception("could not look for autosaved work")
        return None
    if not found:
        return None
    return found[0] if window.offer_recovery(found[0]) else None


def _close_on_interrupt(app: QApplication, window) -> None:
    """Ctrl+C in the terminal closes the window the usual way (asking to save), instead of
    a KeyboardInterrupt traceback from whatever slot Python happened to be in."""
    signal.signal(signal.SIGINT, lambda *_: QTimer.singleShot(0, window.close))
    # Python runs signal handlers only between bytecodes: wake it up now and then
    ticker = QTimer(app)
    ticker.timeout.connect(lambda: None)
    ticker.start(250)


def run_app(argv: list[str] | None = None, project_path=None) -> int:
    """Run the desktop app until its window closes; returns the exit status."""
    start = time.perf_counter()
    argv = list(sys.argv if argv is None else argv)
    if not argv or argv[0] != sys.argv[0]:
        argv = [sys.argv[0] or "stickanimator", *argv]  # Qt reads argv[0] as the program
    app = create_application(argv)
    _configure_logging()
    from .ui.dialogs import ExceptionHook
    from .ui.main_window import MainWindow

    hook = ExceptionHook().install()
    window = MainWindow()
    window.show()
    TIMINGS["window_shown"] = time.perf_counter() - start

    def finish_loading() -> None:
        try:
            load_document(window, project_path)
        except Exception:
            hook(*sys.exc_info())
        TIMINGS["document_ready"] = time.perf_counter() - start

    waited = {"ms": 0}

    def when_on_screen() -> None:
        # the X server exposes the window a little after show(): load the engine after that,
        # so the user sees the window while scipy and the document import
        handle = window.windowHandle()
        if (handle is None or not handle.isExposed()) and waited["ms"] < 1000:
            waited["ms"] += 10
            QTimer.singleShot(10, when_on_screen)
            return
        TIMINGS["window_exposed"] = time.perf_counter() - start
        QTimer.singleShot(0, finish_loading)

    QTimer.singleShot(0, when_on_screen)
    _close_on_interrupt(app, window)
    try:
        return app.exec()
    finally:
        hook.uninstall()
