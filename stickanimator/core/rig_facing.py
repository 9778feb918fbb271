"""Which way a rig faces, and turning it to face the viewer (+z).

StickAnimator's avatars face +z with their left at +x (glTF's convention); left and right limbs
are then told apart by position. Rigs as tools export them face -z (VRM 0.x, Godot), +x (Rigify
metarigs exported as-is, COLLADA conversions) or any other way. The facing is read from the
body itself, with or without bone names:

- the lateral axis is the horizontal direction the upper body spreads in most (shoulders and
  arms, principal axis of the joint positions above the middle of the body's height);
- the front is the side the feet stick out to: the lowest part of the body (soles and toes,
  the mesh's vertices, or the joints when there is no mesh) lies forward of the lower legs;
- when the feet say nothing (no feet, flat stumps), the side labels of the bone names decide
  (the anatomical left is at up x front); else the rig is taken to face +z.

The angle is snapped to a quarter turn when it is within `SNAP_DEG` of one (rigs are modelled
along an axis; the estimate is noisy by a few degrees).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mapping import parse_name, relevant_joints
from .skeleton import Avatar, turned_about_y
from .skinning import skin

SNAP_DEG = 20.0
#: Feet must stick forward of the lower legs by this fraction of the height to count.
_FEET_MIN = 0.01


@dataclass(frozen=True)
class Facing:
    """`degrees`: the rig's front measured from +z toward +x (0 = faces the viewer);
    `reason`: how it was found, a clause for `inspect`."""

    degrees: float
    reason: str


def _rest_points(avatar: Avatar) -> np.ndarray | None:
    if not avatar.meshes:
        return None
    world = avatar.skeleton.rest_world_matrices()
    pts = [skin(mesh, world)[0] for mesh in avatar.meshes if len(mesh.positions)]
    if not pts:
        return None
    out = np.concatenate(pts)
    return out[np.isfinite(out).all(axis=1)]


def facing_of(avatar: Avatar) -> Facing:
    """Which way the avatar's rest pose faces."""
    sk = avatar.skeleton
    deforming = avatar.deforming_joints() if avatar.meshes else None
    keep = relevant_joints(sk, deforming)
    joints = sk.rest_world_positions()[keep if keep.sum() >= 5 else slice(None)]
    verts = _rest_points(avatar)
    body = verts if verts is not None and len(verts) >= 20 else joints
    y0, y1 = float(body[:, 1].min()), float(body[:, 1].max())
    height = y1 - y0
    if height <= 0 or len(joints) < 3:
        return Facing(0.0, "too small to tell; kept as it is")
    upper = joints[joints[:, 1] > y0 + 0.5 * height][:, [0, 2]]
    if len(upper) < 3:
        upper = joints[:, [0, 2]]
    centred = upper - upper.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    lateral = np.array([vt[0, 0], 0.0, vt[0, 1]])
    front = np.cross(lateral, [0.0, 1.0, 0.0])  # one of the two candidate fronts
    front /= np.linalg.norm(front)
    sign, reason = 0.0, ""
    feet = body[body[:, 1] < y0 + 0.05 * height]
    shins = body[(body[:, 1] > y0 + 0.1 * height) & (body[:, 1] < y0 + 0.45 * height)]
    if len(feet) and len(shins):
        stick_out = float(np.mean(feet @ front) - np.mean(shins @ front))
        if abs(stick_out) > _FEET_MIN * height:
            sign = np.sign(stick_out)
            reason = "the feet point that way"
    if sign == 0.0:
        pos = sk.rest_world_positions()
        sides = [parse_name(n).side for n in sk.names]
        left = [j for j, s in enumerate(sides) if s == "left"]
        right = [j for j, s in enumerate(sides) if s == "right"]
        if left and right:
            across = pos[left].mean(axis=0) - pos[right].mean(axis=0)
            # the anatomical left is at up x front
            side = float(np.dot(np.cross([0.0, 1.0, 0.0], front), across))
            if abs(side) > 1e-3 * height:
                sign = np.sign(side)
                reason = "the bones named left are on its left"
    if sign == 0.0:
        return Facing(0.0, "no feet or side names to tell by; taken to face the viewer")
    front = front * sign
    degrees = float(np.degrees(np.arctan2(front[0], front[2])))
    quarter = 90.0 * round(degrees / 90.0)
    if abs(degrees - quarter) <= SNAP_DEG:
        degrees = quarter
    degrees = (degrees + 180.0) % 360.0 - 180.0
    return Facing(0.0 if degrees == -0.0 else degrees, reason)


def face_viewer(avatar: Avatar) -> Avatar:
    """The avatar turned about +y to face +z (`turned_degrees` and `facing_reason` say how)."""
    facing = facing_of(avatar)
    if facing.degrees != 0.0:
        avatar = turned_about_y(avatar, -facing.degrees)
    avatar.facing_reason = facing.reason
    return avatar
