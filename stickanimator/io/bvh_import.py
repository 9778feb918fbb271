"""Motion capture in, as keys: trace a BVH clip as a person would draw it.

The clip is read by `io.bvh` and its joints found by the same humanoid detection avatars use
(`core.mapping.detect_mapping`, so MotionBuilder, 3ds Max and Daz names all work). It is
turned about the vertical once so that it faces the viewer in its first frame (its left at
+x) and scaled to the editor's usual figure (`FIGURE_HEIGHT` canvas units, pelvis at
`PELVIS`). Each key is traced: the torso from the head through the shoulders' midpoint to
the hips' midpoint, each limb shoulder-elbow-wrist or hip-knee-ankle (moved to start where
the stick figure's limbs do, at the shoulders' and hips' midpoints), resampled by arc length
to five points. Depth flags come from the clip's true depth: a segment whose far end comes
toward the viewer by more than `DEPTH_SLOPE` of its length is +1, away -1, else 0 (left to
the lifter). The result is an ordinary project.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..core.mapping import NotHumanoidError, detect_mapping
from ..core.pose import Pose
from ..core.project import Project, Settings
from ..core.skeleton import Skeleton
from .bvh import BVHMotion

#: the project's frame rate
FPS = 30
#: head top to the lower foot in the first frame, canvas units (the editor's new figure)
FIGURE_HEIGHT = 290.0
#: where the first frame's pelvis lands on the canvas
PELVIS = (0.0, -20.0)
#: |dz| / segment length above which a depth flag is set
DEPTH_SLOPE = 0.25
_EPS = 1e-9


class TraceError(ValueError):
    """A clip that cannot be traced; one sentence."""


@dataclass(frozen=True)
class Traced:
    """Every project frame traced: parts (F, 5, 5, 3) canvas units (+z toward the viewer),
    head centres (F, 2), head radius, and the frame rate."""

    parts: np.ndarray
    head_center: np.ndarray
    head_radius: float

    @property
    def frame_count(self) -> int:
        return len(self.parts)


def _skeleton(motion: BVHMotion) -> Skeleton:
    j = len(motion.names)
    return Skeleton(
        names=motion.names,
        parents=motion.parents,
        rest_translations=motion.offsets,
        rest_rotations=np.tile([0.0, 0.0, 0.0, 1.0], (j, 1)),
        rest_scales=np.ones((j, 3)),
    )


def _resample(poly: np.ndarray, fixed: int | None = None) -> np.ndarray:
    """(F, N, 3) polylines -> (F, 5, 3) by arc length; with `fixed`, point 1 is that vertex
    and points 2..4 are spread after it (the torso's shoulders)."""
    seg = np.linalg.norm(np.diff(poly, axis=1), axis=2)
    s = np.concatenate([np.zeros((len(poly), 1)), np.cumsum(seg, axis=1)], axis=1)
    if fixed is None:
        targets = s[:, -1:] * np.linspace(0.0, 1.0, 5)[None]
    else:
        a = s[:, fixed : fixed + 1]
        targets = np.concatenate([np.zeros_like(a), a + (s[:, -1:] - a) * np.linspace(0, 1, 4)], 1)
    idx = np.clip((s[:, None, 1:-1] <= targets[:, :, None]).sum(axis=2), 0, poly.shape[1] - 2)
    start = np.take_along_axis(s, idx, axis=1)
    length = np.take_along_axis(seg, idx, axis=1)
    t = np.divide(targets - start, length, out=np.zeros_like(targets), where=length > _EPS)
    base = np.take_along_axis(poly, idx[:, :, None], axis=1)
    step = np.take_along_axis(np.diff(poly, axis=1), idx[:, :, None], axis=1)
    return base + np.clip(t, 0.0, 1.0)[:, :, None] * step


def trace(motion: BVHMotion, fps: int = FPS) -> Traced:
    """The clip resampled to `fps` and traced into stick figures."""
    try:
        mapping = detect_mapping(_skeleton(motion))
    except NotHumanoidError as exc:
        raise TraceError(f"the clip's skeleton is not a humanoid: {exc}") from None
    if motion.frame_count < 1 or motion.frame_time <= 0:
        raise TraceError("the clip has no frames")
    duration = (motion.frame_count - 1) * motion.frame_time
    count = int(np.floor(duration * fps + 1e-6)) + 1
    picks = np.minimum(
        np.round(np.arange(count) / fps / motion.frame_time).astype(int), motion.frame_count - 1
    )
    w = motion.world_positions(picks)  # (F, J, 3)
    arm_l, arm_r = mapping.left_arm, mapping.right_arm
    leg_l, leg_r = mapping.left_leg, mapping.right_leg
    head = mapping.head[0] if mapping.head else mapping.torso[-1]
    children = [k for k in range(len(motion.names)) if motion.parents[k] == head]
    top = w[:, children].mean(axis=1) if children else w[:, head]
    shoulders = 0.5 * (w[:, arm_l[0]] + w[:, arm_r[0]])
    hips = 0.5 * (w[:, leg_l[0]] + w[:, leg_r[0]])
    # face the viewer: the first frame's left (hips and shoulders) along +x, about +y
    left = (w[0, leg_l[0]] - w[0, leg_r[0]]) + (w[0, arm_l[0]] - w[0, arm_r[0]])
    yaw = np.arctan2(-left[2], left[0])
    turn = Rotation.from_rotvec([0.0, yaw, 0.0])
    up_axis = np.array([0.0, 1.0, 0.0])

    def place(p: np.ndarray) -> np.ndarray:
        return turn.apply(p.reshape(-1, 3)).reshape(p.shape)

    w, top, shoulders, hips = place(w), place(top), place(shoulders), place(hips)
    feet = np.minimum(w[0, leg_l[-1]] @ up_axis, w[0, leg_r[-1]] @ up_axis)
    height = float(top[0] @ up_axis - feet)
    if height <= _EPS:
        raise TraceError("the clip's first frame has no height (head below the feet)")
    scale = FIGURE_HEIGHT / height
    origin = hips[0] - np.array([PELVIS[0], PELVIS[1], 0.0]) / scale

    def canvas(p: np.ndarray) -> np.ndarray:
        return (p - origin) * scale

    head_joint = canvas(w[:, head])
    head_top = canvas(top)
    centre = 0.5 * (head_joint + head_top)
    radius = float(np.median(np.linalg.norm(head_top - head_joint, axis=1)) / 2)
    radius = max(radius, FIGURE_HEIGHT / 40)
    sh, hp = canvas(shoulders), canvas(hips)
    down = sh - centre
    neck = centre + radius * down / np.maximum(np.linalg.norm(down, axis=1, keepdims=True), _EPS)
    torso = _resample(np.stack([neck, sh, hp], axis=1), fixed=1)
    parts = [torso]
    for chain, root in ((arm_l, sh), (arm_r, sh), (leg_l, hp), (leg_r, hp)):
        joints = [chain[0], chain[len(chain) // 2], chain[-1]] if len(chain) > 3 else list(chain)
        poly = canvas(w[:, joints])
        poly = poly - poly[:, :1] + root[:, None]
        parts.append(_resample(poly))
    return Traced(np.stack(parts, axis=1), centre[:, :2], radius)


def depth_flags(parts3d: np.ndarray) -> np.ndarray:
    """(5, 4) flags from one traced figure (5, 5, 3)."""
    seg = np.diff(parts3d, axis=1)
    length = np.linalg.norm(seg, axis=2)
    slope = np.divide(seg[..., 2], length, out=np.zeros_like(length), where=length > _EPS)
    return np.where(slope > DEPTH_SLOPE, 1, np.where(slope < -DEPTH_SLOPE, -1, 0)).astype(np.int8)


def project_from_trace(traced: Traced, every: int, fps: int = FPS) -> Project:
    """A project with a key every `every` frames (and on the last frame)."""
    count = traced.frame_count
    frames = sorted(set(range(0, count, every)) | {count - 1})
    keys = {
        f: Pose(
            head_center=traced.head_center[f],
            head_radius=traced.head_radius,
            eyes=np.zeros(2),
            parts=traced.parts[f, :, :, :2],
            depth=depth_flags(traced.parts[f]),
        )
        for f in frames
    }
    return Project(settings=Settings(fps=fps, duration_frames=count), keys=keys)


def relative_depth(parts3d: np.ndarray) -> np.ndarray:
    """(F, 5, 5, 3) with z relative to each part's root (the torso's pelvis, a limb's first
    point): what a drawing can tell of depth."""
    out = np.array(parts3d, dtype=float)
    out[:, 0, :, 2] -= out[:, 0, 4:5, 2]
    out[:, 1:, :, 2] -= out[:, 1:, :1, 2]
    return out


def relift_error(traced: Traced, lifted: np.ndarray) -> dict[str, float]:
    """How far the project's animation (every frame lifted, (F, 5, 5, 3)) is from the clip
    traced at every frame, in % of the figure's height: 'mean_2d'/'p95_2d' on the picture
    plane, 'mean_3d'/'p95_3d' with depth relative to each part's root."""
    truth = relative_depth(traced.parts)
    ours = relative_depth(lifted)
    d2 = np.linalg.norm(ours[..., :2] - truth[..., :2], axis=-1).reshape(-1)
    d3 = np.linalg.norm(ours - truth, axis=-1).reshape(-1)
    pct = 100.0 / FIGURE_HEIGHT
    return {
        "mean_2d": float(np.mean(d2) * pct),
        "p95_2d": float(np.percentile(d2, 95) * pct),
        "mean_3d": float(np.mean(d3) * pct),
        "p95_3d": float(np.percentile(d3, 95) * pct),
    }
