"""BVH motion capture: read a hierarchy and its motion, and compute joint positions.

Euler channels are converted at this boundary (scipy's Rotation, intrinsic axes in the order
the file lists them) into local rotation matrices; nothing else in the program sees Euler
angles.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class BVHError(ValueError):
    """A BVH file that cannot be read; the message is one sentence naming the file."""


@dataclass(frozen=True)
class BVHMotion:
    """names (J,), parents (J,) int (-1 root), offsets (J, 3), channels per joint, motion
    (F, C) floats, frame_time seconds. End sites are kept as joints named '<parent>_end'."""

    names: list[str]
    parents: np.ndarray
    offsets: np.ndarray
    channels: list[list[str]]
    motion: np.ndarray
    frame_time: float

    @property
    def frame_count(self) -> int:
        return self.motion.shape[0]

    def index(self, name: str) -> int:
        return self.names.index(name)

    def world_positions(self, frames: slice | np.ndarray | None = None) -> np.ndarray:
        """(F, J, 3) joint positions in the file's units and axes (Y up in most files)."""
        from scipy.spatial.transform import Rotation

        motion = self.motion if frames is None else self.motion[frames]
        f = motion.shape[0]
        j = len(self.names)
        local_rot = np.broadcast_to(np.eye(3), (f, j, 3, 3)).copy()
        local_pos = np.broadcast_to(self.offsets, (f, j, 3)).copy()
        col = 0
        for i, chans in enumerate(self.channels):
            rot_axes = "".join(c[0].upper() for c in chans if c.lower().endswith("rotation"))
            values = motion[:, col : col + len(chans)]
            rot_cols = [k for k, c in enumerate(chans) if c.lower().endswith("rotation")]
            for k, c in enumerate(chans):
                if c.lower().endswith("position"):
                    local_pos[:, i, "xyz".index(c[0].lower())] = values[:, k]
            if rot_cols:
                local_rot[:, i] = Rotation.from_euler(
                    rot_axes, values[:, rot_cols], degrees=True
                ).as_matrix()
            col += len(chans)
        world_rot = np.empty_like(local_rot)
        world_pos = np.empty_like(local_pos)
        for i, parent in enumerate(self.parents):  # parents come before children in a BVH
            if parent < 0:
                world_rot[:, i], world_pos[:, i] = local_rot[:, i], local_pos[:, i]
            else:
                world_rot[:, i] = world_rot[:, parent] @ local_rot[:, i]
                world_pos[:, i] = world_pos[:, parent] + np.einsum(
                    "fij,fj->fi", world_rot[:, parent], local_pos[:, i]
                )
        return world_pos


def read_bvh(path: str | os.PathLike) -> BVHMotion:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise BVHError(f"{path.name} cannot be read: {exc.strerror or exc}") from None
    return parse_bvh(text, path.name)


def parse_bvh(text: str, name: str = "the BVH file") -> BVHMotion:
    tokens = text.split()
    if not tokens:
        raise BVHError(f"{name} is empty")
    pos = 0

    def take() -> str:
        nonlocal pos
        if pos >= len(tokens):
            raise BVHError(f"{name} ends in the middle of its hierarchy")
        pos += 1
        return tokens[pos - 1]

    def number() -> float:
        tok = take()
        try:
            return float(tok)
        except ValueError:
            raise BVHError(f"{name} has {tok!r} where a number should be") from None

    if take().upper() != "HIERARCHY":
        raise BVHError(f"{name} is not a BVH file: it does not start with HIERARCHY")
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    stack: list[int] = []
    while True:
        tok = take()
        upper = tok.upper()
        if upper in ("ROOT", "JOINT"):
            names.append(take())
            parents.append(stack[-1] if stack else -1)
            if take() != "{":
                raise BVHError(f"{name}: joint {names[-1]} is missing its '{{'")
            stack.append(len(names) - 1)
            offsets.append([0.0, 0.0, 0.0])
            channels.append([])
        elif upper == "END":
            take()  # "Site"
            names.append(f"{names[stack[-1]]}_end")
            parents.append(stack[-1])
            offsets.append([0.0, 0.0, 0.0])
            channels.append([])
            if take() != "{":
                raise BVHError(f"{name}: an End Site is missing its '{{'")
            stack.append(len(names) - 1)
        elif upper == "OFFSET":
            offsets[stack[-1]] = [number(), number(), number()]
        elif upper == "CHANNELS":
            count = int(number())
            channels[stack[-1]] = [take() for _ in range(count)]
        elif tok == "}":
            if not stack:
                raise BVHError(f"{name} has an unmatched '}}'")
            stack.pop()
        elif upper == "MOTION":
            break
        else:
            raise BVHError(f"{name} has an unexpected word {tok!r} in its hierarchy")
    if stack or not names:
        raise BVHError(f"{name} has an unfinished hierarchy")
    if take().upper() != "FRAMES:":
        raise BVHError(f"{name} lacks the 'Frames:' line")
    frames = int(number())
    if take().upper() != "FRAME" or take().upper() != "TIME:":
        raise BVHError(f"{name} lacks the 'Frame Time:' line")
    frame_time = number()
    width = sum(len(c) for c in channels)
    values = np.array(tokens[pos : pos + frames * width], dtype=float) if width else np.zeros(0)
    if values.size != frames * width:
        raise BVHError(
            f"{name} says it has {frames} frames but holds {values.size // max(width, 1)}"
        )
    return BVHMotion(
        names,
        np.array(parents),
        np.array(offsets, float),
        channels,
        values.reshape(frames, width),
        frame_time,
    )
