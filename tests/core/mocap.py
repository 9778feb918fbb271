"""Stick figures made from real motion capture (CMU clips in ../shared/assets/bvh): the
ground truth for lifting, traced the way a person draws.

The clip is turned about the vertical so that the performer faces the viewer on average
(its left hip at +x), projected orthographically onto the screen, and traced: the torso
from the head through the shoulders' midpoint to the hips' midpoint, each limb shoulder-elbow-
wrist or hip-knee-ankle, each part resampled by arc length to 5 points. A stick figure has no
shoulder width, so each drawn limb starts at its torso joint and the comparison is made on
each limb's depth relative to its first point (and the torso's relative to the pelvis), which
is what foreshortening can tell.

Both of cgspeed's skeletons are read: MotionBuilder-friendly names (`Head`, `LeftArm`, ...) and
Daz-friendly ones (`head`, `lShldr`, ...). The performer is the CMU subject, the file name's
first number."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from stickanimator.io.bvh import BVHMotion

#: Our joint names -> (MotionBuilder name, Daz name). "shoulders" and "hips" are added as the
#: midpoints of the two shoulder and the two hip joints: where a stick figure's arms and legs
#: leave its torso.
JOINTS = {
    "head": ("Head", "head"),
    "head_top": ("Head_end", None),
    "neck": ("Neck", "neck"),
    "spine": ("Spine", "abdomen"),
    "l_shoulder": ("LeftArm", "lShldr"),
    "l_elbow": ("LeftForeArm", "lForeArm"),
    "l_wrist": ("LeftHand", "lHand"),
    "r_shoulder": ("RightArm", "rShldr"),
    "r_elbow": ("RightForeArm", "rForeArm"),
    "r_wrist": ("RightHand", "rHand"),
    "l_hip": ("LeftUpLeg", "lThigh"),
    "l_knee": ("LeftLeg", "lShin"),
    "l_ankle": ("LeftFoot", "lFoot"),
    "l_toe": ("LeftToeBase", "lFoot_end"),
    "r_hip": ("RightUpLeg", "rThigh"),
    "r_knee": ("RightLeg", "rShin"),
    "r_ankle": ("RightFoot", "rFoot"),
    "r_toe": ("RightToeBase", "rFoot_end"),
}
TORSO = ("head", "shoulders", "spine", "hips")
LIMBS = {
    "left_arm": ("l_shoulder", "l_elbow", "l_wrist"),
    "right_arm": ("r_shoulder", "r_elbow", "r_wrist"),
    "left_leg": ("l_hip", "l_knee", "l_ankle"),
    "right_leg": ("r_hip", "r_knee", "r_ankle"),
}


def subject(path: str | Path) -> str:
    """The CMU performer of a clip file: '01' for 01_01.bvh or cmu_01_14_....bvh."""
    m = re.search(r"(\d\d)_\d\d", Path(path).name)
    if m is None:
        raise ValueError(f"no CMU subject_trial in {Path(path).name}")
    return m.group(1)


def resample3d(poly: np.ndarray, fixed_first: int | None = None) -> np.ndarray:
    """(F, N, 3) polylines -> (F, 5, 3) by arc length. With `fixed_first`, point 1 is that
    vertex of the polyline (the torso's shoulder) and points 2..4 are spread after it."""
    seg = np.linalg.norm(np.diff(poly, axis=1), axis=2)
    s = np.concatenate([np.zeros((len(poly), 1)), np.cumsum(seg, 1)], 1)
    if fixed_first is None:
        targets = s[:, -1:] * np.linspace(0, 1, 5)[None]
    else:
        a = s[:, fixed_first : fixed_first + 1]
        targets = np.concatenate(
            [np.zeros_like(a), a + (s[:, -1:] - a) * np.linspace(0, 1, 4)[None]], 1
        )
    out = np.empty((len(poly), 5, 3))
    for f in range(len(poly)):  # test data preparation only
        for k in range(3):
            out[f, :, k] = np.interp(targets[f], s[f], poly[f, :, k])
    return out


def joints_at(motion: BVHMotion, frames: slice | np.ndarray) -> dict[str, np.ndarray]:
    """World positions (F, 3) of our joints (JOINTS, with "shoulders" and "hips" added) at
    `frames` of the clip, in either of cgspeed's namings."""
    daz = "hip" in motion.names
    w = motion.world_positions(frames)
    out: dict[str, np.ndarray] = {}
    for ours, names in JOINTS.items():
        name = names[1] if daz else names[0]
        if name is not None:
            out[ours] = w[:, motion.index(name)]
    if daz:  # no head-top end site: the head reaches as far above the head joint as the neck
        out["head_top"] = out["head"] + (out["head"] - out["neck"])
    out["shoulders"] = 0.5 * (out["l_shoulder"] + out["r_shoulder"])
    out["hips"] = 0.5 * (out["l_hip"] + out["r_hip"])
    return out


def _joints(motion: BVHMotion, step: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Our joints every `step` frames (the first frame, a T-pose in cgspeed's MotionBuilder
    files, skipped), and the first frame's head top and toe heights."""
    first = joints_at(motion, slice(0, 1))
    return joints_at(motion, slice(1, None, step)), np.array(
        [first["head_top"][0, 1], first["l_toe"][0, 1], first["r_toe"][0, 1]]
    )


def mocap_sticks(
    motion: BVHMotion, step: int = 4, view_yaw: float = 0.0
) -> tuple[np.ndarray, float]:
    """(F, 5, 5, 3) true 3D stick poses every `step` mocap frames, and the figure's height
    (head top to toes in the first frame). x and y are the drawing (limbs start at their
    torso joint); z is relative: the torso's to the pelvis, each limb's to its first point;
    compare with `relative_depth` of a lifted pose. The performer faces the viewer on
    average, or is turned `view_yaw` degrees from there about the vertical (90: facing the
    screen's right, 180: away)."""
    j, top_toes = _joints(motion, step)
    j = _facing_viewer(j)
    if view_yaw:
        a = np.radians(view_yaw)
        turn = np.array(
            [[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]]
        )
        j = {k: v @ turn.T for k, v in j.items()}
    torso = resample3d(np.stack([j[n] for n in TORSO], axis=1), fixed_first=1)
    limbs = [resample3d(np.stack([j[n] for n in LIMBS[p]], axis=1)) for p in LIMBS]
    sticks = np.stack([torso] + limbs, axis=1)
    for p, attach in zip(range(1, 5), (1, 1, 4, 4), strict=True):  # no shoulder width
        sticks[:, p, :, :2] += (sticks[:, 0, attach, :2] - sticks[:, p, 0, :2])[:, None]
    sticks[:, 0, :, 2] -= sticks[:, 0, 4:5, 2]  # torso: pelvis at z = 0
    sticks[:, 1:, :, 2] -= sticks[:, 1:, :1, 2]  # limbs: depth relative to their root
    height = top_toes[0] - min(top_toes[1], top_toes[2])
    return sticks, float(height)


def relative_depth(stick3d: np.ndarray) -> np.ndarray:
    """(F, 5, 5) z as mocap_sticks gives it: torso from the pelvis, limbs from their root."""
    z = stick3d[..., 2].copy()
    z[:, 0] -= z[:, 0, 4:5]
    z[:, 1:] -= z[:, 1:, :1]
    return z


def bone_depths_truth(motion: BVHMotion, step: int = 4) -> np.ndarray:
    """(F, 10) each bone's true signed depth (its far joint's z minus its near joint's, +z
    toward the viewer) in proportions.BONE_NAMES order, at the frames of `mocap_sticks`:
    the neck from the head to the shoulders' midpoint, the trunk from there to the hips'
    midpoint, each limb's upper and lower bone."""
    j, _ = _joints(motion, step)
    j = _facing_viewer(j)
    pairs = [("head", "shoulders"), ("shoulders", "hips")]
    for limb in LIMBS.values():
        pairs += [(limb[0], limb[1]), (limb[1], limb[2])]
    return np.stack([j[b][:, 2] - j[a][:, 2] for a, b in pairs], axis=1)


def _facing_viewer(j: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The joints turned about the vertical so that the performer faces the viewer on average
    (its hips' left-right axis, averaged over the clip as a direction, along +x)."""
    axis = j["l_hip"] - j["r_hip"]
    axis = axis / np.maximum(np.linalg.norm(axis[:, [0, 2]], axis=1), 1e-12)[:, None]
    across = axis.mean(axis=0)
    yaw = np.arctan2(across[2], across[0])  # rotate about y so that `across` points to +x
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return {k: v @ rot.T for k, v in j.items()}


def facing_truth(motion: BVHMotion, step: int = 4, view_yaw: float = 0.0) -> np.ndarray:
    """(F,) the performer's true facing in degrees (0 faces the viewer, +90 the screen's
    right, 180 away; from the hips' left-right line) at the frames of `mocap_sticks` with the
    same `step` and `view_yaw`."""
    j, _ = _joints(motion, step)
    j = _facing_viewer(j)
    across = j["l_hip"] - j["r_hip"]
    yaw = np.degrees(np.arctan2(-across[:, 2], across[:, 0])) + view_yaw  # facing = across x up
    return np.mod(yaw + 180.0, 360.0) - 180.0


def bone_depths_truth_turned(motion: BVHMotion, step: int = 4, view_yaw: float = 0.0) -> np.ndarray:
    """`bone_depths_truth` with the performer turned `view_yaw` degrees about the vertical
    from facing the viewer, as `mocap_sticks(..., view_yaw=)` turns it."""
    j, _ = _joints(motion, step)
    j = _facing_viewer(j)
    a = np.radians(view_yaw)
    turn = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])
    j = {k: v @ turn.T for k, v in j.items()}
    pairs = [("head", "shoulders"), ("shoulders", "hips")]
    for limb in LIMBS.values():
        pairs += [(limb[0], limb[1]), (limb[1], limb[2])]
    return np.stack([j[b][:, 2] - j[a][:, 2] for a, b in pairs], axis=1)
