"""The stick figure: a head and five 5-point parts, as plain numpy values.

A `Pose` is an immutable value: every edit returns a new pose, so undo commands can keep the
old one. Undrawn parts are rows of NaN; `drawn` says which parts exist.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

# the figure's layout comes from the anatomy table (re-exported here for the engine)
from .anatomy import (
    ATTACH_POINT,
    DEPTH_AUTO,
    DEPTH_AWAY,
    DEPTH_FLAGS,
    DEPTH_TOWARD,
    N_PARTS,
    N_POINTS,
    N_SEGMENTS,
    PAIRS,
    PART_INDEX,
    PART_NAMES,
)

DEFAULT_HEAD_CENTER = (0.0, 120.0)
DEFAULT_HEAD_RADIUS = 25.0

__all__ = [
    "ATTACH_POINT",
    "DEPTH_AUTO",
    "DEPTH_AWAY",
    "DEPTH_TOWARD",
    "N_PARTS",
    "N_POINTS",
    "N_SEGMENTS",
    "PART_INDEX",
    "PART_NAMES",
    "Pose",
]

#: How the motion leaves a key toward the next one: `spline` through the keys (PCHIP),
#: `linear`, `smooth` (eases out of this key and into the next, at rest at both), `hold`
#: (the pose stays until the next key: a step). A key without one follows the project's
#: interpolation.
EASINGS: tuple[str, ...] = ("spline", "linear", "smooth", "hold")


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Pose:
    """One drawn (or interpolated) stick figure.

    head_center: (2,) canvas units, +y up.  head_radius: float.  eyes: (2,) in [-1, 1].
    parts: (5, 5, 2), NaN for an undrawn part.  depth: (5, 4) int8 flags.
    facing: yaw in degrees about +y (0 faces the viewer, 90 the screen's right, 180 away;
    core.facing), or None to guess it from the drawing.  easing: one of EASINGS for the
    motion from this key to the next, or None for the project's interpolation.
    """

    head_center: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_HEAD_CENTER))
    head_radius: float = DEFAULT_HEAD_RADIUS
    eyes: np.ndarray = field(default_factory=lambda: np.zeros(2))
    parts: np.ndarray = field(default_factory=lambda: np.full((N_PARTS, N_POINTS, 2), np.nan))
    depth: np.ndarray = field(default_factory=lambda: np.zeros((N_PARTS, N_SEGMENTS), np.int8))
    facing: float | None = None
    easing: str | None = None

    def __post_init__(self) -> None:
        center = np.array(self.head_center, dtype=float).reshape(-1)
        eyes = np.array(self.eyes, dtype=float).reshape(-1)
        parts = np.array(self.parts, dtype=float)
        depth = np.array(self.depth, dtype=np.int8)
        if center.shape != (2,):
            raise ValueError(f"head_center must have shape (2,), got {center.shape}")
        if eyes.shape != (2,):
            raise ValueError(f"eyes must have shape (2,), got {eyes.shape}")
        if parts.shape != (N_PARTS, N_POINTS, 2):
            raise ValueError(f"parts must have shape ({N_PARTS}, {N_POINTS}, 2), got {parts.shape}")
        if depth.shape != (N_PARTS, N_SEGMENTS):
            raise ValueError(f"depth must have shape ({N_PARTS}, {N_SEGMENTS}), got {depth.shape}")
        if not np.all(np.isin(depth, DEPTH_FLAGS)):
            raise ValueError("depth flags must be -1, 0 or 1")
        radius = float(self.head_radius)
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"head_radius must be a positive number, got {self.head_radius}")
        if not (np.all(np.isfinite(center)) and np.all(np.isfinite(eyes))):
            raise ValueError("head centre and eyes must be finite")
        # A part is either fully drawn (finite) or absent (all NaN); nothing in between.
        finite = np.isfinite(parts).all(axis=(1, 2))
        absent = np.isnan(parts).all(axis=(1, 2))
        if not np.all(finite | absent):
            raise ValueError("a part's points must all be finite numbers")
        if self.facing is not None:
            yaw = float(self.facing)
            if not np.isfinite(yaw):
                raise ValueError(f"facing must be a finite angle, got {self.facing}")
            object.__setattr__(self, "facing", float((yaw + 180.0) % 360.0 - 180.0) or 0.0)
            if self.facing == -180.0:
                object.__setattr__(self, "facing", 180.0)
        if self.easing is not None and self.easing not in EASINGS:
            raise ValueError(f"easing must be one of {', '.join(EASINGS)}, got {self.easing!r}")
        object.__setattr__(self, "head_center", _frozen(center))
        object.__setattr__(self, "eyes", _frozen(np.clip(eyes, -1.0, 1.0)))
        object.__setattr__(self, "parts", _frozen(parts))
        object.__setattr__(self, "depth", _frozen(depth))
        object.__setattr__(self, "head_radius", radius)

    # -- queries ---------------------------------------------------------------------------
    @property
    def drawn(self) -> np.ndarray:
        """(5,) bool: which parts are drawn."""
        return np.isfinite(self.parts[:, 0, 0])

    def has(self, name: str) -> bool:
        return bool(self.drawn[PART_INDEX[name]])

    @property
    def is_complete(self) -> bool:
        return bool(self.drawn.all())

    @property
    def drawn_count(self) -> int:
        return int(self.drawn.sum())

    def part(self, name: str) -> np.ndarray:
        """(5, 2) points of a part (NaN when undrawn)."""
        return self.parts[PART_INDEX[name]]

    # -- edits (each returns a new pose) ---------------------------------------------------
    def replace(self, **changes: object) -> Pose:
        values: dict[str, Any] = {
            "head_center": self.head_center,
            "head_radius": self.head_radius,
            "eyes": self.eyes,
            "parts": self.parts,
            "depth": self.depth,
            "facing": self.facing,
            "easing": self.easing,
        }
        values.update(changes)
        return Pose(**values)

    def with_part(self, name: str, points) -> Pose:
        parts = self.parts.copy()
        parts[PART_INDEX[name]] = np.asarray(points, dtype=float).reshape(N_POINTS, 2)
        return self.replace(parts=parts)

    def without_part(self, name: str) -> Pose:
        parts = self.parts.copy()
        parts[PART_INDEX[name]] = np.nan
        depth = self.depth.copy()
        depth[PART_INDEX[name]] = 0
        return self.replace(parts=parts, depth=depth)

    def with_point(self, name: str, index: int, xy) -> Pose:
        """Move one point. Moving the torso's shoulder or pelvis carries the limbs hanging
        there along, whole, as moving a joint of a rig moves what hangs from it; a limb's
        point 0 is that joint, so moving it does the same."""
        i = PART_INDEX[name]
        if not self.drawn[i]:
            raise ValueError(f"{name} is not drawn")
        parts = self.parts.copy()
        xy = np.asarray(xy, dtype=float).reshape(2)
        if name != "torso" and index == 0 and self.has("torso"):
            # a limb's root is the torso's joint: move that joint instead
            return self.with_point("torso", ATTACH_POINT[name], xy)
        move = xy - parts[i, index]
        parts[i, index] = xy
        if name == "torso":
            for limb, attach in ATTACH_POINT.items():
                if attach == index and self.has(limb):
                    parts[PART_INDEX[limb]] += move
        return self.replace(parts=parts)

    def with_depth(self, name: str, segment: int, flag: int) -> Pose:
        depth = self.depth.copy()
        depth[PART_INDEX[name], segment] = flag
        return self.replace(depth=depth)

    def with_eyes(self, eyes) -> Pose:
        return self.replace(eyes=np.clip(np.asarray(eyes, dtype=float), -1.0, 1.0))

    def swapped(self, pair: str) -> Pose:
        """Swap left and right of 'arms' or 'legs' (parts and depth flags)."""
        a, b = PAIRS[pair]
        ia, ib = PART_INDEX[a], PART_INDEX[b]
        parts, depth = self.parts.copy(), self.depth.copy()
        parts[[ia, ib]] = parts[[ib, ia]]
        depth[[ia, ib]] = depth[[ib, ia]]
        return self.replace(parts=parts, depth=depth)

    def with_facing(self, yaw: float | None) -> Pose:
        return self.replace(facing=yaw)

    def with_easing(self, easing: str | None) -> Pose:
        return self.replace(easing=easing)

    def cleared(self) -> Pose:
        """The empty pose: head where it was, eyes forward, no parts (the key's facing and
        easing stay: they belong to the key's timing, not its drawing)."""
        return Pose(
            head_center=self.head_center,
            head_radius=self.head_radius,
            facing=self.facing,
            easing=self.easing,
        )

    # -- comparison ------------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Pose):
            return NotImplemented
        return (
            np.array_equal(self.head_center, other.head_center)
            and self.head_radius == other.head_radius
            and np.array_equal(self.eyes, other.eyes)
            and np.array_equal(self.parts, other.parts, equal_nan=True)
            and np.array_equal(self.depth, other.depth)
            and self.facing == other.facing
            and self.easing == other.easing
        )

    __hash__ = None  # type: ignore[assignment]
