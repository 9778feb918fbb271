"""Editing a pose like a rig: forward kinematics, two-bone IK, the root handle, mirroring.

The figure is a hierarchy rooted at the pelvis (torso point 4): the torso runs up to the neck
(point 0), the head hangs from the neck, the arms from the shoulder (torso point 1) and the
legs from the pelvis. Every edit here returns a new `Pose` and keeps every segment length,
except `stretched`, which is the modifier-key drag that changes one point (and never folds the
torso through itself). Angles are radians, anticlockwise on the canvas (+y up).
"""

from __future__ import annotations

import numpy as np

from .pose import ATTACH_POINT, N_POINTS, PART_INDEX, Pose

_TORSO = PART_INDEX["torso"]
_PELVIS = N_POINTS - 1
_EPS = 1e-12


def _rotation(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def _rotate(points: np.ndarray, pivot: np.ndarray, angle: float) -> np.ndarray:
    """points (..., 2) turned by `angle` about `pivot` (2,)."""
    return (np.asarray(points) - pivot) @ _rotation(angle).T + pivot


def _angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """Signed angle turning direction a (2,) onto b (2,)."""
    return float(np.arctan2(a[0] * b[1] - a[1] * b[0], a @ b))


def _limbs_at(pose: Pose, attach: int) -> list[int]:
    return [PART_INDEX[n] for n, a in ATTACH_POINT.items() if a == attach and pose.has(n)]


def rotated(pose: Pose, part: str, index: int, target) -> Pose:
    """Forward kinematics: drag point `index` of `part` toward `target` (2,) by turning the
    segment that ends there about its parent joint, carrying its children along.

    Limbs turn about point index-1 (points index.. move); a limb's point 0 is its torso joint,
    so dragging it drags that torso point. The torso turns about the point below the dragged
    one (its parent toward the pelvis), carrying the points above it, the head and, when the
    shoulder moves, the arms. The pelvis is the root: dragging it moves the whole figure."""
    i = PART_INDEX[part]
    if not pose.drawn[i]:
        raise ValueError(f"{part} is not drawn")
    target = np.asarray(target, dtype=float).reshape(2)
    if part != "torso" and index == 0:
        if not pose.has("torso"):
            return translated(pose, target - pose.parts[i, 0])
        return rotated(pose, "torso", ATTACH_POINT[part], target)
    parts = pose.parts.copy()
    if part != "torso":
        pivot = parts[i, index - 1]
        angle = _angle_between(parts[i, index] - pivot, target - pivot)
        parts[i, index:] = _rotate(parts[i, index:], pivot, angle)
        return pose.replace(parts=parts)
    if index == _PELVIS:
        return translated(pose, target - parts[i, _PELVIS])
    pivot = parts[i, index + 1]
    angle = _angle_between(parts[i, index] - pivot, target - pivot)
    parts[i, : index + 1] = _rotate(parts[i, : index + 1], pivot, angle)
    for attach in range(index + 1):  # limbs hanging from the points that turned
        for limb in _limbs_at(pose, attach):
            parts[limb] = _rotate(parts[limb], pivot, angle)
    head = _rotate(pose.head_center, pivot, angle)
    return pose.replace(parts=parts, head_center=head)


def stretched(pose: Pose, part: str, index: int, target) -> Pose:
    """The modifier-key drag: move one point where the user puts it, changing lengths. The
    head follows the neck and the limbs follow their torso joint. Dragging an end of the
    torso (neck or pelvis) scales and turns the whole torso about its other end, so it can
    stretch or shrink but never fold through itself."""
    i = PART_INDEX[part]
    if not pose.drawn[i]:
        raise ValueError(f"{part} is not drawn")
    target = np.asarray(target, dtype=float).reshape(2)
    if part != "torso" and index == 0 and pose.has("torso"):
        return stretched(pose, "torso", ATTACH_POINT[part], target)
    if part != "torso" or index not in (0, _PELVIS):
        return pose.with_point(part, index, target)
    parts = pose.parts.copy()
    torso = parts[_TORSO].copy()
    fixed = torso[_PELVIS] if index == 0 else torso[0]
    old, new = torso[index] - fixed, target - fixed
    if np.linalg.norm(old) <= _EPS or np.linalg.norm(new) <= _EPS:
        return pose
    # the similarity (scale and turn about `fixed`) taking the dragged end onto the target
    scale = np.linalg.norm(new) / np.linalg.norm(old)
    m = scale * _rotation(_angle_between(old, new))
    parts[_TORSO] = (torso - fixed) @ m.T + fixed
    for attach in range(N_POINTS):
        for limb in _limbs_at(pose, attach):
            parts[limb] += parts[_TORSO, attach] - torso[attach]
    head = pose.head_center + (parts[_TORSO, 0] - torso[0])
    return pose.replace(parts=parts, head_center=head)


def reached(pose: Pose, part: str, target) -> Pose:
    """Two-bone IK: move a limb's end (point 4) to `target` (2,), keeping both bones' lengths
    and the way the limb bends. The upper bone is points 0–2 and the lower 2–4, each moved
    rigidly (so every segment keeps its length); the middle point (2) is the elbow or knee.
    A target out of reach is met as nearly as possible: the limb points straight at it."""
    if part == "torso":
        raise ValueError("IK drags a limb's end, not the torso")
    i = PART_INDEX[part]
    if not pose.drawn[i]:
        raise ValueError(f"{part} is not drawn")
    pts = pose.parts[i]
    target = np.asarray(target, dtype=float).reshape(2)
    root, mid, end = pts[0], pts[2], pts[4]
    a, b = np.linalg.norm(mid - root), np.linalg.norm(end - mid)
    to = target - root
    d = float(np.linalg.norm(to))
    if a <= _EPS or b <= _EPS:
        return pose
    u = to / d if d > _EPS else (end - root) / max(np.linalg.norm(end - root), _EPS)
    d = float(np.clip(d, abs(a - b), a + b))
    cos_root = np.clip((a * a + d * d - b * b) / (2 * a * d), -1.0, 1.0) if d > _EPS else 1.0
    bend = np.sign((mid - root)[0] * (end - mid)[1] - (mid - root)[1] * (end - mid)[0])
    side = -bend if bend != 0 else 1.0
    perp = np.array([-u[1], u[0]])
    elbow = root + a * (cos_root * u + side * np.sqrt(1.0 - cos_root**2) * perp)
    new_end = root + d * u
    parts = pose.parts.copy()
    upper = _angle_between(mid - root, elbow - root)
    parts[i, :3] = _rotate(pts[:3], root, upper)
    lower = _angle_between(end - mid, new_end - elbow)
    parts[i, 2:] = _rotate(pts[2:], mid, lower) + (elbow - mid)
    parts[i, 2] = elbow
    return pose.replace(parts=parts)


def translated(pose: Pose, offset) -> Pose:
    """The whole figure (head, torso and limbs) moved by `offset` (2,)."""
    offset = np.asarray(offset, dtype=float).reshape(2)
    return pose.replace(parts=pose.parts + offset, head_center=pose.head_center + offset)


def root_pivot(pose: Pose) -> np.ndarray:
    """(2,) where the root handle sits: the pelvis, or the head's centre before the torso."""
    return pose.parts[_TORSO, _PELVIS] if pose.has("torso") else pose.head_center.copy()


def transformed(pose: Pose, offset=(0.0, 0.0), angle: float = 0.0) -> Pose:
    """The root handle: the whole figure turned by `angle` about the pelvis, then moved by
    `offset`. Lengths, bends and the eyes' direction relative to the body are kept."""
    pivot = root_pivot(pose)
    offset = np.asarray(offset, dtype=float).reshape(2)
    parts = _rotate(pose.parts, pivot, angle) + offset
    head = _rotate(pose.head_center, pivot, angle) + offset
    return pose.replace(parts=parts, head_center=head)


def _torso_axis(pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """A point on the figure's mirror line and its unit direction: pelvis to neck, or the
    vertical through the head before there is a torso."""
    if pose.has("torso"):
        torso = pose.part("torso")
        axis = torso[0] - torso[_PELVIS]
        n = np.linalg.norm(axis)
        if n > _EPS:
            return torso[_PELVIS], axis / n
    return pose.head_center, np.array([0.0, 1.0])


def _reflect(points: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> np.ndarray:
    rel = np.asarray(points) - origin
    along = rel @ axis
    return origin + 2 * along[..., None] * axis - rel


def mirrored(pose: Pose) -> Pose:
    """Left and right exchanged across the torso's line: each limb takes the other's pose,
    reflected, with its depth flags; the head and eyes are reflected too."""
    origin, axis = _torso_axis(pose)
    parts = _reflect(pose.parts, origin, axis)
    depth = pose.depth.copy()
    for a, b in (("left_arm", "right_arm"), ("left_leg", "right_leg")):
        ia, ib = PART_INDEX[a], PART_INDEX[b]
        parts[[ia, ib]] = parts[[ib, ia]]
        depth[[ia, ib]] = depth[[ib, ia]]
    head = _reflect(pose.head_center, origin, axis)
    eyes = _reflect(pose.eyes, np.zeros(2), axis)
    return pose.replace(parts=parts, depth=depth, head_center=head, eyes=eyes)


def with_limb_shape(pose: Pose, part: str, shape, depth=None, mirror: bool = False) -> Pose:
    """Paste a limb: `shape` (5, 2) points of a copied limb, placed with its root on `part`'s
    torso joint (so it hangs where this limb hangs); `mirror` reflects it across the torso's
    line first (pasting a left arm's pose onto the right arm). `depth` (4,) flags go with it."""
    if part == "torso":
        raise ValueError("paste a limb onto an arm or a leg")
    shape = np.asarray(shape, dtype=float).reshape(N_POINTS, 2)
    if not np.isfinite(shape).all():
        raise ValueError("the copied limb has no points")
    rel = shape - shape[0]
    if mirror:
        _, axis = _torso_axis(pose)
        rel = _reflect(rel, np.zeros(2), axis)
    if pose.has("torso"):
        root = pose.part("torso")[ATTACH_POINT[part]]
    elif pose.has(part):
        root = pose.part(part)[0]
    else:
        raise ValueError("draw the torso before pasting a limb")
    out = pose.with_part(part, root + rel)
    if depth is not None:
        d = out.depth.copy()
        d[PART_INDEX[part]] = np.asarray(depth, dtype=np.int8).reshape(-1)
        out = out.replace(depth=d)
    return out
