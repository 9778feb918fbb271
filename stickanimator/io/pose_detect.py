"""Body landmarks from photos and video frames: the one place that knows the detector.

The detector is MediaPipe BlazePose (the `stickanimator[video]` extra: mediapipe 0.10.21,
whose wheel ships the pose models, and imageio-ffmpeg to read videos). Another backend can
replace it by filling the same `core.tracing.Landmarks`: 33 image landmarks in pixels, 33
world landmarks in metres, a visibility per landmark.

Without the extra, `detector()` and `read_video()` raise `VideoExtraMissing` with one sentence
saying how to install it.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.tracing import N_LANDMARKS, Landmarks, combine_mirrored, unmirror

INSTALL_SENTENCE = (
    "tracing photos and videos needs the video extra: "
    "pip install 'stickanimator[video]' (it brings MediaPipe and a video reader)"
)
IMAGE_SUFFIXES = frozenset({".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff"})
#: BlazePose Full: the model that mediapipe 0.10.21 ships inside its wheel (no download).
MODEL_COMPLEXITY = 1
MIN_DETECTION_CONFIDENCE = 0.5
MIN_TRACKING_CONFIDENCE = 0.5
#: Read every frame twice, as it is and mirrored, and combine the two readings
#: (`core.tracing.combine_mirrored`; docs/video.md, "Mirror images").
MIRROR = True


class VideoExtraMissing(RuntimeError):
    """The `video` extra is not installed; str() is the sentence to show."""


class MediaError(ValueError):
    """A photo or video that cannot be read; str() is one sentence."""


@dataclass(frozen=True)
class VideoInfo:
    fps: float
    frame_count: int  # an estimate from the container (duration x fps)
    size: tuple[int, int]


def _mediapipe() -> Any:
    # MediaPipe's C++ and TensorFlow Lite log to stderr, which carries one line for the user
    os.environ.setdefault("GLOG_minloglevel", "2")
    os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "3")
    try:
        import mediapipe  # type: ignore[import-not-found,unused-ignore]
    except ImportError:
        raise VideoExtraMissing(INSTALL_SENTENCE) from None
    return mediapipe


@contextmanager
def _native_stderr_quiet() -> Iterator[None]:
    """MediaPipe's C++ notes go straight to file descriptor 2 (before its logging is set up,
    so no setting silences them), from its own threads, at any time while a detector lives (a
    photo's detector may note its start after its one frame): point the descriptor at
    /dev/null, and Python's `sys.stderr`, where it writes to that descriptor, at the real
    stderr meanwhile, so progress and messages still show."""
    try:
        python_on_fd2 = sys.stderr is not None and sys.stderr.fileno() == 2
        saved = os.dup(2)
    except (OSError, AttributeError, ValueError):  # no descriptor 2, or a captured stream
        yield
        return
    old = sys.stderr
    real = (
        os.fdopen(os.dup(saved), "w", buffering=1, errors="backslashreplace")
        if python_on_fd2
        else None
    )
    try:
        old.flush()
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        if real is not None:
            sys.stderr = real
        yield
    finally:
        if real is not None:
            real.flush()
            sys.stderr = old
            real.close()
        os.dup2(saved, 2)
        os.close(saved)


class PoseDetector:
    """BlazePose on RGB frames (H, W, 3) uint8. `video=True` tracks the person from frame to
    frame (faster, steadier); `video=False` treats every frame as a new photo."""

    def __init__(self, video: bool = True) -> None:
        mp = _mediapipe()
        self._quiet = ExitStack()  # stderr's descriptor silenced for the detector's life
        self._quiet.enter_context(_native_stderr_quiet())
        try:
            self._pose = mp.solutions.pose.Pose(
                static_image_mode=not video,
                model_complexity=MODEL_COMPLEXITY,
                smooth_landmarks=video,
                enable_segmentation=False,
                min_detection_confidence=MIN_DETECTION_CONFIDENCE,
                min_tracking_confidence=MIN_TRACKING_CONFIDENCE,
            )
        except BaseException:
            self._quiet.close()
            raise

    def detect(
        self, rgb: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """(image (33, 2) pixels, world (33, 3) metres in MediaPipe's axes, visibility (33,),
        the image landmarks' depth (33,) in pixels: BlazePose's normalized z, from the hips'
        midpoint and away from the camera, times the width), or None when no person is in
        the frame."""
        rgb = np.ascontiguousarray(rgb[..., :3], dtype=np.uint8)
        result = self._pose.process(rgb)
        if result.pose_landmarks is None:
            return None
        h, w = rgb.shape[:2]
        marks = result.pose_landmarks.landmark
        image = np.array([[m.x * w, m.y * h] for m in marks], dtype=float)
        visibility = np.array([m.visibility for m in marks], dtype=float)
        depth = np.array([m.z * w for m in marks], dtype=float)
        if result.pose_world_landmarks is not None:
            world = np.array([[m.x, m.y, m.z] for m in result.pose_world_landmarks.landmark])
        else:
            world = np.full((N_LANDMARKS, 3), np.nan)
        return image, world, visibility, depth

    def close(self) -> None:
        try:
            self._pose.close()
        finally:
            self._quiet.close()

    def __enter__(self) -> PoseDetector:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


def detector(video: bool = True) -> PoseDetector:
    """The installed detector (raises VideoExtraMissing without the extra)."""
    return PoseDetector(video)


def is_image(path: str | os.PathLike) -> bool:
    return Path(path).suffix.lower() in IMAGE_SUFFIXES


def read_image(path: str | os.PathLike) -> np.ndarray:
    """A photo as RGB (H, W, 3) uint8, turned upright by its EXIF orientation."""
    from PIL import Image, ImageOps, UnidentifiedImageError

    try:
        with Image.open(path) as img:
            return np.asarray(ImageOps.exif_transpose(img).convert("RGB"))
    except UnidentifiedImageError:
        raise MediaError(f"{path} is not a picture this can read") from None
    except OSError as exc:
        raise MediaError(f"cannot read {path}: {exc.strerror or exc}") from None


def _open_video(path: str | os.PathLike) -> Any:
    if not Path(path).is_file():
        raise MediaError(f"{path} is not a file")
    try:
        import imageio.v2 as imageio  # type: ignore[import-not-found,unused-ignore]
        import imageio_ffmpeg  # type: ignore[import-not-found,unused-ignore]  # noqa: F401
    except ImportError:
        raise VideoExtraMissing(INSTALL_SENTENCE) from None
    try:
        return imageio.get_reader(os.fspath(path), format="FFMPEG")
    except Exception:  # imageio raises OSError, ValueError or its own errors for bad files
        raise MediaError(f"{path} is not a video this can read") from None


def _info(reader: Any, path: str | os.PathLike) -> VideoInfo:
    meta = reader.get_meta_data()
    fps = float(meta.get("fps") or 0.0)
    size = tuple(int(v) for v in meta.get("size") or (0, 0))
    duration = float(meta.get("duration") or 0.0)
    if fps <= 0 or size[0] <= 0 or size[1] <= 0:
        raise MediaError(f"{path} has no video picture this can read")
    return VideoInfo(fps, max(int(round(duration * fps)), 1), (size[0], size[1]))


def read_video(path: str | os.PathLike) -> tuple[VideoInfo, Iterator[np.ndarray]]:
    """(info, RGB frames (H, W, 3) uint8 one after the other). The iterator closes the file
    when it ends; a file that breaks off midway ends the frames there."""
    reader = _open_video(path)
    try:
        info = _info(reader, path)
    except Exception:
        reader.close()
        raise

    def frames() -> Iterator[np.ndarray]:
        try:
            for frame in reader:
                yield np.asarray(frame)
        except (OSError, RuntimeError, IndexError):
            return  # a truncated file: the frames read so far
        finally:
            reader.close()

    return info, frames()


def readings_of_frames(
    frames: Iterator[np.ndarray] | list[np.ndarray],
    fps: float,
    video: bool = True,
    progress: Callable[[int], None] | None = None,
    keep: Callable[[int], bool] | None = None,
    mirror: bool = True,
) -> list[Landmarks]:
    """The detector's readings of the frames: [the frames'] or, with `mirror`, [the frames',
    their mirror images' (`rgb[:, ::-1]`, by a second detector that tracks them; put back in
    the frames' own pixels and names by `core.tracing.unmirror`)]. `keep(i)` picks which
    frames to detect (others are skipped, not stored), `progress(i)` is called after each.
    The frames' size is the first one's."""
    n = 2 if mirror else 1
    rows: list[list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]]] = [
        [] for _ in range(n)
    ]
    size = (0, 0)
    with ExitStack() as stack:
        detectors = [stack.enter_context(detector(video)) for _ in range(n)]
        for i, rgb in enumerate(frames):
            if keep is not None and not keep(i):
                continue
            if not size[0]:
                size = (int(rgb.shape[1]), int(rgb.shape[0]))
            for k, det in enumerate(detectors):
                answer = det.detect(rgb if k == 0 else rgb[:, ::-1])
                if answer is None:
                    rows[k].append(
                        (
                            np.full((N_LANDMARKS, 2), np.nan),
                            np.full((N_LANDMARKS, 3), np.nan),
                            np.zeros(N_LANDMARKS),
                            np.full(N_LANDMARKS, np.nan),
                            False,
                        )
                    )
                else:
                    rows[k].append((*answer, True))
            if progress is not None:
                progress(i)
    if not rows[0]:
        raise MediaError("the file has no frames")
    out = []
    for row in rows:
        image, world, vis, depth, found = (np.array(a) for a in zip(*row, strict=True))
        out.append(Landmarks(image, world, vis, found, size, fps, depth))
    if mirror:
        out[1] = unmirror(out[1])
    return out


def landmarks_of_frames(
    frames: Iterator[np.ndarray] | list[np.ndarray],
    fps: float,
    video: bool = True,
    progress: Callable[[int], None] | None = None,
    keep: Callable[[int], bool] | None = None,
    mirror: bool | None = None,
) -> Landmarks:
    """Run the detector over frames (and, with `mirror` (default: `MIRROR`), over their mirror
    images, the two readings combined by `core.tracing.combine_mirrored`); `keep` and
    `progress` as in `readings_of_frames`."""
    mirror = MIRROR if mirror is None else mirror
    readings = readings_of_frames(frames, fps, video, progress, keep, mirror)
    return combine_mirrored(*readings) if mirror else readings[0]


def landmarks_of_image(rgb: np.ndarray, mirror: bool | None = None) -> Landmarks:
    """One photo's landmarks (F = 1)."""
    return landmarks_of_frames([rgb], 0.0, video=False, mirror=mirror)
