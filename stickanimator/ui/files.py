"""The files controller: new, open, save, save as, recent files, examples, crash recovery,
exports and files dropped on the window."""

from __future__ import annotations

import enum
import functools
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import QApplication, QDialog, QMessageBox, QProgressDialog

from ..resources import resource_path
from .controller import Controller
from .dialogs import ask_choice
from .exports import Export, ExportOptions

if TYPE_CHECKING:
    from ..document.autosave import RecoveredProject

MAX_RECENT = 8
AVATAR_SUFFIXES = (".glb", ".gltf", ".vrm", ".md5mesh")


class InUseAnswer(enum.Enum):
    """What to do with a project another window or process has open."""

    READ_ONLY = "Open Read-Only"
    ANYWAY = "Open Anyway"
    CANCEL = "Cancel"


class OverwriteAnswer(enum.Enum):
    """What to do when saving would overwrite a change made elsewhere or a read-only file."""

    OVERWRITE = "Overwrite"
    SAVE_AS = "Save As…"
    CANCEL = "Cancel"


_ROLE = QMessageBox.ButtonRole
Answer = TypeVar("Answer", InUseAnswer, OverwriteAnswer)


class FileController(Controller):
    # -- questions (the window's ask_* methods call these; tests answer there) -------------
    def ask_file_in_use(self, text: str) -> InUseAnswer:
        choices = [
            (InUseAnswer.READ_ONLY, _ROLE.AcceptRole),
            (InUseAnswer.ANYWAY, _ROLE.DestructiveRole),
            (InUseAnswer.CANCEL, _ROLE.RejectRole),
        ]
        return self._ask(text, choices, InUseAnswer.CANCEL)

    def ask_overwrite(self, text: str) -> OverwriteAnswer:
        choices = [
            (OverwriteAnswer.OVERWRITE, _ROLE.DestructiveRole),
            (OverwriteAnswer.SAVE_AS, _ROLE.AcceptRole),
            (OverwriteAnswer.CANCEL, _ROLE.RejectRole),
        ]
        return self._ask(text, choices, OverwriteAnswer.CANCEL, default=1)

    def _ask(
        self,
        text: str,
        choices: list[tuple[Answer, QMessageBox.ButtonRole]],
        cancel: Answer,
        default: int = 0,
    ) -> Answer:
        named = [(answer.value, role) for answer, role in choices]
        index = ask_choice(self.window, "StickAnimator", text, named, default)
        return choices[index][0] if index is not None else cancel

    # -- the current file ------------------------------------------------------------------
    def maybe_save(self) -> bool:
        """True when it is fine to drop the current document (saved, discarded, or clean)."""
        if not self.has_document or not self.doc.is_dirty:
            return True
        answer = self.window.ask_save_changes()
        if answer == QMessageBox.StandardButton.Save:
            return self.save()
        return answer == QMessageBox.StandardButton.Discard

    def new_project(self) -> None:
        if not self.maybe_save():
            return
        self.window.player.pause()
        self.doc.new()
        self.after_load()
        self.window.show_message("New project. Draw the torso from just below the head downwards.")

    def open_dialog(self) -> None:
        if not self.maybe_save():
            return
        path = self.window.ask_open_path()
        if path:
            self.open_path(path, ask=False)

    def open_path(self, path: str | Path, *, ask: bool = True) -> bool:
        """Open a project; on failure say why and keep the current one. A file another
        window has open is opened read-only or anyway, as the user answers."""
        from ..document.projectfile import FileInUse
        from ..io.stickfile import StickFileError  # the file layer loads after the window

        if ask and not self.maybe_save():
            return False
        self.window.player.pause()
        name = Path(path).name
        options = {"lock": not self._is_example(path)}
        try:
            try:
                self.doc.open(path, **options)
            except FileInUse as exc:
                answer = self.window.ask_file_in_use(
                    f"{exc} Open it read-only (saving then asks for a new name), or anyway?"
                )
                if answer is InUseAnswer.CANCEL:
                    return False
                self.doc.open(path, read_only=answer is InUseAnswer.READ_ONLY, anyway=True)
        except StickFileError as exc:
            self.window.show_error(f"Could not open {name}: {exc}")
            return False
        except OSError as exc:
            self.window.show_error(f"Could not open {name}: {exc.strerror or exc}.")
            return False
        self.after_load()
        self._add_recent(path)
        read_only = " (read-only: Save asks for a new name)" if self.doc.is_read_only else ""
        self.window.show_message(f"Opened {name}{read_only}.")
        return True

    def open_example(self, path: Path) -> None:
        if self.open_path(path):
            self.window.show_message(
                f"Opened the example {path.stem}. Save As to keep your changes."
            )

    def after_load(self) -> None:
        """A whole new project is in the document: the playhead and selection start over."""
        state = self.window.state
        state.set_selection(None)
        state.set_selected_keys(())
        state.set_frame_count(self.doc.frame_count)
        state.set_frame(0)
        self.window.sketch.refresh()
        self.window.update_title()
        self.window.update_enabled()

    def save(self) -> bool:
        path = self.doc.file_path
        if path is None or self._is_example(path) or self.doc.is_read_only:
            return self.save_as()
        return self._save_to(path)

    def save_as(self) -> bool:
        path = self.window.ask_save_path()
        return bool(path) and self._save_to(path)

    def _save_to(self, path: str | Path, overwrite: bool = False) -> bool:
        from ..document.projectfile import FileInUse, SaveConflict

        name = Path(path).name
        try:
            self.doc.save(path, overwrite=overwrite)
        except SaveConflict as exc:
            answer = self.window.ask_overwrite(
                f"{exc} Overwrite it, or save your work under a new name?"
            )
            if answer is OverwriteAnswer.OVERWRITE:
                return self._save_to(path, overwrite=True)
            return answer is OverwriteAnswer.SAVE_AS and self.save_as()
        except FileInUse as exc:
            self.window.show_error(f"Could not save {name}: {exc} Choose another name.")
            return False
        except OSError as exc:
            self.window.show_error(f"Could not save {name}: {exc.strerror or exc}.")
            return False
        except ValueError as exc:
            self.window.show_error(f"Could not save {name}: {exc}")
            return False
        self._add_recent(path)
        self.window.show_message(f"Saved {name}.")
        self.window.update_title()
        return True

    def autosave_failed(self, path: str, reason: str, count: int) -> None:
        """An autosave could not be written: a status-bar warning the first time, a dialog
        naming where and why once it has failed AUTOSAVE_FAILURES_SHOWN times in a row."""
        from ..document.autosave import AUTOSAVE_FAILURES_SHOWN

        if count == 1:
            self.window.show_message(
                f"Autosave failed ({reason}). Your work is still open; save it to keep it."
            )
        elif count == AUTOSAVE_FAILURES_SHOWN:
            self.window.show_error(
                f"Autosave has failed {count} times in a row. It tried to write {path}: "
                f"{reason}. Your work is still open; save it (File > Save As) to keep it."
            )

    def offer_recovery(self, entry: RecoveredProject) -> bool:
        """Ask whether to recover an autosave; recover it or throw it away. True when
        recovered."""
        from ..io.stickfile import StickFileError

        if not self.window.ask_recover(entry.description):
            self.doc.autosave.discard_recovered(entry)
            return False
        try:
            self.doc.recover(entry)
        except (StickFileError, OSError) as exc:
            self.window.show_error(f"The autosaved work could not be recovered: {exc}")
            return False
        self.after_load()
        self.window.show_message("Recovered the unsaved work. Save it to keep it.")
        return True

    # -- recent files and examples ---------------------------------------------------------
    def last_dir(self) -> str:
        return str(self.window.settings.value("files/last_dir", str(Path.home())))

    @staticmethod
    def _is_example(path: str | Path) -> bool:
        try:
            return Path(path).resolve().is_relative_to(resource_path("examples").resolve())
        except (OSError, ValueError):
            return False

    def recent_files(self) -> list[str]:
        value = self.window.settings.value("files/recent", [])
        if isinstance(value, str):
            return [value]
        return [str(v) for v in value] if isinstance(value, list) else []

    def _add_recent(self, path: str | Path) -> None:
        path = str(Path(path).resolve())
        if self._is_example(path):
            return
        recent = [p for p in self.recent_files() if p != path]
        settings = self.window.settings
        settings.setValue("files/recent", [path, *recent][:MAX_RECENT])
        settings.setValue("files/last_dir", str(Path(path).parent))

    def fill_recent(self) -> None:
        menu = self.window.recent_menu
        menu.clear()
        recent = [p for p in self.recent_files() if Path(p).exists()]
        for path in recent:
            menu.addAction(Path(path).name, functools.partial(self.open_path, path)).setStatusTip(
                path
            )
        if not recent:
            menu.addAction("(none)").setEnabled(False)
        else:
            menu.addSeparator()
            menu.addAction("Clear Menu", self._clear_recent)

    def _clear_recent(self) -> None:
        self.window.settings.setValue("files/recent", [])

    def fill_examples(self) -> None:
        menu = self.window.examples_menu
        examples = sorted(resource_path("examples").glob("*.stick"))
        for path in examples:
            title = path.stem.replace("_", " ").replace("-", " ").capitalize()
            menu.addAction(title, functools.partial(self.open_example, path))
        menu.setEnabled(bool(examples))

    # -- exports ---------------------------------------------------------------------------
    def export_dialog(self, export: Export) -> None:
        path = self.window.ask_export_path(export)
        if not path:
            return
        options = self.ask_export_options(export, Path(path).name)
        if options is not None:
            self.run_export(export, path, options)

    def ask_export_options(self, export: Export, name: str) -> ExportOptions | None:
        """The frames and (for pictures) size of an export, asked in a dialog that starts
        at the last size used for this format; None when cancelled."""
        from ..io.video_export import SIZE_FOR
        from .dialogs import ExportOptionsDialog

        settings = self.window.settings
        key = f"export/size{export.suffix}"
        size = None
        if export.pictures:
            default = SIZE_FOR[export.suffix]
            stored = settings.value(key, [])
            size = default
            if isinstance(stored, list | tuple) and len(stored) == 2:
                try:
                    size = (int(stored[0]), int(stored[1]))
                except (TypeError, ValueError):
                    pass  # a settings file edited by hand: the format's default
            if export.suffix == ".mp4":
                size = (size[0] // 2 * 2, size[1] // 2 * 2)
        doc_settings = self.doc.settings
        playback = doc_settings.playback.frames(doc_settings.duration_frames, self.doc.key_frames())
        dialog = ExportOptionsDialog(
            f"Export {name}",
            self.doc.frame_count,
            playback,
            size,
            even=export.suffix == ".mp4",
            parent=self.window,
        )
        if dialog.exec() != QDialog.DialogCode.Accepted:
            return None
        options = dialog.options()
        if options.size is not None:
            settings.setValue(key, list(options.size))
        return options

    def run_export(
        self,
        export: Export,
        path: str | Path,
        options: ExportOptions | None = None,
        *,
        cancel_at: float | None = None,
    ) -> bool:
        """Run an export with a cancellable progress dialog; True when the file was written.
        `cancel_at` presses Cancel once progress reaches that fraction (for tests)."""
        self.window.player.pause()
        path = Path(path)
        dialog = QProgressDialog(f"Exporting {path.name}…", "Cancel", 0, 1000, self.window)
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

        from .render import RenderError

        try:
            done = export.run(self.doc, path, progress, options or ExportOptions())
        except (OSError, ValueError, RenderError) as exc:
            dialog.close()
            self.window.show_error(f"Could not export {path.name}: {exc}")
            return False
        dialog.close()
        self.window.show_message(
            f"Exported {path.name}." if done else "Export cancelled; nothing was written."
        )
        return done

    # -- dropped files ---------------------------------------------------------------------
    @staticmethod
    def usable_drop(paths: Iterable[str | Path]) -> Path | None:
        """The first dropped file that is a project or an avatar."""
        for path in map(Path, paths):
            if path.suffix.lower() == ".stick" or path.suffix.lower() in AVATAR_SUFFIXES:
                return path
        return None

    def open_dropped(self, paths: Iterable[str | Path]) -> None:
        path = self.usable_drop(paths)
        if path is None or not self.has_document:
            self.window.show_message(
                "Drop a .stick project or a .glb, .gltf, .vrm or .md5mesh avatar."
            )
            return
        # act after the drop returns, so a dialog does not run inside the drag's event loop
        if path.suffix.lower() == ".stick":
            QTimer.singleShot(0, lambda: self.open_path(path))
        else:
            QTimer.singleShot(0, lambda: self.window.avatar_control.import_avatar(path))
