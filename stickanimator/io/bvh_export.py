"""Write BVH motion capture: the avatar's skeleton with its animation, or the lifted 3D stick
figure itself as a skeleton ("motion capture from drawings").

Pure writers over plain data. Rotations are converted from quaternions to Euler angles with
scipy's Rotation at this boundary, in the order the file's CHANNELS lines name
(`EULER_ORDER`: Z, then X, then Y, intrinsic, as in the CMU clips), unwrapped from frame to
frame so no channel jumps by 360 degrees. Units are the data's own: the avatar's (metres for
glTF) or canvas units for the stick figure; axes are +y up, +z toward the viewer.
"""

from __future__ import annotations

import io as _io
import os
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..core.retarget import AvatarMotion, smallest_rotation_quats
from ..core.skeleton import Skeleton
from .stickfile import write_atomic

#: the Euler order of every rotation channel (intrinsic axes, first listed applied first)
EULER_ORDER = "ZXY"
_ROT_CHANNELS = [f"{axis}rotation" for axis in EULER_ORDER]
_POS_CHANNELS = ["Xposition", "Yposition", "Zposition"]
_EPS = 1e-9

#: The stick figure as a skeleton: (joint name, (part, point), parent joint name). The torso
#: runs pelvis (point 4) up to the neck (point 0); arms hang from the shoulders (torso point
#: 1), legs from the pelvis; every limb keeps its five drawn points.
STICK_JOINTS: tuple[tuple[str, tuple[int, int], str | None], ...] = (
    ("Hips", (0, 4), None),
    ("Spine", (0, 3), "Hips"),
    ("Spine1", (0, 2), "Spine"),
    ("Spine2", (0, 1), "Spine1"),
    ("Neck", (0, 0), "Spine2"),
    ("LeftArm", (1, 0), "Spine2"),
    ("LeftArmMid", (1, 1), "LeftArm"),
    ("LeftForeArm", (1, 2), "LeftArmMid"),
    ("LeftForeArmMid", (1, 3), "LeftForeArm"),
    ("LeftHand", (1, 4), "LeftForeArmMid"),
    ("RightArm", (2, 0), "Spine2"),
    ("RightArmMid", (2, 1), "RightArm"),
    ("RightForeArm", (2, 2), "RightArmMid"),
    ("RightForeArmMid", (2, 3), "RightForeArm"),
    ("RightHand", (2, 4), "RightForeArmMid"),
    ("LeftUpLeg", (3, 0), "Hips"),
    ("LeftUpLegMid", (3, 1), "LeftUpLeg"),
    ("LeftLeg", (3, 2), "LeftUpLegMid"),
    ("LeftLegMid", (3, 3), "LeftLeg"),
    ("LeftFoot", (3, 4), "LeftLegMid"),
    ("RightUpLeg", (4, 0), "Hips"),
    ("RightUpLegMid", (4, 1), "RightUpLeg"),
    ("RightLeg", (4, 2), "RightUpLegMid"),
    ("RightLegMid", (4, 3), "RightLeg"),
    ("RightFoot", (4, 4), "RightLegMid"),
)
#: rest direction of each part in the stick skeleton's T-pose (left is +x, CONVENTIONS.md)
_PART_REST_DIR = {0: (0.0, 1.0, 0.0), 1: (1.0, 0.0, 0.0), 2: (-1.0, 0.0, 0.0)}
_LEG_REST_DIR = (0.0, -1.0, 0.0)
#: the child whose direction a joint's rotation follows (the torso's, where a joint has several)
_STICK_AIM = {"Hips": "Spine", "Spine2": "Neck"}


@dataclass(frozen=True)
class BVHData:
    """A BVH in memory: names, parents (-1 root, parents before children, depth-first),
    offsets (J, 3), end-site offsets (J, 3) or NaN, positions per frame for joints with
    position channels (F, J, 3) (NaN where a joint has none), local rotations (F, J, 4) xyzw,
    frame_time seconds."""

    names: list[str]
    parents: np.ndarray
    offsets: np.ndarray
    end_sites: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    frame_time: float


def _safe_names(names: Sequence[str]) -> list[str]:
    out: list[str] = []
    for name in names:
        clean = re.sub(r"[^A-Za-z0-9_.:\-]", "_", str(name)) or "joint"
        candidate, k = clean, 1
        while candidate in out:
            k += 1
            candidate = f"{clean}_{k}"
        out.append(candidate)
    return out


def _depth_first(parents: np.ndarray) -> list[int]:
    children: list[list[int]] = [[] for _ in parents]
    for j, p in enumerate(parents):
        if p >= 0:
            children[int(p)].append(j)
    order: list[int] = []
    stack = [j for j in range(len(parents)) if parents[j] < 0][::-1]
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(children[j][::-1])
    return order


def bvh_text(data: BVHData) -> str:
    """The file's text. Joints with position channels get six channels, the others three."""
    J = len(data.names)
    F = data.rotations.shape[0]
    has_pos = np.isfinite(data.positions).all(axis=(0, 2)) if F else np.zeros(J, bool)
    children: list[list[int]] = [[] for _ in range(J)]
    for j, p in enumerate(data.parents):
        if p >= 0:
            children[int(p)].append(j)
    lines: list[str] = ["HIERARCHY"]
    columns: list[np.ndarray] = []
    with warnings.catch_warnings():
        # at gimbal lock scipy sets the third angle to zero: the rotation is still exact
        warnings.filterwarnings("ignore", "Gimbal lock detected", UserWarning)
        angles = Rotation.from_quat(data.rotations.reshape(-1, 4)).as_euler(EULER_ORDER)
    eulers = np.degrees(np.unwrap(angles.reshape(F, J, 3), axis=0))

    def vec(v) -> str:
        return " ".join(f"{float(x):.6f}" for x in v)

    def write(j: int, depth: int) -> None:
        pad = "  " * depth
        kind = "ROOT" if data.parents[j] < 0 else "JOINT"
        lines.append(f"{pad}{kind} {data.names[j]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {vec(data.offsets[j])}")
        chans = (_POS_CHANNELS if has_pos[j] else []) + _ROT_CHANNELS
        lines.append(f"{pad}  CHANNELS {len(chans)} {' '.join(chans)}")
        if has_pos[j]:
            columns.append(data.positions[:, j])
        columns.append(eulers[:, j])
        for c in children[j]:
            write(c, depth + 1)
        if not children[j]:
            end = data.end_sites[j]
            lines.extend(
                [
                    f"{pad}  End Site",
                    f"{pad}  {{",
                    f"{pad}    OFFSET {vec(end if np.isfinite(end).all() else (0.0, 0.0, 0.0))}",
                    f"{pad}  }}",
                ]
            )
        lines.append(f"{pad}}}")

    roots = [j for j in range(J) if data.parents[j] < 0]
    if len(roots) != 1:
        raise ValueError("a BVH skeleton has exactly one root")
    write(roots[0], 0)
    lines += ["MOTION", f"Frames: {F}", f"Frame Time: {data.frame_time:.8f}"]
    out = _io.StringIO()
    out.write("\n".join(lines) + "\n")
    table = np.concatenate(columns, axis=1) if columns else np.zeros((F, 0))
    np.savetxt(out, np.round(table, 6) + 0.0, fmt="%.6f", delimiter=" ")
    return out.getvalue()


def avatar_bvh(skeleton: Skeleton, motion: AvatarMotion, fps: float) -> BVHData:
    """The avatar's skeleton and motion as BVH data. Offsets are the rest translations times
    the parent's accumulated scale (BVH has no scale; rigs with uniform scales come out
    exact). A skeleton with several roots gets one more root, `Root`, at the origin."""
    order = _depth_first(skeleton.parents)
    J = skeleton.n_joints
    F = motion.frame_count
    index = {j: k for k, j in enumerate(order)}
    parents = np.array(
        [index[int(skeleton.parents[j])] if skeleton.parents[j] >= 0 else -1 for j in order]
    )
    scale = np.ones(J)
    for j in range(J):  # parents before children
        s = float(np.mean(skeleton.rest_scales[j]))
        p = int(skeleton.parents[j])
        scale[j] = s * (scale[p] if p >= 0 else 1.0)
    parent_scale = np.array(
        [scale[int(skeleton.parents[j])] if skeleton.parents[j] >= 0 else 1.0 for j in order]
    )
    offsets = skeleton.rest_translations[order] * parent_scale[:, None]
    rotations = np.asarray(motion.local_rotations, dtype=float)[:, order]
    positions = np.full((F, J, 3), np.nan)
    roots = np.flatnonzero(parents < 0)
    root_t = np.asarray(motion.root_translation, dtype=float).reshape(F, 3)
    positions[:, roots] = offsets[roots][None] + root_t[:, None]
    # end sites continue the leaf's bone by half its length, in the leaf's own frame
    end_sites = np.full((J, 3), np.nan)
    has_child = np.zeros(J, bool)
    has_child[parents[parents >= 0]] = True
    for k in np.flatnonzero(~has_child):
        j = order[k]
        along = Rotation.from_quat(skeleton.rest_rotations[j]).inv().apply(offsets[k]) / max(
            scale[j], _EPS
        )
        end_sites[k] = (
            0.5 * along if np.linalg.norm(along) > _EPS else (0.0, 0.05 / max(scale[j], _EPS), 0.0)
        )
    names = _safe_names([skeleton.names[j] for j in order])
    if len(roots) > 1:
        names = ["Root", *names]
        parents = np.concatenate([[-1], np.where(parents < 0, 0, parents + 1)])
        offsets = np.vstack([np.zeros(3), offsets])
        end_sites = np.vstack([np.full(3, np.nan), end_sites])
        positions = np.concatenate([np.zeros((F, 1, 3)), positions], axis=1)
        positions[:, 1:][:, roots] = np.nan
        rotations = np.concatenate([np.tile([0.0, 0.0, 0.0, 1.0], (F, 1, 1)), rotations], axis=1)
        # the old roots keep their offsets (from the new root at the origin) and root motion
        # moves the new root
        positions[:, 0] = root_t
    return BVHData(names, parents, offsets, end_sites, positions, rotations, 1.0 / float(fps))


def stick_bvh(stick3d: np.ndarray, fps: float, head_length: float | None = None) -> BVHData:
    """The lifted stick figure (F, 5, 5, 3), canvas units, as a BVH skeleton (`STICK_JOINTS`)
    in a T-pose of the figure's mean segment lengths. Each joint turns by the smallest
    rotation taking its rest direction onto the drawn one; because a drawn limb stretches a
    little from frame to frame, every joint also carries its offset per frame (position
    channels), so the file reproduces the drawn points exactly. An undrawn part keeps its
    rest pose. `head_length` is the end site above the neck (default: a fifth of the torso)."""
    s3 = np.asarray(stick3d, dtype=float)
    if s3.ndim != 4 or s3.shape[1:] != (5, 5, 3):
        raise ValueError(f"stick3d must have shape (F, 5, 5, 3), got {s3.shape}")
    F = len(s3)
    names = [n for n, _, _ in STICK_JOINTS]
    index = {n: k for k, n in enumerate(names)}
    parents = np.array([index[p] if p is not None else -1 for _, _, p in STICK_JOINTS])
    points = np.stack([s3[:, part, point] for _, (part, point), _ in STICK_JOINTS], axis=1)
    # rest offsets: mean drawn segment lengths along each part's T-pose direction
    offsets = np.zeros((len(names), 3))
    for k, (_, (part, point), parent) in enumerate(STICK_JOINTS):
        if parent is None:
            continue
        seg = np.linalg.norm(points[:, k] - points[:, index[parent]], axis=1)
        seg = seg[np.isfinite(seg)]
        length = float(np.mean(seg)) if len(seg) else 0.0
        if part in (1, 2, 3, 4) and point == 0:
            length = 0.0  # limbs start at the shoulder / pelvis
        offsets[k] = length * np.asarray(_PART_REST_DIR.get(part, _LEG_REST_DIR))
    torso = float(np.sum(np.linalg.norm(offsets[1:5], axis=1)))
    end_sites = np.full((len(names), 3), np.nan)
    for k, (name, (part, _), _) in enumerate(STICK_JOINTS):
        if name == "Neck":
            end_sites[k] = (0.0, head_length if head_length is not None else torso / 5, 0.0)
        elif name.endswith(("Hand", "Foot")):
            d = np.asarray(_PART_REST_DIR.get(part, _LEG_REST_DIR))
            end_sites[k] = d * max(float(np.linalg.norm(offsets[k])), torso / 20)
    aim: dict[int, int] = {}
    for k, p in enumerate(parents):
        if p >= 0:
            aim.setdefault(int(p), k)
    for parent, child in _STICK_AIM.items():
        aim[index[parent]] = index[child]
    world = [Rotation.identity(F)] * len(names)
    local = np.tile([0.0, 0.0, 0.0, 1.0], (F, len(names), 1))
    pos = np.empty((F, len(names), 3))
    for k in range(len(names)):  # parents before children
        p = int(parents[k])
        parent_rot = world[p] if p >= 0 else Rotation.identity(F)
        here = points[:, k]
        if p >= 0:
            fallback = pos[:, p] + parent_rot.apply(offsets[k])
            here = np.where(np.isfinite(here).all(axis=1)[:, None], here, fallback)
        else:
            here = np.where(np.isfinite(here).all(axis=1)[:, None], here, 0.0)
        pos[:, k] = here
        rot = parent_rot
        c = aim.get(k)
        if c is not None and np.linalg.norm(offsets[c]) > _EPS:
            rest_dir = offsets[c] / np.linalg.norm(offsets[c])
            target = points[:, c] - here
            n = np.linalg.norm(target, axis=1, keepdims=True)
            ok = np.isfinite(n[:, 0]) & (n[:, 0] > _EPS)
            current = parent_rot.apply(np.tile(rest_dir, (F, 1)))
            goal = np.where(ok[:, None], target / np.where(ok[:, None], n, 1.0), current)
            fallback_axis = np.cross(current, np.eye(3)[int(np.argmin(np.abs(rest_dir)))])
            fallback_axis /= np.maximum(np.linalg.norm(fallback_axis, axis=1, keepdims=True), _EPS)
            delta = Rotation.from_quat(smallest_rotation_quats(current, goal, fallback_axis))
            rot = delta * parent_rot
            local[:, k] = (parent_rot.inv() * rot).as_quat()
        world[k] = rot
    positions = np.empty((F, len(names), 3))
    positions[:, 0] = pos[:, 0]
    for k in range(1, len(names)):
        p = int(parents[k])
        positions[:, k] = world[p].inv().apply(pos[:, k] - pos[:, p])
    return BVHData(names, parents, offsets, end_sites, positions, local, 1.0 / float(fps))


def write_bvh(path: str | os.PathLike, data: BVHData) -> None:
    """Write the BVH atomically (a failed write leaves any old file)."""
    write_atomic(path, bvh_text(data).encode("ascii"))
