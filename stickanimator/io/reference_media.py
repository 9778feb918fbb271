"""The reference under the sketch: a still picture (Pillow) or a video (PyAV) as RGB frames.

A video is decoded on demand: the frame asked for comes from a small LRU cache, from the
frames the decoder gives next (playback and scrubbing forward), or after a seek to the
nearest keyframe before it. No Qt here; the sketch's reference layer calls this from a
worker thread and the trace actions from their own instance.
"""

from __future__ import annotations

import importlib.util
import math
import os
import threading
from collections import OrderedDict
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

#: Decoded frames kept per video (a 1920x1080 RGB frame is 6 MB: 24 of them about 150 MB at
#: the worst; most references are far smaller).
CACHE_FRAMES = 24
#: A frame up to this many frames past the decoder's position is reached by decoding on
#: (cheaper than a seek and the keyframe's run-up); further ones seek.
DECODE_AHEAD = 30


class ReferenceMediaError(ValueError):
    """A reference file that cannot be shown; str() is one sentence."""


def tracing_problem() -> str | None:
    """The sentence to show when the detector (the `video` extra) is not installed, else
    None. Looks for the package without importing it (MediaPipe takes seconds to load)."""
    if importlib.util.find_spec("mediapipe") is None:
        from .pose_detect import INSTALL_SENTENCE  # the tracer's module loads scipy

        return INSTALL_SENTENCE[0].upper() + INSTALL_SENTENCE[1:] + "."
    return None


class ReferencePicture:
    """A still picture: the same frame at every time."""

    is_video = False

    def __init__(self, rgb: np.ndarray) -> None:
        self.rgb = rgb
        self.size = (int(rgb.shape[1]), int(rgb.shape[0]))
        self.frame_count = 1

    def frame_at(self, seconds: float) -> np.ndarray:
        return self.rgb

    def cached(self, seconds: float) -> np.ndarray:
        return self.rgb

    def frames_at(self, times: list[float]) -> Iterator[np.ndarray | None]:
        return (self.rgb for _ in times)

    def close(self) -> None:
        pass


class ReferenceVideo:
    """A video's frames by time, decoded with PyAV (thread-safe: one lock per file)."""

    is_video = True

    def __init__(self, path: str | os.PathLike, cache_frames: int = CACHE_FRAMES) -> None:
        import av

        self.path = Path(path)
        try:
            self._container: Any = av.open(os.fspath(path))
            self._stream: Any = self._container.streams.video[0]
        except (av.FFmpegError, IndexError, OSError, UnicodeDecodeError):
            raise ReferenceMediaError(
                f"the file {self.path.name} is not a picture or video this can show"
            ) from None
        self._stream.thread_type = "AUTO"
        rate = self._stream.average_rate or self._stream.guessed_rate or Fraction(30)
        self.fps = float(rate)
        base: Fraction = self._stream.time_base or Fraction(1, max(round(self.fps), 1))
        self._time_base = float(base)
        self._start = (
            float(self._stream.start_time * base) if self._stream.start_time is not None else 0.0
        )
        if self._stream.frames:
            self.frame_count = int(self._stream.frames)
        elif self._stream.duration is not None:
            self.frame_count = max(1, round(float(self._stream.duration * base) * self.fps))
        elif self._container.duration:
            self.frame_count = max(1, round(self._container.duration / av.time_base * self.fps))
        else:
            self.frame_count = 1
        ctx = self._stream.codec_context
        self.size = (int(ctx.width), int(ctx.height))
        self._cache: OrderedDict[int, np.ndarray] = OrderedDict()
        self._cache_frames = cache_frames
        self._decoder: Iterator[Any] | None = None
        self._next = -1  # the index the decoder gives next (-1: it must seek)
        self._lock = threading.Lock()
        #: how many seeks were made (benchmarks and tests look at it)
        self.seeks = 0
        if self.frame(0) is None:
            self.close()
            raise ReferenceMediaError(f"the video {self.path.name} has no picture this can show")

    def index_at(self, seconds: float) -> int:
        """The frame on screen at `seconds` from the start."""
        return math.floor(seconds * self.fps + 1e-6)

    def frame_at(self, seconds: float) -> np.ndarray | None:
        """(H, W, 3) uint8 RGB at `seconds`, or None before the start or after the end."""
        return self.frame(self.index_at(seconds))

    def cached(self, seconds: float) -> np.ndarray | None:
        """The frame at `seconds` if it is in the cache (no decoding)."""
        with self._lock:
            return self._cache.get(self.index_at(seconds))

    def frame(self, index: int) -> np.ndarray | None:
        if not 0 <= index < self.frame_count:
            return None
        with self._lock:
            hit = self._cache.get(index)
            if hit is not None:
                self._cache.move_to_end(index)
                return hit
            return self._decode(index)

    def _decode(self, index: int) -> np.ndarray | None:
        import av

        if not (0 <= self._next <= index <= self._next + DECODE_AHEAD) or self._decoder is None:
            target = int((index / self.fps + self._start) / self._time_base)
            try:
                self._container.seek(target, stream=self._stream, backward=True, any_frame=False)
            except av.FFmpegError:
                return None
            self.seeks += 1
            self._decoder = self._container.decode(self._stream)
        try:
            for frame in self._decoder:
                if frame.pts is None:
                    continue
                found = round((frame.pts * self._time_base - self._start) * self.fps)
                self._next = found + 1
                if found < index:
                    continue
                rgb = frame.to_ndarray(format="rgb24")
                self._remember(found, rgb)
                return rgb
        except (av.FFmpegError, StopIteration):
            pass
        # the file ended (or broke off) before the frame: the last frame decoded stands in
        self._decoder, self._next = None, -1
        self.frame_count = min(self.frame_count, max(index, 1))
        return self._cache.get(index - 1) if index > 0 else None

    def _remember(self, index: int, rgb: np.ndarray) -> None:
        self._cache[index] = rgb
        self._cache.move_to_end(index)
        while len(self._cache) > self._cache_frames:
            self._cache.popitem(last=False)

    def frames_at(self, times: list[float]) -> Iterator[np.ndarray | None]:
        """The frames at increasing `times`, decoded on from one seek (for tracing a range)."""
        for seconds in times:
            yield self.frame_at(seconds)

    def close(self) -> None:
        with self._lock:
            self._decoder = None
            self._container.close()


ReferenceMedia = ReferencePicture | ReferenceVideo


def open_reference(path: str | os.PathLike) -> ReferenceMedia:
    """A picture (anything Pillow reads, turned upright by its EXIF orientation) or a video
    (anything PyAV decodes). Raises ReferenceMediaError with one sentence otherwise."""
    from PIL import Image, ImageOps, UnidentifiedImageError

    path = Path(path)
    if not path.is_file():
        raise ReferenceMediaError(
            f"the reference {path} is not a file"
            if path.exists()
            else f"the reference file {path} is missing"
        )
    try:
        with Image.open(path) as image:
            if getattr(image, "n_frames", 1) == 1 or image.format not in ("GIF", "WEBP"):
                rgb = np.asarray(ImageOps.exif_transpose(image).convert("RGB"))
                return ReferencePicture(np.ascontiguousarray(rgb))
    except UnidentifiedImageError:
        pass
    except (OSError, ValueError) as error:
        raise ReferenceMediaError(
            f"the reference file {path.name} cannot be read ({error})"
        ) from None
    except Image.DecompressionBombError:
        raise ReferenceMediaError(f"the picture {path.name} is too large to show") from None
    return ReferenceVideo(path)
