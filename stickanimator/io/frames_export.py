"""The frames export (CONVENTIONS.md): every evaluated frame as JSON, for scripts and for
checking the engine from outside.

The file is streamed: arrays are kept as numpy arrays (`Rounded`) until they are written, a
block of frames at a time, so a 10-minute export never holds the whole text or a nested list
of it in memory. Numbers are written by orjson (shortest round-trip form, NaN as null).
"""

from __future__ import annotations

import json
import os
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import orjson

from ..core.mapping import Mapping
from ..core.pose import PART_NAMES
from ..core.retarget import AvatarMotion
from ..core.skeleton import Avatar

#: digits kept: stick figures (canvas units) and avatar data (metres, quaternions)
STICK_DIGITS, AVATAR_DIGITS = 6, 7
#: frames converted to text at a time
_BLOCK = 512


@dataclass(frozen=True)
class Rounded:
    """An array written as nested lists, rounded to `digits`, NaN as null."""

    values: np.ndarray
    digits: int = STICK_DIGITS

    def blocks(self) -> Iterator[bytes]:
        """The JSON text of the array in pieces, a block of rows each (orjson writes numpy
        arrays directly, NaN as null, each float in its shortest form)."""
        a = np.asarray(self.values, dtype=np.float64)
        if a.ndim == 0:
            yield _dumps(np.round(a, self.digits).reshape(1))[1:-1]
            return
        if len(a) == 0:
            yield b"[]"
            return
        yield b"["
        for start in range(0, len(a), _BLOCK):
            chunk = np.ascontiguousarray(np.round(a[start : start + _BLOCK], self.digits)) + 0.0
            yield (b"," if start else b"") + _dumps(chunk)[1:-1]
        yield b"]"


def _dumps(value: Any) -> bytes:
    return orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY)


def frames_document(
    fps: int, frames2d, stick3d: np.ndarray, frames: slice | None = None, avatar: dict | None = None
) -> dict:
    """The export as a dict of plain values and `Rounded` arrays. frames2d:
    core.interpolate.Frames2D; stick3d (F, 5, 5, 3); `frames` selects a range; `avatar` is
    the already built 'avatar' section (plain lists or `Rounded` arrays), or None."""
    sel = frames if frames is not None else slice(None)
    parts = frames2d.parts[sel]
    return {
        "format": "stickanimator-frames",
        "version": 1,
        "fps": int(fps),
        "frame_count": int(parts.shape[0]),
        "first_frame": int(sel.start or 0),
        "parts": list(PART_NAMES),
        "stick2d": Rounded(parts),
        "head_center": Rounded(frames2d.head_center[sel]),
        "head_radius": Rounded(frames2d.head_radius[sel]),
        "eyes": Rounded(frames2d.eyes[sel]),
        "stick3d": Rounded(stick3d[sel]),
        "avatar": avatar,
    }


def avatar_section(
    avatar: Avatar,
    motion: AvatarMotion,
    mapping: Mapping,
    array: Callable[[np.ndarray], Any] | None = None,
) -> dict:
    """The "avatar" object of the frames export (CONVENTIONS.md): source, joints, parents,
    mapping (role -> joint names: torso pelvis to head, arms upper arm to hand, legs upper leg
    to foot, head), local_rotations F x J x 4 (x, y, z, w), root_translation F x 3,
    world_positions F x J x 3. Arrays are kept as `Rounded` for the streamed writer, or
    turned by `array` (plain lists for `json.dumps`: `avatar_export.avatar_frames_section`)."""
    wrap = array if array is not None else (lambda a: Rounded(a, AVATAR_DIGITS))
    sk = avatar.skeleton
    return {
        "source": avatar.source if avatar.source == "default" else str(avatar.source),
        "joints": list(sk.names),
        "parents": [int(p) for p in sk.parents],
        "mapping": mapping.names(sk),
        "local_rotations": wrap(motion.local_rotations),
        "root_translation": wrap(motion.root_translation),
        "world_positions": wrap(motion.world_positions),
    }


def _pieces(value: Any) -> Iterator[bytes]:
    if isinstance(value, Rounded):
        yield from value.blocks()
    elif isinstance(value, dict):
        yield b"{"
        for k, (key, item) in enumerate(value.items()):
            yield (b"," if k else b"") + _dumps(str(key)) + b":"
            yield from _pieces(item)
        yield b"}"
    elif isinstance(value, np.ndarray):
        yield from Rounded(value).blocks()
    else:
        yield json.dumps(value, separators=(",", ":"), allow_nan=False).encode("utf-8")


def dumps_frames(doc: dict) -> str:
    """The whole export as one string (for small exports and tests)."""
    return b"".join(_pieces(doc)).decode("utf-8")


@contextmanager
def atomic_stream(path: str | os.PathLike) -> Iterator[IO[bytes]]:
    """A binary file written beside `path` and renamed over it when the block ends without
    an error: an interrupted export leaves any previous file as it was."""
    target = Path(os.path.realpath(path))
    temp = target.parent / f".{target.name}.{secrets.token_hex(4)}.tmp"
    try:
        with open(temp, "xb") as out:
            yield out
            out.flush()
            os.fsync(out.fileno())
        os.replace(temp, target)
    finally:
        temp.unlink(missing_ok=True)


class _Cancelled(Exception):
    pass


def write_frames(
    doc: dict, path: str | os.PathLike, progress: Callable[[float], bool] | None = None
) -> bool:
    """Stream the export to `path` atomically; False (nothing written) when
    `progress(fraction)` returned False."""
    total = max(int(doc.get("frame_count", 1)) // _BLOCK, 1) * 12
    done = 0
    try:
        with atomic_stream(path) as out:
            for piece in _pieces(doc):
                out.write(piece)
                done += 1
                if progress is not None and not progress(min(done / total, 0.99)):
                    raise _Cancelled
    except _Cancelled:
        return False
    return True
