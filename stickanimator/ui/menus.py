"""The main window's actions (text, shortcut, tip, and which controller answers) and its
menus, as tables."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from PySide6.QtGui import QAction, QIcon, QKeySequence
from PySide6.QtWidgets import QMenu, QStyle

from ..core.anatomy import PART_NAMES, label_capitalised
from ..resources import resource_path
from .exports import EXPORTS, import_motion_dialog

if TYPE_CHECKING:
    from .main_window import MainWindow

Shortcut = QKeySequence.StandardKey | str | None


@dataclass(frozen=True)
class Menus:
    edit: QMenu
    recent: QMenu
    examples: QMenu
    export: QMenu
    undo_stand_in: QAction  # replaced by the document's undo and redo actions


def make_actions(w: MainWindow) -> dict[str, QAction]:
    """Every action of the window by name, added to the window so their shortcuts work
    while the menu bar is hidden or a dock has focus."""
    K = QKeySequence.StandardKey
    files, editing, playback, avatar = w.files, w.editing, w.playback, w.avatar_control
    reference = w.reference
    # name, text, slot, shortcut, tip
    table: list[tuple[str, str, Callable[..., object], Shortcut, str]] = [
        ("new", "&New", files.new_project, K.New, "Start a new, empty project"),
        ("open", "&Open…", files.open_dialog, K.Open, "Open a .stick project"),
        ("save", "&Save", files.save, K.Save, "Save the project"),
        ("save_as", "Save &As…", files.save_as, K.SaveAs, "Save the project under a new name"),
        ("import_avatar", "&Import Avatar…", avatar.import_avatar_dialog, "Ctrl+I",
         "Use a glTF, GLB, VRM or MD5 character"),
        ("default_avatar", "Use &Default Avatar", avatar.use_default_avatar, None,
         "Go back to the built-in avatar"),
        ("quit", "&Quit", w.close, K.Quit, "Quit StickAnimator"),
        ("copy", "&Copy Keys", editing.copy_keys, K.Copy, "Copy the selected keys"),
        ("paste", "&Paste Keys", editing.paste_keys, K.Paste, "Paste keys at the playhead"),
        ("duplicate", "D&uplicate Key", editing.duplicate_key, "Ctrl+D",
         "Copy the selected key to the playhead (or the next free frame)"),
        ("delete_keys", "&Delete Keys", editing.delete_keys, K.Delete, "Delete the selected keys"),
        ("clear_pose", "C&lear Pose", lambda: w.sketch.clear_pose(), None,
         "Remove every part of this frame's pose"),
        ("swap_arms", "Swap Left and Right &Arms", lambda: editing.swap("arms"), None, ""),
        ("swap_legs", "Swap Left and Right &Legs", lambda: editing.swap("legs"), None, ""),
        ("settings", "Project &Settings…", editing.settings_dialog, K.Preferences, ""),
        ("cycle_facing", "&Next Facing", editing.cycle_facing, "Shift+F",
         "Turn this key to the next facing: front, three-quarter, profile, back, … auto"),
        ("mirror_pose", "&Mirror Pose", editing.mirror_pose, "Ctrl+M",
         "Exchange left and right across the torso"),
        ("zoom_in", "Zoom &In", lambda: w.sketch.zoom_by(1.25), K.ZoomIn, ""),
        ("zoom_out", "Zoom &Out", lambda: w.sketch.zoom_by(0.8), K.ZoomOut, ""),
        ("reset_zoom", "&Reset Sketch View", w.sketch.reset_view, "Ctrl+0", ""),
        ("onion", "&Onion Skin", w.state.set_onion, "O",
         "Show the previous and next keys faintly"),
        ("skeleton", "S&keleton Overlay", w.avatar_view.set_show_skeleton, "Shift+K",
         "Show the avatar's bones, coloured by the limb they follow"),
        ("front_view", "&Front View", w.avatar_view.front_view, "F",
         "Look at the avatar from the front"),
        ("mapping", "Avatar &Mapping…", avatar.show_mapping, None,
         "Which joints each part drives"),
        ("play", "&Play", w.player.toggle, "Space", "Play or pause"),
        ("loop", "&Loop", playback.set_loop, "L", "Play in a loop"),
        ("add_key", "&Add Key", editing.add_key, "K", "Make the playhead's pose a key"),
        ("prev_key", "Pre&vious Key", playback.prev_key, "Ctrl+Left", "Go to the previous key"),
        ("next_key", "Ne&xt Key", playback.next_key, "Ctrl+Right", "Go to the next key"),
        ("prev_frame", "Previous F&rame", lambda: playback.step(-1), "Left", ""),
        ("next_frame", "Next &Frame", lambda: playback.step(1), "Right", ""),
        ("first_frame", "F&irst Frame", playback.first_frame, "Home", "Go to the first frame"),
        ("last_frame", "Las&t Frame", playback.last_frame, "End", "Go to the last frame"),
        ("easing_default", "&Project Default", lambda: playback.set_easing(None), None,
         "The selected keys follow the project's interpolation"),
        ("easing_spline", "&Spline", lambda: playback.set_easing("spline"), None,
         "A smooth curve through the keys (diamond)"),
        ("easing_linear", "&Linear", lambda: playback.set_easing("linear"), None,
         "Constant speed to the next key (triangle)"),
        ("easing_smooth", "S&mooth (Ease In and Out)", lambda: playback.set_easing("smooth"),
         None, "Ease out of the key and into the next (circle)"),
        ("easing_hold", "&Hold (Step)", lambda: playback.set_easing("hold"), None,
         "The pose holds until the next key (square)"),
        ("cycle_easing", "Next &Easing", playback.cycle_easing, "E",
         "Give the selected keys the next easing"),
        ("play_to_last_key", "Play to the Last &Key", playback.play_to_last_key, None,
         "The playback range ends at the last key"),
        ("zoom_timeline_in", "Zoom Timeline In", lambda: w.timeline.set_zoom(
            w.timeline.zoom * 1.25), None, "Ctrl+wheel on the timeline does the same"),
        ("zoom_timeline_out", "Zoom Timeline Out", lambda: w.timeline.set_zoom(
            w.timeline.zoom * 0.8), None, "Ctrl+wheel on the timeline does the same"),
        ("guide", "&User Guide", w.open_guide, K.HelpContents, ""),
        ("about", "&About StickAnimator", w.about, None, ""),
        ("next_reading", "Next Depth &Reading", w.readings.next_reading, "R",
         "Show the selected part's next most likely depth (toward or away from you)"),
        ("load_reference", "&Load…", reference.load_dialog, None,
         "Show a picture or video under the sketch to trace from"),
        ("reference_settings", "&Opacity, Scale and Offset…", reference.show_dialog, None,
         "Place the reference picture under the sketch"),
        ("remove_reference", "&Remove", reference.remove, None, "Remove the reference picture"),
        ("trace_pose", "&Trace Pose", reference.trace_pose, "Ctrl+T",
         "Make a key at this frame from the person in the reference"),
        ("trace_every", "Trace &Every N Frames…", reference.trace_every, None,
         "Make keys over a range of the reference video"),
    ]  # fmt: skip
    checkable = {"onion", "skeleton", "loop"}
    actions: dict[str, QAction] = {}
    for name, text, slot, shortcut, tip in table:
        action = QAction(text, w)
        if shortcut is not None:
            action.setShortcut(shortcut)
        action.setCheckable(name in checkable)
        if tip:
            action.setStatusTip(tip)
            keys = action.shortcut().toString(QKeySequence.SequenceFormat.NativeText)
            action.setToolTip(f"{tip} ({keys})" if keys else tip)
        action.triggered.connect(slot)
        actions[name] = action
        w.addAction(action)
    actions["loop"].setChecked(True)
    _set_icons(w, actions)
    return actions


def _set_icons(w: MainWindow, actions: dict[str, QAction]) -> None:
    pixmaps = {
        "play": QStyle.StandardPixmap.SP_MediaPlay,
        "first_frame": QStyle.StandardPixmap.SP_MediaSkipBackward,
        "last_frame": QStyle.StandardPixmap.SP_MediaSkipForward,
        "prev_key": QStyle.StandardPixmap.SP_MediaSeekBackward,
        "next_key": QStyle.StandardPixmap.SP_MediaSeekForward,
        "loop": QStyle.StandardPixmap.SP_BrowserReload,
        "delete_keys": QStyle.StandardPixmap.SP_TrashIcon,
    }
    for name, pixmap in pixmaps.items():
        actions[name].setIcon(w.style().standardIcon(pixmap))
    for name, icon in (("add_key", "key.svg"), ("onion", "onion.svg")):
        actions[name].setIcon(QIcon(str(resource_path("icons", icon))))


def make_menus(w: MainWindow) -> Menus:
    bar = w.menuBar()
    act = w.named_actions
    file_menu = bar.addMenu("&File")
    file_menu.addActions([act["new"], act["open"]])
    recent = file_menu.addMenu("Open &Recent")
    recent.aboutToShow.connect(w.files.fill_recent)
    examples = file_menu.addMenu("Open E&xample")
    file_menu.addSeparator()
    file_menu.addActions([act["save"], act["save_as"]])
    file_menu.addSeparator()
    file_menu.addActions([act["import_avatar"], act["default_avatar"]])
    file_menu.addAction("Import &Motion (BVH)…", functools.partial(import_motion_dialog, w))
    _reference_menu(w, file_menu)
    export = file_menu.addMenu("&Export")
    for item in EXPORTS:
        export.addAction(item.label, functools.partial(w.files.export_dialog, item))
    file_menu.addSeparator()
    file_menu.addAction(act["quit"])

    edit = bar.addMenu("&Edit")
    undo_stand_in = edit.addAction("Undo")
    undo_stand_in.setEnabled(False)
    edit.addSeparator()
    edit.addActions([act["copy"], act["paste"], act["duplicate"], act["delete_keys"]])
    edit.addSeparator()
    erase = edit.addMenu("&Erase Part")
    for name in PART_NAMES:
        action = erase.addAction(
            label_capitalised(name), functools.partial(w.sketch.erase_part, name)
        )
        act[f"erase_{name}"] = action
    edit.addActions([act["clear_pose"], act["swap_arms"], act["swap_legs"]])
    edit.addAction(act["next_reading"])
    facing = edit.addMenu("&Facing")
    facing.aboutToShow.connect(functools.partial(w.editing.fill_facing_menu, facing))
    w.editing.fill_facing_menu(facing)
    edit.addAction(act["mirror_pose"])
    for kind, text in (
        ("copy", "Cop&y Limb"),
        ("paste", "Paste Li&mb"),
        ("paste_mirrored", "Paste Limb Mi&rrored"),
    ):
        limb_menu = edit.addMenu(text)
        limb_menu.aboutToShow.connect(functools.partial(w.editing.fill_limb_menu, limb_menu, kind))
        w.editing.fill_limb_menu(limb_menu, kind)
    edit.addSeparator()
    edit.addAction(act["settings"])

    view = bar.addMenu("&View")
    view.addActions([act["zoom_in"], act["zoom_out"], act["reset_zoom"], act["onion"]])
    view.addSeparator()
    view.addActions([act["front_view"], act["skeleton"], act["mapping"]])
    view.addSeparator()
    view.addAction(w.timeline_dock.toggleViewAction())
    view.addAction(w.curves_dock.toggleViewAction())
    view.addSeparator()
    _reference_menu(w, view)

    anim = bar.addMenu("&Animation")
    anim.addActions([act["play"], act["loop"]])
    anim.addSeparator()
    anim.addActions([act["add_key"], act["prev_key"], act["next_key"]])
    easing = anim.addMenu("Key &Easing")
    easing.addActions([act[n] for n in ("easing_default", "easing_spline", "easing_linear")])
    easing.addActions([act[n] for n in ("easing_smooth", "easing_hold", "cycle_easing")])
    anim.addAction(act["play_to_last_key"])
    anim.addActions([act["zoom_timeline_in"], act["zoom_timeline_out"]])
    anim.addSeparator()
    anim.addActions([act["first_frame"], act["prev_frame"], act["next_frame"], act["last_frame"]])

    edit.addSeparator()
    edit.addActions([act["trace_pose"], act["trace_every"]])

    help_menu = bar.addMenu("&Help")
    help_menu.addActions([act["guide"], act["about"]])
    return Menus(edit, recent, examples, export, undo_stand_in)


def _reference_menu(w: MainWindow, parent: QMenu) -> QMenu:
    """File ▸ Reference and View ▸ Reference: the same actions in both."""
    menu = parent.addMenu("Re&ference")
    act = w.named_actions
    menu.addActions([act["load_reference"], act["reference_settings"], act["remove_reference"]])
    menu.addSeparator()
    menu.addActions([act["trace_pose"], act["trace_every"]])
    return menu
