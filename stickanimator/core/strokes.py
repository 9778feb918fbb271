"""From raw strokes to a stick pose: the original StickAnimator drawing rules.

The torso is drawn first and oriented from the head; every later stroke is an arm when its
attached end is nearer the shoulder than the pelvis, else a leg; a third arm becomes a leg (and
a third leg an arm); point 0 is the attached end; left/right by screen position; five strokes
at most. Nothing here raises on user input: `StrokeBuilder.add` answers with a `StrokeResult`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .anatomy import PAIRS, PELVIS, SHOULDER
from .pose import ATTACH_POINT, N_POINTS, PART_INDEX, Pose

#: A stroke whose drawn length is below this many canvas units is a click, not a stroke.
MIN_STROKE_LENGTH = 8.0
#: The shortest torso, and how far a limb must reach from its joint, in head radii: a flick
#: next to the head or a joint is a slip, and taking it would put every later stroke wrong.
MIN_TORSO_LENGTH = 1.0
MIN_LIMB_REACH = 0.6


def arc_lengths(points: np.ndarray) -> np.ndarray:
    """Cumulative arc length along a polyline: (..., N, 2) -> (..., N), starting at 0."""
    seg = np.linalg.norm(np.diff(points, axis=-2), axis=-1)
    zeros = np.zeros(seg.shape[:-1] + (1,))
    return np.concatenate([zeros, np.cumsum(seg, axis=-1)], axis=-1)


def resample_polyline(points: np.ndarray, count: int = N_POINTS) -> np.ndarray:
    """`count` points evenly spaced by arc length along a polyline (N, 2) -> (count, 2).
    The ends are kept exactly."""
    points = np.asarray(points, dtype=float)
    s = arc_lengths(points)
    total = s[-1]
    if total <= 0:
        return np.repeat(points[:1], count, axis=0)
    keep = np.concatenate([[True], np.diff(s) > 0])  # drop repeated points
    s, pts = s[keep], points[keep]
    targets = np.linspace(0.0, total, count)
    out = np.column_stack([np.interp(targets, s, pts[:, k]) for k in range(pts.shape[1])])
    out[0], out[-1] = pts[0], pts[-1]
    return out


@dataclass(frozen=True)
class StrokeResult:
    """What a stroke became. `part` is the part name when accepted; `reason` is a sentence for
    the status bar either way; `pose` is the pose after the stroke (unchanged when refused)."""

    accepted: bool
    part: str | None
    reason: str
    pose: Pose


def _clip_to_head(stroke: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray | None:
    """Drop the part of a torso stroke inside the head circle and start it on the circle."""
    dist = np.linalg.norm(stroke - center, axis=1)
    outside = np.nonzero(dist > radius)[0]
    if outside.size == 0:
        return None
    first = outside[0]
    rest = stroke[first:]
    if first > 0:
        # the exact point where the stroke leaves the circle, on the segment (first-1, first)
        a, b = stroke[first - 1], stroke[first]
        d = b - a
        fa, fd = a - center, d
        qa, qb, qc = fd @ fd, 2 * fa @ fd, fa @ fa - radius**2
        t = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
        start = a + np.clip(t, 0.0, 1.0) * d
    else:
        # the stroke starts outside: join it to the nearest point of the circle
        direction = rest[0] - center
        start = center + direction / np.linalg.norm(direction) * radius
    return np.vstack([start, rest])


class StrokeBuilder:
    """Builds a pose one stroke at a time. `add` never raises on user input."""

    def __init__(self, pose: Pose | None = None) -> None:
        self.pose = pose if pose is not None else Pose()

    # -- tolerances, relative to the figure being drawn --------------------------------------
    def _head_tolerance(self) -> float:
        return 1.5 * self.pose.head_radius

    def _joint_tolerance(self) -> float:
        torso = self.pose.part("torso")
        torso_length = float(arc_lengths(torso)[-1])
        return max(1.5 * self.pose.head_radius, 0.35 * torso_length)

    def add(self, points: Iterable) -> StrokeResult:
        try:
            stroke = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            return self._refuse("The stroke's points are not numbers.")
        if stroke.ndim != 2 or stroke.shape[1] != 2 or stroke.shape[0] < 2:
            return self._refuse("A stroke needs at least two points.")
        if not np.all(np.isfinite(stroke)):
            return self._refuse("The stroke has points that are not finite numbers.")
        if self.pose.is_complete:
            return self._refuse("The figure is complete: erase a part to redraw it.")
        if arc_lengths(stroke)[-1] < MIN_STROKE_LENGTH:
            return self._refuse("The stroke is too short: draw a longer line.")
        if not self.pose.has("torso"):
            return self._add_torso(stroke)
        return self._add_limb(stroke)

    def _refuse(self, reason: str) -> StrokeResult:
        return StrokeResult(False, None, reason, self.pose)

    def _accept(self, part: str, pose: Pose) -> StrokeResult:
        self.pose = pose
        return StrokeResult(True, part, f"Drew the {part.replace('_', ' ')}.", pose)

    def _add_torso(self, stroke: np.ndarray) -> StrokeResult:
        center, radius = self.pose.head_center, self.pose.head_radius
        ends = np.linalg.norm(stroke[[0, -1]] - center, axis=1) - radius
        if ends.min() > self._head_tolerance():
            return self._refuse("Draw the torso first, starting at the head.")
        if ends[1] < ends[0]:
            stroke = stroke[::-1]
        clipped = _clip_to_head(stroke, center, radius)
        if clipped is None or arc_lengths(clipped)[-1] < MIN_TORSO_LENGTH * radius:
            return self._refuse("The torso is too short: draw it down from the head.")
        torso = resample_polyline(clipped)
        pose = self.pose.with_part("torso", torso)
        # limbs kept from before the torso was redrawn hang from the new joints
        parts = pose.parts.copy()
        for limb, attach in ATTACH_POINT.items():
            i = PART_INDEX[limb]
            if pose.drawn[i]:
                parts[i] += torso[attach] - parts[i, 0]
        return self._accept("torso", pose.replace(parts=parts))

    def _add_limb(self, stroke: np.ndarray) -> StrokeResult:
        torso = self.pose.part("torso")
        joints = torso[[SHOULDER, PELVIS]]
        # distance of each stroke end (rows) to each joint (columns)
        dist = np.linalg.norm(stroke[[0, -1], None, :] - joints[None, :, :], axis=2)
        end, joint = np.unravel_index(np.argmin(dist), dist.shape)
        if dist[end, joint] > self._joint_tolerance():
            return self._refuse("Start arms at the shoulder and legs at the pelvis.")
        kind = ("arm", "leg")[joint]
        free = [p for p in PAIRS[f"{kind}s"] if not self.pose.has(p)]
        if not free:
            kind = "leg" if kind == "arm" else "arm"  # a third arm is a leg, and vice versa
            joint = 1 - joint
        if end == 1:
            stroke = stroke[::-1]
        attach = joints[joint]
        if np.linalg.norm(stroke - attach, axis=1).max() < MIN_LIMB_REACH * self.pose.head_radius:
            return self._refuse(f"The {kind} is too short: pull it further out from the body.")
        if np.linalg.norm(stroke[0] - attach) > 0:
            stroke = np.vstack([attach, stroke])
        return self._place_limb(kind, resample_polyline(stroke))

    def _place_limb(self, kind: str, limb: np.ndarray) -> StrokeResult:
        """Left is the one further to the screen's right: compare with the other limb of the
        pair when it is drawn, else with the torso joint."""
        left, right = PAIRS[f"{kind}s"]
        pose = self.pose
        other = right if pose.has(right) else left if pose.has(left) else None
        if other is None:
            ref_x = limb[0, 0]
            name = left if limb[1:, 0].mean() >= ref_x else right
            return self._accept(name, pose.with_part(name, limb))
        other_points = pose.part(other)
        if limb[1:, 0].mean() >= other_points[1:, 0].mean():
            pose = pose.with_part(left, limb).with_part(right, other_points)
            depth = pose.depth.copy()
            depth[PART_INDEX[right]] = self.pose.depth[PART_INDEX[other]]
            depth[PART_INDEX[left]] = 0
            return self._accept(left, pose.replace(depth=depth))
        pose = pose.with_part(right, limb).with_part(left, other_points)
        depth = pose.depth.copy()
        depth[PART_INDEX[left]] = self.pose.depth[PART_INDEX[other]]
        depth[PART_INDEX[right]] = 0
        return self._accept(right, pose.replace(depth=depth))


def build_pose(strokes: Iterable, head: Pose | None = None) -> tuple[Pose, list[StrokeResult]]:
    """Apply strokes in order to `head` (a pose with only a head, by default the standard one)."""
    builder = StrokeBuilder(head)
    results = [builder.add(s) for s in strokes]
    return builder.pose, results
