"""A video or a photo traced into a project: `stickanimator import-video` and what the
sketch's "Trace Pose" / "Trace Every N Frames" call (`trace_picture`, `trace_frames`).

The detector is `io.pose_detect`; the keys are made by `core.tracing`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.project import Project, Settings
from ..core.tracing import (
    KEY_TOLERANCE,
    ClipTrace,
    Landmarks,
    Placement,
    TracedKey,
    faced,
    trace_clip,
)
from . import pose_detect
from .stickfile import write_project

MAX_FPS = 240


class ImportRefused(ValueError):
    """The file cannot be traced (not there, not a picture or video, no person, no extra);
    str() is one sentence."""


@dataclass(frozen=True, eq=False)
class ImportResult:
    project: Project
    trace: ClipTrace
    messages: tuple[str, ...]
    #: the facing yaw in degrees of each key (0 faces the viewer, +90 the screen's right),
    #: kept here until the project file has a field for it
    yaw_deg: dict[int, float]


def trace_picture(rgb: np.ndarray, placement: Placement | None = None) -> TracedKey:
    """One key from one picture (H, W, 3) uint8 RGB, e.g. the sketch's reference image at the
    current frame; `placement` maps the picture's pixels to the canvas (where the sketch shows
    it; default: the figure fitted to the canvas). `.pose` is None when no person was found
    (then `.messages` says so). Raises pose_detect.VideoExtraMissing without the extra."""
    landmarks = pose_detect.landmarks_of_image(rgb)
    if not landmarks.found[0]:
        return TracedKey(None, float("nan"), ("No person was found in the picture.",))
    return trace_clip(landmarks, placement=placement).frames[0] or TracedKey(None, float("nan"))


def trace_frames(
    frames: Iterable[np.ndarray],
    fps: float,
    every: int | None = None,
    tolerance: float = KEY_TOLERANCE,
    progress: Callable[[int], None] | None = None,
    placement: Placement | None = None,
) -> ClipTrace:
    """Keys for consecutive frames (the reference video over a range): keys at the frames
    where the motion changes most, and every `every`-th frame when given. Keys are numbered
    from 0 = the first frame given; `placement` as for `trace_picture`."""
    landmarks = pose_detect.landmarks_of_frames(iter(frames), fps, True, progress)
    return trace_clip(landmarks, every, tolerance, placement=placement)


def import_media(
    path: str | os.PathLike,
    every: int | None = None,
    fps: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> ImportResult:
    """Trace a video (keys where the motion changes most, plus every `every`-th project frame)
    or a photo (one key at frame 0) into a new project at `fps` (default: the video's, rounded).
    Raises ImportRefused with one sentence for anything the user can fix."""
    path = Path(path)
    if not path.is_file():
        raise ImportRefused(f"{path} is not a file" if path.exists() else f"{path} does not exist")
    try:
        if pose_detect.is_image(path):
            landmarks = pose_detect.landmarks_of_image(pose_detect.read_image(path))
            project_fps = fps or Settings().fps
            duration = Settings().duration_frames
        else:
            landmarks, project_fps = _video_landmarks(path, fps, progress)
            duration = max(landmarks.frame_count, 1)
    except (pose_detect.VideoExtraMissing, pose_detect.MediaError) as exc:
        raise ImportRefused(str(exc)) from None
    if not landmarks.found.any():
        raise ImportRefused(f"no person was found in {path.name}")
    trace = trace_clip(landmarks, every)
    if not trace.keys:
        raise ImportRefused(f"no whole body was seen in {path.name}: no key could be made")
    settings = Settings(fps=int(project_fps), duration_frames=int(duration))
    keys = {f: faced(k.pose, k.yaw_deg) for f, k in trace.keys.items() if k.pose}
    project = Project(settings=settings, keys=keys)
    yaw = {f: k.yaw_deg for f, k in trace.keys.items()}
    return ImportResult(project, trace, trace.messages, yaw)


def _video_landmarks(
    path: Path, fps: int | None, progress: Callable[[int, int], None] | None
) -> tuple[Landmarks, int]:
    """Landmarks at the project's frame rate: each project frame takes the first video frame
    that falls on it (frames in between are not detected at all)."""
    info, frames = pose_detect.read_video(path)
    project_fps = fps or min(max(round(info.fps), 1), MAX_FPS)
    ratio = project_fps / info.fps
    last = [-1]

    def keep(i: int) -> bool:
        frame = math.floor(i * ratio + 1e-9)
        if frame == last[0]:
            return False
        last[0] = frame
        return True

    total = max(math.ceil(info.frame_count * ratio), 1)

    def step(i: int) -> None:
        if progress is not None:
            progress(math.floor(i * ratio + 1e-9) + 1, total)

    landmarks = pose_detect.landmarks_of_frames(frames, float(project_fps), True, step, keep)
    return landmarks, project_fps


def save(result: ImportResult, path: str | os.PathLike) -> None:
    """Write the traced project (raises OSError when the folder cannot be written)."""
    write_project(result.project, path, backup=True)
