"""Dialogs: errors (and the exception hook that shows them), About with the licences of
bundled assets, the project settings and the export options (the avatar mapping is
ui/mapping_editor.py)."""

from __future__ import annotations

import html
import logging
import sys
import time
import traceback
from collections.abc import Sequence
from typing import TYPE_CHECKING

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QApplication,
    QButtonGroup,
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QLabel,
    QMessageBox,
    QRadioButton,
    QSpinBox,
    QTextBrowser,
    QVBoxLayout,
    QWidget,
)

from ..core.anatomy import (
    DURATION_MAX,
    DURATION_MIN,
    FPS_MAX,
    FPS_MIN,
    INTERPOLATIONS,
    PROPORTION_PRESETS,
)
from ..io.video_export import MAX_SIDE, MIN_SIDE
from ..resources import resource_path
from .exports import ExportOptions

if TYPE_CHECKING:
    pass

log = logging.getLogger("stickanimator")

#: Third-party software the app runs on, with its licence (shown in About).
LIBRARIES = (
    ("Qt 6 and PySide6", "LGPL-3.0"),
    ("NumPy", "BSD-3-Clause"),
    ("SciPy", "BSD-3-Clause"),
    ("pyqtgraph", "MIT"),
    ("PyOpenGL", "BSD-3-Clause"),
    ("trimesh", "MIT"),
    ("pygltflib", "MIT"),
    ("jsonschema", "MIT"),
    ("platformdirs", "MIT"),
    ("Pillow", "MIT-CMU (HPND)"),
)

LICENCE_FILE_HINTS = ("licen", "credit", "readme", "attribution", "notice", "copying")


def message_box(
    parent: QWidget | None, title: str, text: str, icon: QMessageBox.Icon
) -> QMessageBox:
    """A message box whose text is shown as plain text: messages quote file names and file
    contents, and markup in them (a link, bold) must show as the characters it is."""
    box = QMessageBox(parent)
    box.setIcon(icon)
    box.setWindowTitle(title)
    box.setTextFormat(Qt.TextFormat.PlainText)
    box.setText(text)
    return box


def show_error(parent: QWidget | None, title: str, text: str, details: str = "") -> None:
    """An error for the user: one clear sentence, with the technical part tucked away."""
    box = message_box(parent, title, text, QMessageBox.Icon.Warning)
    if details:
        box.setDetailedText(details)
    box.exec()


def ask_choice(
    parent: QWidget | None,
    title: str,
    text: str,
    choices: Sequence[tuple[str, QMessageBox.ButtonRole]],
    default: int = 0,
) -> int | None:
    """Ask a question with buttons named `choices` (label, role); the index of the button
    pressed, None when the box was closed another way. Plain text, as `message_box`."""
    box = message_box(parent, title, text, QMessageBox.Icon.Question)
    buttons = [box.addButton(name, role) for name, role in choices]
    box.setDefaultButton(buttons[default])
    box.exec()
    clicked = box.clickedButton()
    return buttons.index(clicked) if clicked in buttons else None


class ExceptionHook:
    """sys.excepthook for the GUI: log the traceback, show a dialog, keep running.

    `show` is replaceable (tests record instead of opening a modal dialog)."""

    #: errors within this many seconds of a shown one are logged only
    QUIET_SECONDS = 3.0

    def __init__(self) -> None:
        self.previous = sys.excepthook
        self.show = self._dialog
        self._busy = False
        self._last_shown = -1e9

    def install(self) -> ExceptionHook:
        sys.excepthook = self
        return self

    def uninstall(self) -> None:
        if sys.excepthook is self:
            sys.excepthook = self.previous

    def __call__(self, kind, value, tb) -> None:
        if issubclass(kind, KeyboardInterrupt):
            self.previous(kind, value, tb)
            return
        details = "".join(traceback.format_exception(kind, value, tb))
        log.error("Unexpected error\n%s", details)
        if self._busy or QApplication.instance() is None:
            return  # an error inside the dialog itself: logged, not shown twice
        now = time.monotonic()
        if now - self._last_shown < self.QUIET_SECONDS:
            return  # the same fault on every frame of playback: one dialog, the rest logged
        self._busy = True
        try:
            self.show(f"Something went wrong: {value}", details)
        finally:
            self._busy = False
            self._last_shown = time.monotonic()

    def _dialog(self, text: str, details: str) -> None:
        show_error(
            QApplication.activeWindow(),
            "StickAnimator",
            text + "\n\nYour work is still open. If this keeps happening, save under a new name "
            "and restart.",
            details,
        )


def bundled_asset_notices() -> list[tuple[str, str]]:
    """(file name, text) of the licence and credit files shipped in resources/."""
    notices = []
    root = resource_path()
    for path in sorted(root.rglob("*")):
        name = path.name.lower()
        if (
            path.is_file()
            and any(h in name for h in LICENCE_FILE_HINTS)
            and path.suffix
            in (
                "",
                ".txt",
                ".md",
            )
        ):
            notices.append((str(path.relative_to(root)), path.read_text("utf-8", errors="replace")))
    return notices


def about_html(version: str) -> str:
    rows = "".join(f"<li>{html.escape(n)}: {html.escape(lic)}</li>" for n, lic in LIBRARIES)
    assets = (
        "".join(
            f"<h4>{html.escape(name)}</h4><pre style='white-space:pre-wrap'>{html.escape(text)}</pre>"
            for name, text in bundled_asset_notices()
        )
        or "<p>No third-party assets are bundled.</p>"
    )
    return (
        f"<h2>StickAnimator {html.escape(version)}</h2>"
        "<p>Animate a rigged 3D character by drawing stick figures.</p>"
        "<p>StickAnimator is free software under the MIT licence. Its icons, shaders, "
        "example projects and default avatar (built from simple shapes by its own script) "
        "are part of it, under the same licence.</p>"
        f"<h3>Built on</h3><ul>{rows}</ul><h3>Bundled assets</h3>{assets}"
    )


class AboutDialog(QDialog):
    def __init__(self, version: str, parent=None) -> None:
        super().__init__(parent)
        self.setWindowTitle("About StickAnimator")
        self.resize(620, 560)
        self.browser = QTextBrowser()
        self.browser.setOpenExternalLinks(True)
        self.browser.setHtml(about_html(version))
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(self.browser)
        layout.addWidget(buttons)


#: the guide's first steps, for installs that do not carry docs/user-guide.md
QUICK_START = """# StickAnimator: first steps

1. **Draw the body**: press just below the head and pull down to the hips.
2. **Draw the arms**: from the shoulder outwards. **Draw the legs**: from the hips down.
3. Drag any round handle to fix a point; drag inside the head to turn it.
4. Click a later frame on the timeline and draw (or drag) again: that frame becomes a key,
   and the frames in between show in grey.
5. Press **Space** to play. Click a limb segment to say whether it points toward you
   (orange) or away (blue).

File ▸ Open Example has finished animations to look at.
"""


def guide_markdown() -> str:
    """The user guide from a source tree, else the first steps."""
    from pathlib import Path

    guide = Path(__file__).resolve().parents[2] / "docs" / "user-guide.md"
    try:
        return guide.read_text(encoding="utf-8")
    except OSError:
        return QUICK_START


class GuideDialog(QDialog):
    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.setWindowTitle("StickAnimator User Guide")
        self.resize(720, 640)
        self.browser = QTextBrowser()
        self.browser.setMarkdown(guide_markdown())
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(self.browser)
        layout.addWidget(buttons)


def finish_form_dialog(
    dialog: QDialog, form: QFormLayout, ok_text: str | None = None
) -> QDialogButtonBox:
    """Lay out `dialog` as its `form` above OK and Cancel (OK renamed `ok_text`), which accept
    and reject it; the button box, for tests and extra buttons."""
    buttons = QDialogButtonBox(
        QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
    )
    if ok_text is not None:
        buttons.button(QDialogButtonBox.StandardButton.Ok).setText(ok_text)
    buttons.accepted.connect(dialog.accept)
    buttons.rejected.connect(dialog.reject)
    layout = QVBoxLayout(dialog)
    layout.addLayout(form)
    layout.addWidget(buttons)
    return buttons


class SettingsDialog(QDialog):
    """Frame rate, duration, interpolation, proportions, root motion."""

    def __init__(self, settings, parent=None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Project Settings")
        self.fps = QSpinBox(minimum=FPS_MIN, maximum=FPS_MAX, value=settings.fps)
        self.duration = QSpinBox(
            minimum=DURATION_MIN, maximum=DURATION_MAX, value=settings.duration_frames
        )
        self.duration.setSuffix(" frames")
        self.interpolation = QComboBox()
        self.interpolation.addItems(INTERPOLATIONS)
        self.interpolation.setCurrentText(settings.interpolation)
        self.proportions = QComboBox()
        self.proportions.addItems(PROPORTION_PRESETS)
        self.proportions.setCurrentText(settings.proportions)
        self.root_motion = QCheckBox("The avatar travels with the pelvis")
        self.root_motion.setChecked(settings.root_motion)
        form = QFormLayout()
        form.addRow("Frames per second", self.fps)
        form.addRow("Duration", self.duration)
        form.addRow("In-betweens", self.interpolation)
        form.addRow("Proportions", self.proportions)
        form.addRow("Root motion", self.root_motion)
        finish_form_dialog(self, form)

    def changes(self, settings) -> dict:
        """The settings that differ from `settings`."""
        new = {
            "fps": self.fps.value(),
            "duration_frames": self.duration.value(),
            "interpolation": self.interpolation.currentText(),
            "proportions": self.proportions.currentText(),
            "root_motion": self.root_motion.isChecked(),
        }
        return {k: v for k, v in new.items() if getattr(settings, k) != v}


class ExportOptionsDialog(QDialog):
    """Which frames an export writes (the whole animation or the playback range) and, for
    pictures, their size: `size` None for an export without pictures; `even` for MP4,
    whose sides must be even."""

    def __init__(
        self,
        title: str,
        frame_count: int,
        playback: tuple[int, int],
        size: tuple[int, int] | None,
        even: bool = False,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.setWindowTitle(title)
        self._count, self._playback, self._even = frame_count, playback, even
        first, last = playback
        self.whole = QRadioButton(f"Whole animation (frames 0–{frame_count - 1})")
        self.range = QRadioButton(f"Playback range (frames {first}–{last})")
        self.range.setEnabled((first, last) != (0, frame_count - 1))
        self.whole.setChecked(True)
        group = QButtonGroup(self)
        group.addButton(self.whole)
        group.addButton(self.range)
        form = QFormLayout()
        form.addRow("Frames", self.whole)
        form.addRow("", self.range)
        self.width_box: QSpinBox | None = None
        self.height_box: QSpinBox | None = None
        if size is not None:
            step = 2 if even else 1
            self.width_box, self.height_box = (
                QSpinBox(minimum=MIN_SIDE, maximum=MAX_SIDE, singleStep=step, value=side)
                for side in size
            )
            for box in (self.width_box, self.height_box):
                box.setSuffix(" px")
                if even:
                    box.editingFinished.connect(lambda b=box: b.setValue(b.value() // 2 * 2))
            form.addRow("Width", self.width_box)
            form.addRow("Height", self.height_box)
            if even:  # said, not done silently: 641 becomes 640 when the box is left
                note = QLabel("MP4 needs even sides: an odd one is rounded down by 1 pixel.")
                note.setWordWrap(True)
                form.addRow("", note)
        finish_form_dialog(self, form, "Export")

    def options(self) -> ExportOptions:
        frames = None
        if self.range.isChecked():
            first, last = self._playback
            frames = slice(first, last + 1)
        size = None
        if self.width_box is not None and self.height_box is not None:
            size = (self.width_box.value(), self.height_box.value())
            if self._even:  # also where Enter exported before the box was left
                size = (size[0] // 2 * 2, size[1] // 2 * 2)
        return ExportOptions(frames, size)
