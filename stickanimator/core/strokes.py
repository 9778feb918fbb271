"""From raw strokes to a stick pose: the original StickAnimator drawing rules.

The torso is drawn first and oriented from the head; every later stroke is an arm when its
attached end is nearer the shoulder than the pelvis, else a leg; a third arm becomes a leg (and
a third leg an arm); point 0 is the attached end; left/right by screen position; five strokes
at most. Nothing here raises on user input: `StrokeBuilder.add` answers with a `StrokeResult`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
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
#: An arm's and a leg's expected length in torso lengths (adult proportions: upper arm +
#: forearm, thigh + shank, over neck + trunk), to weigh how near a stroke end is to its joint.
_EXPECTED_LENGTH = np.array([(0.186 + 0.146) / 0.340, (0.245 + 0.246) / 0.340])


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
    """Builds a pose one stroke at a time. `add` never raises on user input.

    `expected` is what the other keys say the figure looks like at this frame
    (`expected_pose`): a limb stroke takes the name of the limb it continues there, so that
    legs which pass each other in a walk keep their names. Without it, or when it lacks the
    pair, screen side decides."""

    def __init__(self, pose: Pose | None = None, expected: Pose | None = None) -> None:
        self.pose = pose if pose is not None else Pose()
        self.expected = expected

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
        reading = self._attached_end(dist, float(arc_lengths(torso)[-1]))
        if reading is None:
            return self._refuse("Start arms at the shoulder and legs at the pelvis.")
        end, joint = reading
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

    def _attached_end(self, dist: np.ndarray, torso_length: float) -> tuple[int, int] | None:
        """Which stroke end (0 first, 1 last) is attached, and to which joint (0 shoulder,
        1 pelvis), judged by both ends: `dist` is (2 ends, 2 joints) in canvas units.

        Every end within the joint tolerance is a reading. A leg never ends at the shoulder,
        so a stroke joining the pelvis to the shoulder is an arm whose hand hangs by the hip,
        whichever end is nearer. Otherwise the end nearer its joint wins, measured against
        that part's expected length (arms are shorter than legs), so a near miss at the
        shoulder counts for more than the same miss at the pelvis."""
        tol = self._joint_tolerance()
        readings = [(int(e), int(j)) for e, j in zip(*np.nonzero(dist <= tol), strict=True)]
        if not readings:
            return None
        plausible = [(e, j) for e, j in readings if not (j == 1 and dist[1 - e, 0] <= tol)]
        expected = _EXPECTED_LENGTH * max(torso_length, 1e-9)
        return min(plausible or readings, key=lambda r: (dist[r] / expected[r[1]], r))

    def _place_limb(self, kind: str, limb: np.ndarray) -> StrokeResult:
        """Name a new limb of `kind` and, when its pair is drawn, re-decide the pair's names:
        by the limbs they continue in the expected pose when it holds the pair, else left is
        the one further to the screen's right (compared with the other limb of the pair, or
        with the torso joint), or to its left on a key marked as turning its back."""
        left, right = PAIRS[f"{kind}s"]
        pose = self.pose
        other = right if pose.has(right) else left if pose.has(left) else None
        other_points = pose.part(other) if other is not None else None
        continued = self._continued_name(kind, limb, other_points)
        if other_points is None:
            if continued is not None:
                name = continued
            else:
                on_right = bool(limb[1:, 0].mean() >= limb[0, 0])
                name = left if on_right == self._faces_viewer() else right
            return self._accept(name, pose.with_part(name, limb))
        if continued is not None:
            stroke_is_left = continued == left
        else:
            on_right = bool(limb[1:, 0].mean() >= other_points[1:, 0].mean())
            stroke_is_left = on_right == self._faces_viewer()
        assert other is not None  # other_points is that limb's
        name, other_name = (left, right) if stroke_is_left else (right, left)
        pose = pose.with_part(name, limb).with_part(other_name, other_points)
        depth = pose.depth.copy()
        depth[PART_INDEX[other_name]] = self.pose.depth[PART_INDEX[other]]
        depth[PART_INDEX[name]] = 0
        return self._accept(name, pose.replace(depth=depth))

    def _faces_viewer(self) -> bool:
        """Whether screen side names the limbs as for a figure facing the viewer (its left on
        the screen's right): true unless the key is marked as turning its back."""
        return self.pose.facing is None or abs(self.pose.facing) <= 90.0

    def _continued_name(self, kind: str, limb: np.ndarray, other: np.ndarray | None) -> str | None:
        """The name (left_/right_ `kind`) the new limb continues in the expected pose, or None
        when that does not hold both limbs of the pair. Limbs are compared by the path of
        their points from their root (where the figure stands does not count); with the
        pair's other limb drawn, the assignment of both names that matches best wins."""
        left, right = PAIRS[f"{kind}s"]
        e = self.expected
        if e is None or not (e.has(left) and e.has(right)):
            return None
        a, b = e.part(left), e.part(right)

        def cost(points: np.ndarray, ref: np.ndarray) -> float:
            return float(np.linalg.norm((points - points[0]) - (ref - ref[0]), axis=1).mean())

        as_left = cost(limb, a) + (cost(other, b) if other is not None else 0.0)
        as_right = cost(limb, b) + (cost(other, a) if other is not None else 0.0)
        return left if as_left <= as_right else right


#: How far past the last key (in multiples of the gap between the last two) the keys' trend is
#: extended to guess the next pose; beyond it the guess holds.
_EXTRAPOLATE_LIMIT = 2.0


def expected_pose(keys: Mapping[int, Pose], frame: int) -> Pose | None:
    """What the keys other than `frame` say the figure's limbs look like at `frame`, for naming
    a stroke drawn there: between two keys, their blend; past the last (or before the first)
    of two or more, their trend carried on (up to _EXTRAPOLATE_LIMIT gaps); next to a single
    key, that key. Only each limb's shape from its root is meaningful (roots sit at the
    origin). None when there is no other key."""
    frames = sorted(f for f in keys if f != frame)
    if not frames:
        return None
    before = [f for f in frames if f < frame]
    after = [f for f in frames if f > frame]
    if before and after:
        fa, fb = before[-1], after[0]
    elif len(frames) == 1:
        return keys[frames[0]]
    elif before:
        fa, fb = before[-2], before[-1]
    else:
        fa, fb = after[1], after[0]
    t = float(np.clip((frame - fa) / (fb - fa), -_EXTRAPOLATE_LIMIT, 1 + _EXTRAPOLATE_LIMIT))
    a, b = keys[fa].parts, keys[fb].parts
    rel_a, rel_b = a - a[:, :1], b - b[:, :1]
    blend = (1 - t) * rel_a + t * rel_b
    # a part drawn at only one of the two keys is taken from that key
    blend = np.where(np.isnan(rel_a), rel_b, np.where(np.isnan(rel_b), rel_a, blend))
    return Pose(parts=blend)


def build_pose(
    strokes: Iterable, head: Pose | None = None, expected: Pose | None = None
) -> tuple[Pose, list[StrokeResult]]:
    """Apply strokes in order to `head` (a pose with only a head, by default the standard one),
    naming limbs by the `expected` pose where it holds them (see StrokeBuilder)."""
    builder = StrokeBuilder(head, expected)
    results = [builder.add(s) for s in strokes]
    return builder.pose, results
