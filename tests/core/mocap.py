"""Stick figures made from real motion capture (CMU clips in ../shared/assets/bvh): the
ground truth for lifting. Each part is the polyline over the body's joints, resampled by arc
length to 5 points in 3D. Limbs run from the shoulder or hip joint itself: a stick figure has
no shoulder width, so the comparison is made on each limb's depth relative to its first point
(and the torso's relative to the pelvis), which is what foreshortening can tell."""

from __future__ import annotations

import numpy as np

from stickanimator.io.bvh import BVHMotion

# "shoulders" and "hips" are the midpoints between the two shoulder and the two hip joints:
# where a stick figure's arms and legs leave its torso.
TORSO = ("Head", "shoulders", "Spine", "hips")
LIMBS = {
    "left_arm": ("LeftArm", "LeftForeArm", "LeftHand"),
    "right_arm": ("RightArm", "RightForeArm", "RightHand"),
    "left_leg": ("LeftUpLeg", "LeftLeg", "LeftFoot"),
    "right_leg": ("RightUpLeg", "RightLeg", "RightFoot"),
}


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


def mocap_sticks(motion: BVHMotion, step: int = 4) -> tuple[np.ndarray, float]:
    """(F, 5, 5, 3) true 3D stick poses every `step` mocap frames, and the figure's height
    (head top to toes in the first frame). z is relative: the torso's to the pelvis, each
    limb's to its first point; compare with `relative_depth` of a lifted pose."""
    w = motion.world_positions(slice(None, None, step))
    idx = {n: motion.index(n) for n in motion.names}
    mids = {"shoulders": ("LeftArm", "RightArm"), "hips": ("LeftUpLeg", "RightUpLeg")}
    for name, (a, b) in mids.items():
        idx[name] = w.shape[1]
        w = np.concatenate([w, 0.5 * (w[:, idx[a]] + w[:, idx[b]])[:, None]], axis=1)
    torso = resample3d(w[:, [idx[n] for n in TORSO]], fixed_first=1)
    parts = [torso] + [resample3d(w[:, [idx[n] for n in LIMBS[p]]]) for p in LIMBS]
    sticks = np.stack(parts, axis=1)
    sticks[:, 0, :, 2] -= sticks[:, 0, 4:5, 2]  # torso: pelvis at z = 0
    sticks[:, 1:, :, 2] -= sticks[:, 1:, :1, 2]  # limbs: depth relative to their root
    first = motion.world_positions(slice(0, 1))[0]
    height = first[idx["Head_end"], 1] - min(
        first[idx["LeftToeBase"], 1], first[idx["RightToeBase"], 1]
    )
    return sticks, float(height)


def relative_depth(stick3d: np.ndarray) -> np.ndarray:
    """(F, 5, 5) z as mocap_sticks gives it: torso from the pelvis, limbs from their root."""
    z = stick3d[..., 2].copy()
    z[:, 0] -= z[:, 0, 4:5]
    z[:, 1:] -= z[:, 1:, :1]
    return z
