"""The frames export (CONVENTIONS.md): every evaluated frame as JSON, for scripts and for
checking the engine from outside."""

from __future__ import annotations

import json
import os

import numpy as np

from ..core.pose import PART_NAMES
from .stickfile import write_atomic


def _rounded(array: np.ndarray, digits: int = 6) -> list:
    """Nested lists with NaN (undrawn parts) as null, floats rounded to keep files small."""
    a = np.round(np.asarray(array, dtype=float), digits)
    return np.where(np.isfinite(a), a, None).tolist()


def frames_document(
    fps: int, frames2d, stick3d: np.ndarray, frames: slice | None = None, avatar: dict | None = None
) -> dict:
    """The export as a dict. frames2d: core.interpolate.Frames2D; stick3d (F, 5, 5, 3);
    `frames` selects a range; `avatar` is the already built 'avatar' section, or None."""
    sel = frames if frames is not None else slice(None)
    parts = frames2d.parts[sel]
    doc = {
        "format": "stickanimator-frames",
        "version": 1,
        "fps": int(fps),
        "frame_count": int(parts.shape[0]),
        "first_frame": int(sel.start or 0),
        "parts": list(PART_NAMES),
        "stick2d": _rounded(parts),
        "head_center": _rounded(frames2d.head_center[sel]),
        "head_radius": _rounded(frames2d.head_radius[sel]),
        "eyes": _rounded(frames2d.eyes[sel]),
        "stick3d": _rounded(stick3d[sel]),
        "avatar": avatar,
    }
    return doc


def write_frames(doc: dict, path: str | os.PathLike) -> None:
    """Write atomically (`stickfile.write_atomic`: a failed write leaves the old file)."""
    write_atomic(path, json.dumps(doc, separators=(",", ":"), allow_nan=False).encode("utf-8"))
