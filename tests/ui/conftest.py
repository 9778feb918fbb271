"""GUI fixtures: a main window on a fresh document with its own settings file, and helpers
that drive it with real mouse events on the widgets' viewports."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QSettings, Qt
from PySide6.QtWidgets import QAbstractScrollArea, QMessageBox

from stickanimator.ui.geometry import scene_from_canvas


def make_document(autosave_dir=None):
    """A fresh ProjectDocument that autosaves into a test folder."""
    from stickanimator.document.document import ProjectDocument

    return ProjectDocument(autosave_dir=autosave_dir)


class Answers:
    """Answers for the window's modal questions; an unexpected question fails the test."""

    def __init__(self):
        self.save_changes = None
        self.open_path = None
        self.save_path = None
        self.avatar_path = None
        self.recover = False
        self.file_in_use = None  # an InUseAnswer
        self.overwrite = None  # an OverwriteAnswer
        self.asked: list[str] = []  # the text of every file_in_use / overwrite question
        self.errors: list[str] = []
        self.mapping_shown = 0
        self.mapping_offers: list[str] = []  # the mapping editors opened, by their intro
        self.edit_mapping = None  # callable(editor) -> bool: the person's work in it; else Cancel


@pytest.fixture
def answers():
    return Answers()


@pytest.fixture
def settings(tmp_path):
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


def install_answers(window, answers: Answers) -> None:
    def ask(name):
        def answer(*_args):
            value = getattr(answers, name)
            if value is None:
                raise AssertionError(f"unexpected question: {name}")
            return value

        return answer

    window.ask_save_changes = ask("save_changes")
    window.ask_open_path = ask("open_path")
    window.ask_save_path = ask("save_path")
    window.ask_avatar_path = ask("avatar_path")
    window.ask_recover = lambda *_a: answers.recover

    def ask_text(name):
        def answer(text):
            answers.asked.append(text)
            return ask(name)()

        return answer

    window.ask_file_in_use = ask_text("file_in_use")
    window.ask_overwrite = ask_text("overwrite")
    window.show_error = lambda text, details="": answers.errors.append(text)

    def mapping():
        answers.mapping_shown += 1

    window.show_mapping_dialog = mapping

    def ask_mapping(editor):
        answers.mapping_offers.append(editor.intro.text())
        return bool(answers.edit_mapping(editor)) if answers.edit_mapping else False

    window.ask_mapping = ask_mapping


@pytest.fixture
def window(qtbot, settings, answers, tmp_path):
    from stickanimator.ui.main_window import MainWindow

    win = MainWindow(settings)
    install_answers(win, answers)
    win.resize(1400, 860)
    win.show()
    qtbot.waitExposed(win)
    win.activateWindow()
    qtbot.waitUntil(lambda: win.isActiveWindow(), timeout=3000)  # shortcuts need it
    win.set_document(make_document(tmp_path / "autosave"))
    qtbot.wait(50)
    yield win
    win.player.pause()
    answers.save_changes = QMessageBox.StandardButton.Discard  # the test is over
    win.close()
    win.deleteLater()
    qtbot.wait(10)


def view_pos(view, xy) -> QPoint:
    """Viewport pixel of a canvas point (+y up)."""
    return view.mapFromScene(scene_from_canvas(xy))


def drag(
    qtbot,
    widget,
    points,
    *,
    button=Qt.MouseButton.LeftButton,
    steps=6,
    key=None,
    modifier=Qt.KeyboardModifier.NoModifier,
):
    """Press at points[0] (holding `modifier`), move through every point with `steps`
    intermediate moves per leg, release at the last one (unless `key` is pressed instead to
    cancel). Points are QPoints in `widget` pixels."""
    qtbot.mousePress(widget, button, modifier, pos=points[0])
    last = points[0]
    for target in points[1:]:
        for t in np.linspace(0, 1, steps + 1)[1:]:
            p = QPoint(
                round(last.x() + (target.x() - last.x()) * t),
                round(last.y() + (target.y() - last.y()) * t),
            )
            qtbot.mouseMove(widget, pos=p)
        last = target
    if key is not None:
        # a viewport's key events go to its scroll area (the QGraphicsView)
        scroll_area = isinstance(widget.parent(), QAbstractScrollArea)
        qtbot.keyClick(widget.parent() if scroll_area else widget, key)
    qtbot.mouseRelease(widget, button, modifier, pos=last)


def draw(qtbot, view, canvas_points, **kwargs):
    """A stroke through canvas points on the sketch view."""
    drag(qtbot, view.viewport(), [view_pos(view, p) for p in canvas_points], **kwargs)


#: a standing figure in canvas units, drawn the way a user would: torso from below the head
#: downward, arms from the shoulder outward, legs from the pelvis down
TORSO = [(0, 92), (2, 60), (0, 20), (-1, -20)]
LEFT_ARM = [(0, 75), (30, 60), (55, 35), (70, 10)]
RIGHT_ARM = [(0, 75), (-30, 60), (-55, 35), (-70, 10)]
LEFT_LEG = [(0, -20), (15, -60), (22, -100), (25, -140)]
RIGHT_LEG = [(0, -20), (-15, -60), (-22, -100), (-25, -140)]
FIGURE = (TORSO, LEFT_ARM, RIGHT_ARM, LEFT_LEG, RIGHT_LEG)


def draw_figure(qtbot, window, strokes=FIGURE, offset=(0.0, 0.0)):
    view = window.sketch
    for stroke in strokes:
        draw(
            qtbot,
            view,
            [(x + offset[0], y + offset[1]) if i else (x, y) for i, (x, y) in enumerate(stroke)],
        )
        qtbot.wait(10)


def window_image(window):
    """The main window as a QImage, with the avatar's native GL window painted in (a widget
    grab does not include it)."""
    from PySide6.QtGui import QPainter

    pixmap = window.grab()
    container = window.avatar_view.widget
    frame = window.avatar_view.grabFramebuffer()
    painter = QPainter(pixmap)
    origin = container.mapTo(window, QPoint(0, 0))
    painter.drawImage(origin, frame.scaled(container.size()))
    painter.end()
    return pixmap.toImage()
