"""The main window: sketch and avatar side by side, the timeline below, the curves panel,
menus with standard shortcuts, files, recent files, examples, drag and drop, and the prompts
a desktop app owes its user.

The window is built before any document exists (so it shows fast); `set_document` wires the
views to the `ProjectDocument` once the engine has been imported.
"""

from __future__ import annotations

import logging
from pathlib import Path

from PySide6.QtCore import QByteArray, QSettings, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QIcon, QKeySequence
from PySide6.QtWidgets import (
    QApplication,
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMenu,
    QMessageBox,
    QProgressDialog,
    QSplitter,
    QWidget,
)

from ..core.anatomy import PART_NAMES, label_capitalised
from ..resources import resource_path
from .avatar_view import AvatarView
from .dialogs import AboutDialog, GuideDialog, MappingDialog, SettingsDialog, show_error
from .exports import EXPORTS
from .messages import edit_message, plural
from .sketch import SketchView
from .state import EditorState, Player, neighbour_keys
from .timeline import TimelinePanel

log = logging.getLogger(__name__)

APP_NAME = "StickAnimator"
MAX_RECENT = 8
STICK_FILTER = "StickAnimator projects (*.stick)"
AVATAR_FILTER = "Avatars (*.glb *.gltf *.vrm *.md5mesh);;All files (*)"
AVATAR_SUFFIXES = (".glb", ".gltf", ".vrm", ".md5mesh")
STATUS_TIMEOUT_MS = 8000


def app_version() -> str:
    try:
        from importlib.metadata import version

        return version("stickanimator")
    except Exception:  # running from a source tree that was never installed
        return "0.1.0"


class MainWindow(QMainWindow):
    """`ask_*` methods are the window's only modal questions, so tests can answer them."""

    documentReady = Signal()

    def __init__(self, settings: QSettings | None = None, parent=None) -> None:
        super().__init__(parent)
        self.settings = settings or QSettings()
        self.doc = None
        self.state = EditorState(self)
        self.player = Player(self.state, self)
        self._clipboard: dict[int, object] = {}
        self._enabled_for: tuple | None = None  # what the actions were last enabled for
        self.setAcceptDrops(True)
        self.setWindowIcon(QIcon(str(resource_path("icons", "stickanimator.svg"))))
        self.setWindowTitle(APP_NAME)
        self.setObjectName("MainWindow")

        self.sketch = SketchView(self.state)
        self.sketch.message.connect(self.show_message)
        self.sketch.previewChanged.connect(self._on_preview)
        self.sketch.previewEnded.connect(self._end_preview)
        self.sketch.editStarted.connect(self.player.pause)
        self._preview = None
        # a burst of mouse moves poses the avatar once, when the event queue is empty
        self._preview_timer = QTimer(self, singleShot=True, interval=0)
        self._preview_timer.timeout.connect(self._pose_preview)
        self.avatar_view = AvatarView(self.state)
        self.avatar_view.message.connect(self.show_message)
        self.avatar_view.filesDropped.connect(self._open_dropped)
        splitter = QSplitter(Qt.Orientation.Horizontal)
        splitter.addWidget(self.sketch)
        splitter.addWidget(self.avatar_view.widget)
        splitter.setSizes([600, 500])
        splitter.setChildrenCollapsible(False)
        self.splitter = splitter
        self.setCentralWidget(splitter)

        self.actions: dict[str, QAction] = {}
        self._make_actions()
        self.timeline_panel = TimelinePanel(self.state, self.actions)
        self.timeline = self.timeline_panel.timeline
        self.timeline.message.connect(self.show_message)
        self.timeline.contextMenuRequested.connect(self._timeline_menu)
        self.timeline_dock = self._dock(
            "Timeline", self.timeline_panel, Qt.DockWidgetArea.BottomDockWidgetArea
        )
        self.curves = None
        self.curves_dock = self._dock(
            "Curves", QLabel("Loading…"), Qt.DockWidgetArea.BottomDockWidgetArea
        )
        self.resizeDocks([self.timeline_dock], [190], Qt.Orientation.Vertical)
        self.resizeDocks(
            [self.timeline_dock, self.curves_dock], [900, 420], Qt.Orientation.Horizontal
        )
        self._make_menus()
        self.part_label = QLabel()
        self.statusBar().addPermanentWidget(self.part_label)
        self.show_message("Loading the engine…")

        self.state.frameChanged.connect(self._update_enabled)
        self.state.selectedKeysChanged.connect(self._update_enabled)
        self.player.playingChanged.connect(self._on_playing)
        self._restore_layout()

    # -- construction ----------------------------------------------------------------------
    def _dock(self, title: str, widget: QWidget, area) -> QDockWidget:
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

    def _action(self, name, text, slot=None, shortcut=None, *, checkable=False, tip=""):
        action = QAction(text, self)
        if shortcut is not None:
            if isinstance(shortcut, list | tuple):
                action.setShortcuts(shortcut)
            else:
                action.setShortcut(shortcut)
        action.setCheckable(checkable)
        if tip:
            action.setStatusTip(tip)
            keys = action.shortcut().toString(QKeySequence.SequenceFormat.NativeText)
            action.setToolTip(f"{tip} ({keys})" if keys else tip)
        if slot is not None:
            action.triggered.connect(slot)
        self.actions[name] = action
        self.addAction(action)  # shortcuts work while the menu bar is hidden or a dock has focus
        return action

    def _make_actions(self) -> None:
        K = QKeySequence.StandardKey
        a = self._action
        a("new", "&New", self.new_project, K.New, tip="Start a new, empty project")
        a("open", "&Open…", self.open_dialog, K.Open, tip="Open a .stick project")
        a("save", "&Save", self.save, K.Save, tip="Save the project")
        a("save_as", "Save &As…", self.save_as, K.SaveAs, tip="Save the project under a new name")
        a(
            "import_avatar",
            "&Import Avatar…",
            self.import_avatar_dialog,
            "Ctrl+I",
            tip="Use a glTF, GLB, VRM or MD5 character",
        )
        a(
            "default_avatar",
            "Use &Default Avatar",
            self.use_default_avatar,
            tip="Go back to the built-in avatar",
        )
        a("quit", "&Quit", self.close, K.Quit, tip="Quit StickAnimator")
        a("copy", "&Copy Keys", self.copy_keys, K.Copy, tip="Copy the selected keys")
        a("paste", "&Paste Keys", self.paste_keys, K.Paste, tip="Paste keys at the playhead")
        a(
            "duplicate",
            "D&uplicate Key",
            self.duplicate_key,
            "Ctrl+D",
            tip="Copy the selected key to the playhead (or the next free frame)",
        )
        a("delete_keys", "&Delete Keys", self.delete_keys, K.Delete, tip="Delete the selected keys")
        a(
            "clear_pose",
            "C&lear Pose",
            lambda: self.sketch.clear_pose(),
            tip="Remove every part of this frame's pose",
        )
        a("swap_arms", "Swap Left and Right &Arms", lambda: self._swap("arms"))
        a("swap_legs", "Swap Left and Right &Legs", lambda: self._swap("legs"))
        a("settings", "Project &Settings…", self.settings_dialog, K.Preferences)
        a("zoom_in", "Zoom &In", lambda: self.sketch.zoom_by(1.25), K.ZoomIn)
        a("zoom_out", "Zoom &Out", lambda: self.sketch.zoom_by(0.8), K.ZoomOut)
        a("reset_zoom", "&Reset Sketch View", self.sketch.reset_view, "Ctrl+0")
        a(
            "onion",
            "&Onion Skin",
            self.state.set_onion,
            "O",
            checkable=True,
            tip="Show the previous and next keys faintly",
        )
        a(
            "skeleton",
            "S&keleton Overlay",
            self.avatar_view.set_show_skeleton,
            "Shift+K",
            checkable=True,
            tip="Show the avatar's bones, coloured by the limb they follow",
        )
        a(
            "front_view",
            "&Front View",
            self.avatar_view.front_view,
            "F",
            tip="Look at the avatar from the front",
        )
        a("mapping", "Avatar &Mapping…", self.show_mapping, tip="Which joints each part drives")
        a("play", "&Play", self.player.toggle, "Space", tip="Play or pause")
        a("loop", "&Loop", self._set_loop, "L", checkable=True, tip="Play in a loop")
        self.actions["loop"].setChecked(True)
        a("add_key", "&Add Key", self.add_key, "K", tip="Make the playhead's pose a key")
        a("prev_key", "Pre&vious Key", self.prev_key, "Ctrl+Left", tip="Go to the previous key")
        a("next_key", "Ne&xt Key", self.next_key, "Ctrl+Right", tip="Go to the next key")
        a(
            "prev_frame",
            "Previous F&rame",
            lambda: self.state.set_frame(self.state.frame - 1),
            "Left",
        )
        a("next_frame", "Next &Frame", lambda: self.state.set_frame(self.state.frame + 1), "Right")
        a(
            "first_frame",
            "F&irst Frame",
            lambda: self.state.set_frame(0),
            "Home",
            tip="Go to the first frame",
        )
        a(
            "last_frame",
            "Las&t Frame",
            lambda: self.state.set_frame(self.state.frame_count - 1),
            "End",
            tip="Go to the last frame",
        )
        a("guide", "&User Guide", self.open_guide, K.HelpContents)
        a("about", "&About StickAnimator", self.about)
        style = self.style()
        from PySide6.QtWidgets import QStyle

        icons = {
            "play": QStyle.StandardPixmap.SP_MediaPlay,
            "first_frame": QStyle.StandardPixmap.SP_MediaSkipBackward,
            "last_frame": QStyle.StandardPixmap.SP_MediaSkipForward,
            "prev_key": QStyle.StandardPixmap.SP_MediaSeekBackward,
            "next_key": QStyle.StandardPixmap.SP_MediaSeekForward,
            "loop": QStyle.StandardPixmap.SP_BrowserReload,
            "delete_keys": QStyle.StandardPixmap.SP_TrashIcon,
        }
        for name, pixmap in icons.items():
            self.actions[name].setIcon(style.standardIcon(pixmap))
        for name, icon in (("add_key", "key.svg"), ("onion", "onion.svg")):
            self.actions[name].setIcon(QIcon(str(resource_path("icons", icon))))

    def _make_menus(self) -> None:
        bar = self.menuBar()
        act = self.actions
        file_menu = bar.addMenu("&File")
        file_menu.addActions([act["new"], act["open"]])
        self.recent_menu = file_menu.addMenu("Open &Recent")
        self.recent_menu.aboutToShow.connect(self._fill_recent)
        self.examples_menu = file_menu.addMenu("Open E&xample")
        self._fill_examples()
        file_menu.addSeparator()
        file_menu.addActions([act["save"], act["save_as"]])
        file_menu.addSeparator()
        file_menu.addActions([act["import_avatar"], act["default_avatar"]])
        self.export_menu = file_menu.addMenu("&Export")
        self._fill_exports()
        file_menu.addSeparator()
        file_menu.addAction(act["quit"])

        self.edit_menu = bar.addMenu("&Edit")
        self._undo_before_document = self.edit_menu.addAction("Undo")
        self._undo_before_document.setEnabled(False)
        self.edit_menu.addSeparator()
        self.edit_menu.addActions([act["copy"], act["paste"], act["duplicate"], act["delete_keys"]])
        self.edit_menu.addSeparator()
        erase = self.edit_menu.addMenu("&Erase Part")
        for name in PART_NAMES:
            action = erase.addAction(
                label_capitalised(name), lambda n=name: self.sketch.erase_part(n)
            )
            self.actions[f"erase_{name}"] = action
        self.edit_menu.addActions([act["clear_pose"], act["swap_arms"], act["swap_legs"]])
        self.edit_menu.addSeparator()
        self.edit_menu.addAction(act["settings"])

        view = bar.addMenu("&View")
        view.addActions([act["zoom_in"], act["zoom_out"], act["reset_zoom"], act["onion"]])
        view.addSeparator()
        view.addActions([act["front_view"], act["skeleton"], act["mapping"]])
        view.addSeparator()
        view.addAction(self.timeline_dock.toggleViewAction())
        view.addAction(self.curves_dock.toggleViewAction())

        anim = bar.addMenu("&Animation")
        anim.addActions([act["play"], act["loop"]])
        anim.addSeparator()
        anim.addActions([act["add_key"], act["prev_key"], act["next_key"]])
        anim.addSeparator()
        anim.addActions(
            [act["first_frame"], act["prev_frame"], act["next_frame"], act["last_frame"]]
        )

        help_menu = bar.addMenu("&Help")
        help_menu.addActions([act["guide"], act["about"]])

    # -- the document ----------------------------------------------------------------------
    def set_document(self, doc) -> None:
        """Wire every view to `doc` (called once, after the engine has loaded)."""
        from .curves import CurvesPanel

        self.doc = doc
        if doc.parent() is None:
            doc.setParent(self)  # its signals must not outlive the views they drive
        doc.changed.connect(self._on_changed)
        doc.warning.connect(self.show_error)
        undo = doc.undo_stack.createUndoAction(self, "&Undo")
        undo.setShortcut(QKeySequence.StandardKey.Undo)
        redo = doc.undo_stack.createRedoAction(self, "&Redo")
        redo.setShortcut(QKeySequence.StandardKey.Redo)
        self.actions["undo"], self.actions["redo"] = undo, redo
        self.edit_menu.insertActions(self._undo_before_document, [undo, redo])
        self.edit_menu.removeAction(self._undo_before_document)
        self.addActions([undo, redo])
        self.state.set_frame_count(doc.frame_count)
        self.player.set_fps(doc.settings.fps)
        self.sketch.set_document(doc)
        self.timeline_panel.set_document(doc)
        self.avatar_view.set_document(doc)
        self.curves = CurvesPanel(self.state)
        self.curves.set_document(doc)
        self.curves_dock.setWidget(self.curves)
        self._update_title()
        self._update_enabled()
        self.show_message("Draw the torso from just below the head downwards.")
        self.documentReady.emit()

    def _on_preview(self) -> None:
        """The sketch shows a dragged pose: pose the avatar for it too."""
        if not self._preview_timer.isActive():
            self._preview_timer.start()

    def _pose_preview(self) -> None:
        pose = self.sketch.pose
        if pose is None or self.doc is None or not self.sketch.dragging:
            return
        if self._preview is None:
            self._preview = self.doc.avatar_session.preview()
            if self._preview is None:  # no avatar at all
                return
        self.avatar_view.show_motion(self._preview.motion(self.state.frame, pose))

    def _end_preview(self) -> None:
        self._preview_timer.stop()
        self._preview = None
        self.avatar_view.refresh_pose()

    def _on_changed(self, change) -> None:
        self._preview = None
        if change is None or change.settings or change.file:
            self.state.set_frame_count(self.doc.frame_count)
            self.player.set_fps(self.doc.settings.fps)
        if change is not None and change.avatar:
            self._avatar_changed()
        self._update_title()
        self._update_enabled()

    def _update_title(self) -> None:
        if self.doc is None:
            return
        self.setWindowTitle(f"{self.doc.display_name}[*] — {APP_NAME}")
        self.setWindowModified(bool(self.doc.is_dirty))

    def _update_enabled(self, *_args) -> None:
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
        wanted = (
            selected,
            bool(self._clipboard),
            previous is not None,
            following is not None,
            is_key,
            drawn,
        )
        if wanted != self._enabled_for:
            self._enabled_for = wanted
            act = self.actions
            act["copy"].setEnabled(bool(selected))
            act["delete_keys"].setEnabled(bool(selected))
            act["duplicate"].setEnabled(selected == 1)
            act["paste"].setEnabled(bool(self._clipboard))
            act["prev_key"].setEnabled(previous is not None)
            act["next_key"].setEnabled(following is not None)
            act["add_key"].setEnabled(not is_key)
            act["clear_pose"].setEnabled(any(drawn))
            for i, name in enumerate(PART_NAMES):
                act[f"erase_{name}"].setEnabled(drawn[i])
            act["swap_arms"].setEnabled(drawn[1] or drawn[2])
            act["swap_legs"].setEnabled(drawn[3] or drawn[4])
        where = "key" if is_key else ("in-between" if keys else "no keys yet")
        self.part_label.setText(
            f"Frame {frame} ({where}) · {sum(drawn)}/5 parts · {plural(len(keys), 'key')}"
        )

    def show_message(self, text: str) -> None:
        self.statusBar().showMessage(text, STATUS_TIMEOUT_MS)

    # -- questions (replaceable in tests) --------------------------------------------------
    def ask_save_changes(self) -> QMessageBox.StandardButton:
        return QMessageBox.question(
            self,
            APP_NAME,
            f"Save the changes to {self.doc.display_name} first?",
            QMessageBox.StandardButton.Save
            | QMessageBox.StandardButton.Discard
            | QMessageBox.StandardButton.Cancel,
            QMessageBox.StandardButton.Save,
        )

    def ask_open_path(self) -> str:
        path, _ = QFileDialog.getOpenFileName(self, "Open Project", self._last_dir(), STICK_FILTER)
        return path

    def ask_save_path(self) -> str:
        start = str(Path(self._last_dir()) / f"{self.doc.display_name}.stick")
        path, _ = QFileDialog.getSaveFileName(self, "Save Project", start, STICK_FILTER)
        if path and not path.endswith(".stick"):
            path += ".stick"
        return path

    def ask_avatar_path(self) -> str:
        path, _ = QFileDialog.getOpenFileName(
            self, "Import Avatar", self._last_dir(), AVATAR_FILTER
        )
        return path

    def ask_recover(self, description: str) -> bool:
        answer = QMessageBox.question(
            self,
            APP_NAME,
            f"StickAnimator did not close properly last time. Recover the unsaved work "
            f"({description})?",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.Yes,
        )
        return answer == QMessageBox.StandardButton.Yes

    def offer_recovery(self, entry) -> bool:
        """Ask whether to recover an autosave (`document.autosave.RecoveredProject`);
        recover it or throw it away. True when recovered."""
        from ..io.stickfile import StickFileError

        if not self.ask_recover(entry.description):
            self.doc.discard_recovered(entry)
            return False
        try:
            self.doc.recover(entry)
        except (StickFileError, OSError) as exc:
            self.show_error(f"The autosaved work could not be recovered: {exc}")
            return False
        self._after_load()
        self.show_message("Recovered the unsaved work. Save it to keep it.")
        return True

    def show_error(self, text: str, details: str = "") -> None:
        log.warning("%s %s", text, details)
        show_error(self, APP_NAME, text, details)

    def show_mapping_dialog(self) -> None:
        session = self.doc.avatar_session
        MappingDialog(session.avatar, session.mapping, self).exec()

    # -- files -----------------------------------------------------------------------------
    def _last_dir(self) -> str:
        return str(self.settings.value("files/last_dir", str(Path.home())))

    def maybe_save(self) -> bool:
        """True when it is fine to drop the current document (saved, discarded, or clean)."""
        if self.doc is None or not self.doc.is_dirty:
            return True
        answer = self.ask_save_changes()
        if answer == QMessageBox.StandardButton.Save:
            return self.save()
        return answer == QMessageBox.StandardButton.Discard

    def new_project(self) -> None:
        if not self.maybe_save():
            return
        self.player.pause()
        self.doc.new()
        self._after_load()
        self.show_message("New project. Draw the torso from just below the head downwards.")

    def open_dialog(self) -> None:
        if not self.maybe_save():
            return
        path = self.ask_open_path()
        if path:
            self.open_path(path, ask=False)

    def open_path(self, path, *, ask: bool = True) -> bool:
        """Open a project; on failure say why and keep the current one."""
        from ..io.stickfile import StickFileError

        if ask and not self.maybe_save():
            return False
        self.player.pause()
        try:
            self.doc.open(path)
        except StickFileError as exc:
            self.show_error(f"Could not open {Path(path).name}: {exc}")
            return False
        except OSError as exc:
            self.show_error(f"Could not open {Path(path).name}: {exc.strerror or exc}.")
            return False
        self._after_load()
        self._add_recent(path)
        self.show_message(f"Opened {Path(path).name}.")
        return True

    def open_example(self, path: Path) -> None:
        if self.open_path(path):
            self.show_message(f"Opened the example {path.stem}. Save As to keep your changes.")

    def _after_load(self) -> None:
        self.state.set_selection(None)
        self.state.set_selected_keys(())
        self.state.set_frame_count(self.doc.frame_count)
        self.state.set_frame(0)
        self.sketch.refresh()
        self._update_title()
        self._update_enabled()

    def save(self) -> bool:
        path = self.doc.file_path
        if path is None or self._is_example(path):
            return self.save_as()
        return self._save_to(path)

    def save_as(self) -> bool:
        path = self.ask_save_path()
        return bool(path) and self._save_to(path)

    def _save_to(self, path) -> bool:
        try:
            self.doc.save(path)
        except (OSError, ValueError) as exc:
            self.show_error(f"Could not save {Path(path).name}: {exc}")
            return False
        self._add_recent(path)
        self.show_message(f"Saved {Path(path).name}.")
        self._update_title()
        return True

    @staticmethod
    def _is_example(path) -> bool:
        try:
            return Path(path).resolve().is_relative_to(resource_path("examples").resolve())
        except (OSError, ValueError):
            return False

    def recent_files(self) -> list[str]:
        value = self.settings.value("files/recent", [])
        if isinstance(value, str):
            value = [value]
        return [str(v) for v in (value or [])]

    def _add_recent(self, path) -> None:
        path = str(Path(path).resolve())
        if self._is_example(path):
            return
        recent = [p for p in self.recent_files() if p != path]
        self.settings.setValue("files/recent", [path, *recent][:MAX_RECENT])
        self.settings.setValue("files/last_dir", str(Path(path).parent))

    def _fill_recent(self) -> None:
        self.recent_menu.clear()
        recent = [p for p in self.recent_files() if Path(p).exists()]
        for path in recent:
            self.recent_menu.addAction(
                Path(path).name, lambda p=path: self.open_path(p)
            ).setStatusTip(path)
        if not recent:
            self.recent_menu.addAction("(none)").setEnabled(False)
        else:
            self.recent_menu.addSeparator()
            self.recent_menu.addAction(
                "Clear Menu", lambda: self.settings.setValue("files/recent", [])
            )

    def _fill_examples(self) -> None:
        examples = sorted(resource_path("examples").glob("*.stick"))
        for path in examples:
            title = path.stem.replace("_", " ").replace("-", " ").capitalize()
            self.examples_menu.addAction(title, lambda p=path: self.open_example(p))
        self.examples_menu.setEnabled(bool(examples))

    # -- avatar ----------------------------------------------------------------------------
    def import_avatar_dialog(self) -> None:
        path = self.ask_avatar_path()
        if path:
            self.import_avatar(path)

    def import_avatar(self, path) -> bool:
        """Use the avatar in `path`; a refused file leaves the current avatar, with the reason."""
        self.settings.setValue("files/last_dir", str(Path(path).parent))
        error = self._set_avatar(path)
        if error:
            self.show_error(f"{error} The current avatar stays.")
            return False
        self.show_message(f"Now animating {Path(path).name}.")
        self.show_mapping_dialog()
        return True

    def use_default_avatar(self) -> None:
        error = self._set_avatar(None)
        if error:
            self.show_error(error)

    def _set_avatar(self, path) -> str | None:
        """The document's answer to an avatar change: None when it took it, else why not."""
        from ..io.avatar import AvatarError

        try:
            result = self.doc.set_avatar(path)
        except AvatarError as exc:  # the document refuses with an EditResult; this is a backstop
            return str(exc)
        except OSError as exc:
            return f"{Path(path).name} could not be read: {exc.strerror or exc}."
        if result.accepted or result.unchanged:
            return None
        return result.reason

    def _avatar_changed(self) -> None:
        self.actions["mapping"].setEnabled(self.doc.avatar_session.avatar is not None)

    def show_mapping(self) -> None:
        if self.doc is not None and self.doc.avatar_session.avatar is not None:
            self.show_mapping_dialog()

    # -- keys ------------------------------------------------------------------------------
    def _target_keys(self) -> list[int]:
        selected = self.state.selected_keys
        if selected:
            return sorted(selected)
        return [self.state.frame] if self.doc.is_key(self.state.frame) else []

    def _report(self, result, done: str = "") -> bool:
        """Put a document edit's answer in the status bar (its reason when refused, else
        `done` and the document's note); True when the edit was made."""
        text = edit_message(result, done)
        if text:
            self.show_message(text)
        return bool(result.accepted)

    def add_key(self) -> None:
        frame = self.state.frame
        self._report(self.doc.add_key(frame), f"Frame {frame} is now a key.")

    def delete_keys(self) -> None:
        frames = self._target_keys()
        if self._report(self.doc.delete_keys(frames), f"Deleted {plural(len(frames), 'key')}."):
            self.state.set_selected_keys(())

    def copy_keys(self) -> None:
        frames = self._target_keys()
        if frames:
            first = frames[0]
            self._clipboard = {f - first: self.doc.key(f) for f in frames}
            self.show_message(f"Copied {plural(len(frames), 'key')}.")
            self._update_enabled()

    def paste_keys(self) -> None:
        """Paste the copied keys from the playhead on; the document leaves out those that
        would land past the end and says so."""
        if not self._clipboard:
            return
        start = self.state.frame
        poses = {start + off: pose for off, pose in self._clipboard.items()}
        result = self.doc.paste_keys(poses)
        pasted = [f for f in poses if self.doc.is_key(f)] if result.accepted else []
        if self._report(result, f"Pasted {plural(len(pasted), 'key')} at frame {start}."):
            self.state.set_selected_keys(pasted)

    def duplicate_key(self) -> None:
        frames = self._target_keys()
        if len(frames) != 1:
            return
        src = frames[0]
        dst = self.state.frame
        if dst == src or self.doc.is_key(dst):
            free = [f for f in range(src + 1, self.doc.frame_count) if not self.doc.is_key(f)]
            if not free:
                self.show_message("No free frame after this key to duplicate it to.")
                return
            dst = free[0]
        done = f"Duplicated the key at frame {src} to frame {dst}."
        if self._report(self.doc.duplicate_key(src, dst), done):
            self.state.set_selected_keys({dst})
            self.state.set_frame(dst)

    def prev_key(self) -> None:
        previous, _ = neighbour_keys(self.doc.key_frames(), self.state.frame)
        if previous is not None:
            self.state.set_frame(previous)

    def next_key(self) -> None:
        _, following = neighbour_keys(self.doc.key_frames(), self.state.frame)
        if following is not None:
            self.state.set_frame(following)

    def _swap(self, pair: str) -> None:
        self.doc.swap_sides(self.state.frame, pair)

    def _timeline_menu(self, global_pos, frame: int) -> None:
        menu = QMenu(self)
        if not self.doc.is_key(frame):
            menu.addAction(
                f"Add Key at Frame {frame}", lambda: (self.state.set_frame(frame), self.add_key())
            )
        menu.addActions([self.actions[n] for n in ("copy", "paste", "duplicate", "delete_keys")])
        menu.exec(global_pos)

    # -- playback --------------------------------------------------------------------------
    def _set_loop(self, on: bool) -> None:
        self.player.loop = bool(on)

    def _on_playing(self, playing: bool) -> None:
        from PySide6.QtWidgets import QStyle

        pixmap = (
            QStyle.StandardPixmap.SP_MediaPause if playing else QStyle.StandardPixmap.SP_MediaPlay
        )
        self.actions["play"].setIcon(self.style().standardIcon(pixmap))
        self.actions["play"].setText("&Pause" if playing else "&Play")

    # -- settings --------------------------------------------------------------------------
    def settings_dialog(self) -> None:
        dialog = SettingsDialog(self.doc.settings, self)
        if dialog.exec():
            changes = dialog.changes(self.doc.settings)
            if changes:
                try:
                    self.doc.set_settings(**changes)
                except ValueError as exc:
                    self.show_error(str(exc))

    # -- exports ---------------------------------------------------------------------------
    def _fill_exports(self) -> None:
        for export in EXPORTS:
            self.export_menu.addAction(export.label, lambda e=export: self.export_dialog(e))

    def ask_export_path(self, export) -> str:
        start = str(Path(self._last_dir()) / f"{self.doc.display_name}{export.suffix}")
        title = f"Export {export.label.rstrip('…')}"
        path, _ = QFileDialog.getSaveFileName(self, title, start, export.pattern)
        if path and not path.lower().endswith(export.suffix):
            path += export.suffix
        return path

    def export_dialog(self, export) -> None:
        path = self.ask_export_path(export)
        if path:
            self.run_export(export, path)

    def run_export(self, export, path, *, cancel_at: float | None = None) -> bool:
        """Run an export with a cancellable progress dialog; True when the file was written.
        `cancel_at` presses Cancel once progress reaches that fraction (for tests)."""
        self.player.pause()
        path = Path(path)
        dialog = QProgressDialog(f"Exporting {path.name}…", "Cancel", 0, 1000, self)
        dialog.setWindowTitle("Export")
        dialog.setWindowModality(Qt.WindowModality.WindowModal)
        dialog.setMinimumDuration(0)
        dialog.setAutoClose(False)
        dialog.setAutoReset(False)

        def progress(fraction: float) -> bool:
            if cancel_at is not None and fraction >= cancel_at:
                dialog.cancel()
            dialog.setValue(int(1000 * min(max(fraction, 0.0), 1.0)))
            QApplication.processEvents()
            return not dialog.wasCanceled()

        try:
            done = export.run(self.doc, path, progress)
        except (OSError, ValueError) as exc:
            dialog.close()
            self.show_error(f"Could not export {path.name}: {exc}")
            return False
        dialog.close()
        self.show_message(
            f"Exported {path.name}." if done else "Export cancelled; nothing was written."
        )
        return done

    # -- help ------------------------------------------------------------------------------
    def about(self) -> None:
        AboutDialog(app_version(), self).exec()

    def open_guide(self) -> None:
        GuideDialog(self).show()

    # -- drag and drop ---------------------------------------------------------------------
    @staticmethod
    def _usable_drop(paths) -> Path | None:
        """The first dropped file that is a project or an avatar."""
        for path in map(Path, paths):
            if path.suffix.lower() == ".stick" or path.suffix.lower() in AVATAR_SUFFIXES:
                return path
        return None

    @classmethod
    def _dropped_path(cls, event) -> Path | None:
        urls = event.mimeData().urls() if event.mimeData().hasUrls() else []
        return cls._usable_drop(u.toLocalFile() for u in urls if u.isLocalFile())

    def _open_dropped(self, paths) -> None:
        path = self._usable_drop(paths)
        if path is None or self.doc is None:
            self.show_message("Drop a .stick project or a .glb, .gltf, .vrm or .md5mesh avatar.")
            return
        # act after the drop returns, so a dialog does not run inside the drag's event loop
        if path.suffix.lower() == ".stick":
            QTimer.singleShot(0, lambda: self.open_path(path))
        else:
            QTimer.singleShot(0, lambda: self.import_avatar(path))

    def dragEnterEvent(self, event) -> None:  # noqa: N802
        if self._dropped_path(event) is not None and self.doc is not None:
            event.acceptProposedAction()

    def dropEvent(self, event) -> None:  # noqa: N802
        path = self._dropped_path(event)
        if path is None:
            return
        event.acceptProposedAction()
        self._open_dropped([path])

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

    def closeEvent(self, event) -> None:  # noqa: N802
        if not self.maybe_save():
            event.ignore()
            return
        self.player.pause()
        self.save_layout()
        if self.doc is not None:
            self.doc.discard_recovery()
        event.accept()
