"""The main window: sketch and avatar side by side, the timeline below, the curves panel,
menus with standard shortcuts, and the prompts a desktop app owes its user.

The window holds the views and asks its controllers to act: `files` (open, save, recent,
examples, recovery, exports, drops), `editing` (keys, sides, settings), `playback` and
`avatar_control` (import, default, mapping, drag preview). It is built before any document
exists (so it shows fast); `set_document` wires the views to the `ProjectDocument` once the
engine has been imported.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QByteArray, QSettings, Qt, Signal
from PySide6.QtGui import QCloseEvent, QDragEnterEvent, QDropEvent, QIcon
from PySide6.QtWidgets import (
    QDialog,
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMessageBox,
    QSplitter,
    QWidget,
)

from ..core.anatomy import N_PARTS, PAIRS, PART_INDEX, PART_NAMES
from ..resources import resource_path
from . import dialogs
from .avatar_control import AvatarController
from .avatar_view import AvatarView
from .dialogs import AboutDialog, GuideDialog, show_error
from .editing import EditController
from .exports import Export
from .files import FileController, InUseAnswer, OverwriteAnswer
from .menus import make_actions, make_menus
from .messages import plural
from .playback import PlaybackController
from .readings import ReadingsController
from .reference_actions import ReferenceController, TraceRangeDialog
from .sketch import SketchView
from .state import EditorState, Player, neighbour_keys
from .timeline import TimelinePanel
from .undo_actions import make_undo_actions

if TYPE_CHECKING:
    from PySide6.QtCore import QMimeData
    from PySide6.QtGui import QAction
    from PySide6.QtWidgets import QProgressDialog

    from ..document.autosave import RecoveredProject
    from ..document.change import Change
    from ..document.document import ProjectDocument
    from .curves import CurvesPanel
    from .mapping_editor import MappingEditor

log = logging.getLogger(__name__)

APP_NAME = "StickAnimator"
STICK_FILTER = "StickAnimator projects (*.stick)"
AVATAR_FILTER = "Avatars (*.glb *.gltf *.vrm *.md5mesh);;All files (*)"
STATUS_TIMEOUT_MS = 8000
REFERENCE_FILTER = (
    "Pictures and videos (*.png *.jpg *.jpeg *.bmp *.gif *.webp *.tif *.tiff *.mp4 *.mov "
    "*.m4v *.mkv *.webm *.avi);;All files (*)"
)


def app_version() -> str:
    try:
        from importlib.metadata import version

        return version("stickanimator")
    except Exception:  # running from a source tree that was never installed
        return "0.1.0"


class MainWindow(QMainWindow):
    """`ask_*` methods are the window's only modal questions, so tests can answer them."""

    documentReady = Signal()

    def __init__(self, settings: QSettings | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.settings = settings or QSettings()
        self.doc: ProjectDocument | None = None
        self.state = EditorState(self)
        self.player = Player(self.state, self)
        self.files = FileController(self)
        self.editing = EditController(self)
        self.playback = PlaybackController(self)
        self.avatar_control = AvatarController(self)
        self.readings = ReadingsController(self)
        self._enabled_for: tuple | None = None  # what the actions were last enabled for
        self.setAcceptDrops(True)
        self.setWindowIcon(QIcon(str(resource_path("icons", "stickanimator.svg"))))
        self.setWindowTitle(APP_NAME)
        self.setObjectName("MainWindow")

        self.sketch = SketchView(self.state)
        self.sketch.message.connect(self.show_message)
        self.sketch.previewChanged.connect(self.avatar_control.on_preview)
        self.sketch.previewEnded.connect(self.avatar_control.end_preview)
        self.sketch.previewEnded.connect(self.readings.drag_ended)
        self.sketch.editStarted.connect(self.player.pause)
        self.reference = ReferenceController(self)  # the picture under the sketch, tracing
        self.progress: QProgressDialog | None = None  # a long trace's progress, while it runs
        self.avatar_view = AvatarView(self.state)
        self.avatar_view.message.connect(self.show_message)
        self.avatar_view.filesDropped.connect(self.files.open_dropped)
        splitter = QSplitter(Qt.Orientation.Horizontal)
        splitter.addWidget(self.sketch)
        splitter.addWidget(self.avatar_view.widget)
        splitter.setSizes([600, 500])
        splitter.setChildrenCollapsible(False)
        self.splitter = splitter
        self.setCentralWidget(splitter)

        self.named_actions: dict[str, QAction] = make_actions(self)
        self.named_actions["next_reading"].setEnabled(False)  # until a part is selected
        self.timeline_panel = TimelinePanel(self.state, self.named_actions)
        self.timeline = self.timeline_panel.timeline
        self.timeline.message.connect(self.show_message)
        self.timeline.contextMenuRequested.connect(self.editing.timeline_menu)
        self.timeline_dock = self._dock(
            "Timeline", self.timeline_panel, Qt.DockWidgetArea.BottomDockWidgetArea
        )
        self.curves: CurvesPanel | None = None
        self.curves_dock = self._dock(
            "Curves", QLabel("Loading…"), Qt.DockWidgetArea.BottomDockWidgetArea
        )
        self.resizeDocks([self.timeline_dock], [190], Qt.Orientation.Vertical)
        self.resizeDocks(
            [self.timeline_dock, self.curves_dock], [900, 420], Qt.Orientation.Horizontal
        )
        menus = make_menus(self)
        self.edit_menu, self.recent_menu = menus.edit, menus.recent
        self.examples_menu, self.export_menu = menus.examples, menus.export
        self._undo_before_document = menus.undo_stand_in
        self.files.fill_examples()
        self.part_label = QLabel()
        self.statusBar().addPermanentWidget(self.part_label)
        self.show_message("Loading the engine…")

        self.state.frameChanged.connect(self.update_enabled)
        self.state.selectedKeysChanged.connect(self.update_enabled)
        self.state.selectionChanged.connect(self.update_enabled)
        self.player.playingChanged.connect(self.playback.on_playing)
        self._restore_layout()

    def _dock(self, title: str, widget: QWidget, area: Qt.DockWidgetArea) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(title.replace(" ", "") + "Dock")
        dock.setWidget(widget)
        dock.setFeatures(
            QDockWidget.DockWidgetFeature.DockWidgetMovable
            | QDockWidget.DockWidgetFeature.DockWidgetFloatable
            | QDockWidget.DockWidgetFeature.DockWidgetClosable
        )
        self.addDockWidget(area, dock)
        return dock

    # -- the document ----------------------------------------------------------------------
    def set_document(self, doc: ProjectDocument) -> None:
        """Wire every view to `doc` (called once, after the engine has loaded)."""
        from .curves import CurvesPanel

        self.doc = doc
        if doc.parent() is None:
            doc.setParent(self)  # its signals must not outlive the views they drive
        doc.changed.connect(self._on_changed)
        doc.warning.connect(self.show_error)
        doc.autosave.failed.connect(self.files.autosave_failed)
        undo, redo = make_undo_actions(self, doc.undo_stack, self.show_message)
        self.named_actions["undo"], self.named_actions["redo"] = undo, redo
        self.edit_menu.insertActions(self._undo_before_document, [undo, redo])
        self.edit_menu.removeAction(self._undo_before_document)
        self.addActions([undo, redo])
        self.state.set_frame_count(doc.frame_count)
        self.player.set_fps(doc.settings.fps)
        self.sketch.set_document(doc)
        self.reference.set_document(doc)
        self.timeline_panel.set_document(doc)
        self.playback.sync()
        self.avatar_view.set_document(doc)
        curves = CurvesPanel(self.state)
        curves.set_document(doc)
        curves.message.connect(self.show_message)
        self.curves = curves
        self.curves_dock.setWidget(curves)
        self.update_title()
        self.update_enabled()
        self.show_message("Draw the torso from just below the head downwards.")
        self.documentReady.emit()

    def _on_changed(self, change: Change) -> None:
        self.avatar_control.drop_preview()
        if self.doc is None:
            return
        if change.settings or change.file:
            self.state.set_frame_count(self.doc.frame_count)
            self.player.set_fps(self.doc.settings.fps)
        if change.poses_changed:
            self.playback.sync()
        if change.avatar:
            self.avatar_control.avatar_changed()
        self.update_title()
        self.update_enabled()

    def update_title(self) -> None:
        if self.doc is None:
            return
        read_only = " (read-only)" if self.doc.is_read_only else ""
        self.setWindowTitle(f"{self.doc.display_name}{read_only}[*] — {APP_NAME}")
        self.setWindowModified(self.doc.is_dirty)

    def update_enabled(self, *_args: object) -> None:
        """Enable the actions that apply here and say where the playhead is. Runs on every
        playback frame: the actions are touched only when what they depend on changed."""
        if self.doc is None:
            return
        frame = self.state.frame
        keys = self.doc.key_frames()
        is_key = self.doc.is_key(frame)
        previous, following = neighbour_keys(keys, frame)
        pose = self.doc.pose_at(frame)  # the sketch may not have re-read it yet
        drawn = tuple(bool(d) for d in pose.drawn)
        selected = len(self.state.selected_keys) or int(is_key)
        clipboard = bool(self.editing.clipboard)
        wanted = (selected, clipboard, previous is not None, following is not None, is_key, drawn)
        if wanted != self._enabled_for:
            self._enabled_for = wanted
            act = self.named_actions
            act["copy"].setEnabled(bool(selected))
            act["delete_keys"].setEnabled(bool(selected))
            act["duplicate"].setEnabled(selected == 1)
            act["paste"].setEnabled(clipboard)
            act["prev_key"].setEnabled(previous is not None)
            act["next_key"].setEnabled(following is not None)
            act["add_key"].setEnabled(not is_key)
            act["clear_pose"].setEnabled(any(drawn))
            for i, name in enumerate(PART_NAMES):
                act[f"erase_{name}"].setEnabled(drawn[i])
            for pair, sides in PAIRS.items():
                act[f"swap_{pair}"].setEnabled(any(drawn[PART_INDEX[s]] for s in sides))
        reading = self.named_actions["next_reading"]
        if reading.isEnabled() != (can_cycle := self.readings.can_cycle()):
            reading.setEnabled(can_cycle)  # playback frames touch no action
        where = "key" if is_key else ("in-between" if keys else "no keys yet")
        self.part_label.setText(
            f"Frame {frame} ({where}) · {sum(drawn)}/{N_PARTS} parts · {plural(len(keys), 'key')}"
        )

    def show_message(self, text: str) -> None:
        self.statusBar().showMessage(text, STATUS_TIMEOUT_MS)

    def show_error(self, text: str, details: str = "") -> None:
        log.warning("%s %s", text, details)
        show_error(self, APP_NAME, text, details)

    def show_mapping_dialog(self) -> None:
        if self.doc is not None:
            self.avatar_control.edit_mapping()

    def ask_mapping(self, editor: MappingEditor) -> bool:
        """Show the mapping editor; True when the person pressed OK."""
        return editor.exec() == QDialog.DialogCode.Accepted

    def offer_recovery(self, entry: RecoveredProject) -> bool:
        """Ask whether to recover an autosave (`FileController.offer_recovery`)."""
        return self.files.offer_recovery(entry)

    # -- questions (replaceable in tests) --------------------------------------------------
    def _display_name(self) -> str:
        return self.doc.display_name if self.doc is not None else "Untitled"

    def ask_save_changes(self) -> QMessageBox.StandardButton:
        box = dialogs.message_box(
            self,
            APP_NAME,
            f"Save the changes to {self._display_name()} first?",
            QMessageBox.Icon.Question,
        )
        box.setStandardButtons(
            QMessageBox.StandardButton.Save
            | QMessageBox.StandardButton.Discard
            | QMessageBox.StandardButton.Cancel
        )
        box.setDefaultButton(QMessageBox.StandardButton.Save)
        return QMessageBox.StandardButton(box.exec())

    def ask_file_in_use(self, text: str) -> InUseAnswer:
        """Another window has the file open: read-only, open anyway, or cancel."""
        return self.files.ask_file_in_use(text)

    def ask_overwrite(self, text: str) -> OverwriteAnswer:
        """The file changed on disk, or is read-only: overwrite, save as, or cancel."""
        return self.files.ask_overwrite(text)

    def ask_open_path(self) -> str:
        start = self.files.last_dir()
        path, _ = QFileDialog.getOpenFileName(self, "Open Project", start, STICK_FILTER)
        return path

    def ask_save_path(self) -> str:
        start = str(Path(self.files.last_dir()) / f"{self._display_name()}.stick")
        path, _ = QFileDialog.getSaveFileName(self, "Save Project", start, STICK_FILTER)
        if path and not path.endswith(".stick"):
            path += ".stick"
        return path

    def ask_avatar_path(self) -> str:
        start = self.files.last_dir()
        path, _ = QFileDialog.getOpenFileName(self, "Import Avatar", start, AVATAR_FILTER)
        return path

    def ask_reference_path(self) -> str:
        start = self.files.last_dir()
        path, _ = QFileDialog.getOpenFileName(self, "Load Reference", start, REFERENCE_FILTER)
        return path

    def ask_trace_range(self, first: int, last: int) -> tuple[int, int, int] | None:
        """(from, to, every) for Trace Every N Frames, or None when cancelled."""
        dialog = TraceRangeDialog(first, last, last, self)
        return dialog.answer() if dialog.exec() == TraceRangeDialog.DialogCode.Accepted else None

    def ask_export_path(self, export: Export) -> str:
        start = str(Path(self.files.last_dir()) / f"{self._display_name()}{export.suffix}")
        title = f"Export {export.label.rstrip('…')}"
        path, _ = QFileDialog.getSaveFileName(self, title, start, export.pattern)
        if path and not path.lower().endswith(export.suffix):
            path += export.suffix
        return path

    def ask_recover(self, description: str) -> bool:
        answer = dialogs.ask_choice(
            self,
            APP_NAME,
            f"StickAnimator did not close properly last time. Recover the unsaved work "
            f"({description})?",
            [
                ("Recover", QMessageBox.ButtonRole.YesRole),
                ("Discard", QMessageBox.ButtonRole.NoRole),
            ],
        )
        return answer == 0

    # -- help ------------------------------------------------------------------------------
    def about(self) -> None:
        AboutDialog(app_version(), self).exec()

    def open_guide(self) -> None:
        GuideDialog(self).show()

    # -- drag and drop ---------------------------------------------------------------------
    @staticmethod
    def _dropped_path(mime: QMimeData) -> Path | None:
        urls = mime.urls() if mime.hasUrls() else []
        return FileController.usable_drop(u.toLocalFile() for u in urls if u.isLocalFile())

    def dragEnterEvent(self, event: QDragEnterEvent) -> None:  # noqa: N802
        if self._dropped_path(event.mimeData()) is not None and self.doc is not None:
            event.acceptProposedAction()

    def dropEvent(self, event: QDropEvent) -> None:  # noqa: N802
        path = self._dropped_path(event.mimeData())
        if path is None:
            return
        event.acceptProposedAction()
        self.files.open_dropped([path])

    # -- window state ----------------------------------------------------------------------
    def _restore_layout(self) -> None:
        geometry = self.settings.value("window/geometry")
        if isinstance(geometry, QByteArray) and not geometry.isEmpty():
            self.restoreGeometry(geometry)
        else:
            self.resize(1280, 820)
        state = self.settings.value("window/state")
        if isinstance(state, QByteArray) and not state.isEmpty():
            self.restoreState(state)
        splitter = self.settings.value("window/splitter")
        if isinstance(splitter, QByteArray) and not splitter.isEmpty():
            self.splitter.restoreState(splitter)

    def save_layout(self) -> None:
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState())
        self.settings.setValue("window/splitter", self.splitter.saveState())
        self.settings.sync()

    def closeEvent(self, event: QCloseEvent) -> None:  # noqa: N802
        if not self.files.maybe_save():
            event.ignore()
            return
        self.player.pause()
        self.reference.layer.close()
        self.save_layout()
        if self.doc is not None:
            self.doc.autosave.discard()
            self.doc.close_file()
        event.accept()
