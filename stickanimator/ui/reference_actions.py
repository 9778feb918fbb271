"""The reference's actions: Load, its placement dialog, Remove, Trace Pose and Trace Every N
Frames. Every change is the document's answer (one undo command); tracing asks the io
layer's tracer (`io.video_import`) and, without the `video` extra, says in one sentence how to
install it."""

from __future__ import annotations

from contextlib import ExitStack
from typing import TYPE_CHECKING

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QApplication,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QProgressDialog,
    QPushButton,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from ..core.project import REFERENCE_OFFSET_MAX, REFERENCE_SCALE_RANGE
from .controller import Controller
from .dialogs import finish_form_dialog
from .messages import plural
from .reference import ReferenceLayer

if TYPE_CHECKING:
    from ..core.pose import Pose
    from ..document.change import Change
    from ..document.document import ProjectDocument
    from ..io.reference_media import ReferenceVideo
    from .main_window import MainWindow

#: Trace Every N Frames' first suggestion.
DEFAULT_EVERY = 10
NO_REFERENCE = "Load a reference picture or video first (File ▸ Reference ▸ Load)."


class _Cancelled(Exception):
    """The user cancelled a trace."""


class ReferenceDialog(QDialog):
    """Opacity, scale and offset of the reference, and Remove; it follows the document."""

    def __init__(self, doc: ProjectDocument, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Reference")
        self._doc = doc
        self._held = ExitStack()
        self.opacity = QSlider(Qt.Orientation.Horizontal)
        self.opacity.setRange(0, 100)
        self.opacity.setAccessibleName("Reference opacity")
        self.scale = QDoubleSpinBox(decimals=3, singleStep=0.05)
        self.scale.setRange(*REFERENCE_SCALE_RANGE)
        self.offset_x = QDoubleSpinBox(decimals=1, singleStep=10.0)
        self.offset_y = QDoubleSpinBox(decimals=1, singleStep=10.0)
        for box in (self.offset_x, self.offset_y):
            box.setRange(-REFERENCE_OFFSET_MAX, REFERENCE_OFFSET_MAX)
        for box in (self.scale, self.offset_x, self.offset_y):
            box.setKeyboardTracking(False)  # a typed number is one edit, not one per key
        self.remove = QPushButton("&Remove")
        offset = QHBoxLayout()
        offset.addWidget(self.offset_x)
        offset.addWidget(self.offset_y)
        form = QFormLayout()
        form.addRow("Opacity", self.opacity)
        form.addRow("Scale (units per pixel)", self.scale)
        form.addRow("Centre (x, y)", offset)
        form.addRow(QLabel("Ctrl+Shift-drag the picture in the sketch to move it."))
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.addButton(self.remove, QDialogButtonBox.ButtonRole.ActionRole)
        buttons.rejected.connect(self.close)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(buttons)
        self.read()
        # a slider held down is one live gesture: its edits merge into one undo step
        self.opacity.sliderPressed.connect(lambda: self._held.enter_context(doc.gesture()))
        self.opacity.sliderReleased.connect(self._held.close)
        self.opacity.valueChanged.connect(lambda v: doc.set_reference_placement(opacity=v / 100.0))
        self.scale.valueChanged.connect(lambda v: doc.set_reference_placement(scale=v))
        self.offset_x.valueChanged.connect(self._offset_changed)
        self.offset_y.valueChanged.connect(self._offset_changed)
        self.remove.clicked.connect(doc.remove_reference)
        doc.changed.connect(self._on_changed)
        self._following = True  # connected to the document until the dialog is done

    def _offset_changed(self, _value: float) -> None:
        self._doc.set_reference_placement(offset=(self.offset_x.value(), self.offset_y.value()))

    def _on_changed(self, change: Change) -> None:
        if change.reference:
            self.read()

    def read(self) -> None:
        """Show the document's values (without sending them back)."""
        ref = self._doc.reference
        widgets = (self.opacity, self.scale, self.offset_x, self.offset_y, self.remove)
        for widget in widgets:
            widget.blockSignals(True)
            widget.setEnabled(ref is not None)
        if ref is not None:
            self.opacity.setValue(round(ref.opacity * 100))
            self.scale.setValue(ref.scale)
            self.offset_x.setValue(ref.offset[0])
            self.offset_y.setValue(ref.offset[1])
        for widget in widgets:
            widget.blockSignals(False)

    def done(self, result: int) -> None:
        self._held.close()
        if self._following:
            self._following = False
            self._doc.changed.disconnect(self._on_changed)
        super().done(result)


class TraceRangeDialog(QDialog):
    """From, to and every how many frames a Trace Every N Frames covers."""

    def __init__(self, first: int, last: int, end: int, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Trace Every N Frames")
        self.start = QSpinBox(minimum=0, maximum=end, value=first)
        self.stop = QSpinBox(minimum=0, maximum=end, value=last)
        self.every = QSpinBox(minimum=1, maximum=max(end, 1), value=DEFAULT_EVERY)
        form = QFormLayout()
        form.addRow("From frame", self.start)
        form.addRow("To frame", self.stop)
        form.addRow("A key every", self.every)
        form.addRow(QLabel("Keys also go where the motion changes most."))
        finish_form_dialog(self, form)

    def answer(self) -> tuple[int, int, int]:
        a, b = sorted((self.start.value(), self.stop.value()))
        return a, b, self.every.value()


class ReferenceController(Controller):
    """Answers the reference actions of the window's menus."""

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self.layer = ReferenceLayer(window.sketch, window.state)
        self.layer.message.connect(window.show_message)
        self.dialog: ReferenceDialog | None = None

    def set_document(self, doc: ProjectDocument) -> None:
        self.layer.set_document(doc)

    # -- load, place, remove ---------------------------------------------------------------------
    def load_dialog(self) -> None:
        if not self.has_document:
            return
        path = self.window.ask_reference_path()
        if path:
            self.load(path)

    def load(self, path: str) -> bool:
        done = "Loaded the reference: Ctrl+Shift-drag it to move it, Trace Pose to key it."
        return self.report(self.doc.set_reference(path), done)

    def show_dialog(self) -> None:
        if not self.has_document:
            return
        if self.dialog is None or not self.dialog.isVisible():
            self.dialog = ReferenceDialog(self.doc, self.window)
        self.dialog.show()
        self.dialog.raise_()

    def remove(self) -> None:
        if self.has_document:
            self.report(self.doc.remove_reference(), "Removed the reference.")

    # -- tracing --------------------------------------------------------------------------------
    def _cannot_trace(self) -> str | None:
        from ..io.reference_media import tracing_problem

        if not self.has_document:
            return "The project is still loading."
        problem = tracing_problem()
        if problem:
            return problem
        if self.doc.reference is None:
            return NO_REFERENCE
        if self.layer.media is None:
            return "The reference file cannot be shown, so it cannot be traced."
        return None

    def trace_pose(self) -> None:
        """A key at the playhead from the reference there."""
        problem = self._cannot_trace()
        if problem:
            self.window.show_message(problem)
            return
        from ..io.pose_detect import MediaError, VideoExtraMissing
        from ..io.video_import import trace_picture

        frame = self.window.state.frame
        rgb = self.layer.picture_at(frame)
        placement = self.layer.placement()
        if rgb is None or placement is None:
            self.window.show_message(f"The reference video has ended before frame {frame}.")
            return
        QApplication.setOverrideCursor(Qt.CursorShape.WaitCursor)
        try:
            traced = trace_picture(rgb, placement)
        except (VideoExtraMissing, MediaError) as error:
            self.window.show_message(_sentence(str(error)))
            return
        finally:
            QApplication.restoreOverrideCursor()
        if traced.pose is None:
            self.window.show_message(" ".join(traced.messages) or "No person was found.")
            return
        from ..core.tracing import faced

        result = self.doc.trace_keys({frame: faced(traced.pose, traced.yaw_deg)})
        self.report(result, " ".join((f"Traced the pose on frame {frame}.", *traced.messages)))

    def trace_every(self) -> None:
        """Keys over a range of a reference video, with progress and Cancel."""
        problem = self._cannot_trace()
        if problem:
            self.window.show_message(problem)
            return
        from ..io.reference_media import ReferenceVideo

        media = self.layer.media
        if not isinstance(media, ReferenceVideo):
            self.window.show_message("A still picture has one pose: use Trace Pose.")
            return
        doc, fps = self.doc, self.doc.settings.fps
        video_end = int(media.frame_count / media.fps * fps) - 1
        last = max(min(doc.frame_count - 1, video_end), 0)
        answer = self.window.ask_trace_range(min(self.window.state.frame, last), last)
        if answer is None:
            return
        start, stop, every = answer
        stop = min(stop, last)
        if stop <= start:
            self.window.show_message("Choose a range of at least two frames inside the video.")
            return
        keys = self._trace_range(media, start, stop, every)
        if keys is not None:
            poses, messages = keys
            result = doc.trace_keys(poses)
            done = f"Traced {plural(len(poses), 'key')} from frame {start} to {stop}."
            self.report(result, " ".join((done, *messages)))

    def _trace_range(
        self, media: ReferenceVideo, start: int, stop: int, every: int
    ) -> tuple[dict[int, Pose], tuple[str, ...]] | None:
        from ..io.pose_detect import MediaError, VideoExtraMissing
        from ..io.reference_media import ReferenceMediaError, ReferenceVideo
        from ..io.video_import import trace_frames

        placement = self.layer.placement()
        assert placement is not None  # a reference is shown (checked by the caller)
        count = stop - start + 1
        progress = QProgressDialog("Tracing the reference…", "Cancel", 0, count, self.window)
        progress.setWindowTitle("Trace Every N Frames")
        progress.setWindowModality(Qt.WindowModality.WindowModal)
        progress.setMinimumDuration(0)
        self.window.progress = progress  # tests cancel it from here
        try:
            # a decoder of its own, so the sketch's picture keeps its place meanwhile
            video = ReferenceVideo(media.path)
        except ReferenceMediaError as error:
            self.window.show_message(_sentence(str(error)))
            return None
        seconds = [self.layer.seconds_at(f) for f in range(start, stop + 1)]

        def frames():
            for rgb in video.frames_at(seconds):
                if progress.wasCanceled():
                    raise _Cancelled
                if rgb is None:
                    return  # the video ended early
                yield rgb

        def step(i: int) -> None:
            progress.setValue(i + 1)
            QApplication.processEvents()

        try:
            clip = trace_frames(frames(), self.doc.settings.fps, every, progress=step,
                                placement=placement)  # fmt: skip
        except _Cancelled:
            self.window.show_message("Tracing cancelled: no key was made.")
            return None
        except (VideoExtraMissing, MediaError) as error:
            self.window.show_message(_sentence(str(error)))
            return None
        finally:
            video.close()
            progress.close()
            self.window.progress = None
        from ..core.tracing import faced

        poses = {
            start + k: faced(key.pose, key.yaw_deg)
            for k, key in clip.keys.items()
            if key.pose is not None
        }
        if not poses:
            self.window.show_message(" ".join(clip.messages) or "No person was found.")
            return None
        return poses, clip.messages


def _sentence(text: str) -> str:
    text = text.strip()
    text = text[:1].upper() + text[1:]
    return text if text.endswith(".") else text + "."
