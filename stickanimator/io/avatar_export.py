"""The avatar part of the frames export and the `inspect` report, as plain dicts and text.

`document.avatar_session.AvatarSession.frames_section` (the app's and the CLI's frames
export) and `stickanimator inspect` call these; the JSON layout is the "avatar" object of
CONVENTIONS.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.anatomy import PAIRS, ROLE_NAMES
from ..core.mapping import Mapping, parse_name
from ..core.retarget import AvatarMotion
from ..core.skeleton import Avatar
from .avatar import load_humanoid
from .frames_export import AVATAR_DIGITS, avatar_section


def avatar_frames_section(avatar: Avatar, motion: AvatarMotion, mapping: Mapping) -> dict:
    """The frames export's "avatar" object (`frames_export.avatar_section`) as plain lists,
    rounded to the frames export's digits."""
    return avatar_section(avatar, motion, mapping, _rounded)


def _rounded(array) -> list:
    return np.round(np.asarray(array, dtype=float), AVATAR_DIGITS).tolist()


def mirrored_labels(avatar: Avatar, mapping: Mapping) -> bool:
    """True when the joints mapped as left are named as right ones (Bob.md5mesh)."""
    sides = [
        parse_name(avatar.skeleton.names[getattr(mapping, role)[0]]).side
        for role in (PAIRS["arms"][0], PAIRS["legs"][0])
    ]
    return all(side == "right" for side in sides)


def rest_pose_kind(avatar: Avatar, mapping: Mapping) -> tuple[str, float]:
    """("T-pose" | "A-pose" | "other", mean degrees of the arms below horizontal)."""
    pos = avatar.skeleton.rest_world_positions()
    angles = []
    for role in PAIRS["arms"]:
        chain = list(getattr(mapping, role))
        d = pos[chain[-1]] - pos[chain[0]]
        angles.append(np.degrees(np.arctan2(-d[1], np.hypot(d[0], d[2]))))
    angle = float(np.mean(angles)) + 0.0  # + 0.0 turns -0.0 into 0.0
    angle = 0.0 if abs(angle) < 0.5 else angle
    kind = "T-pose" if abs(angle) < 15 else "A-pose" if 15 <= angle <= 60 else "other"
    return kind, angle


def inspect_report(path, overrides: dict | None = None) -> tuple[str, dict]:
    """(human-readable text, JSON-ready dict) describing an avatar's detected mapping.

    Raises AvatarError (one sentence naming the file) when it cannot be used."""
    avatar, mapping = load_humanoid(path, overrides)
    sk = avatar.skeleton
    kind, angle = rest_pose_kind(avatar, mapping)
    pos = sk.rest_world_positions()
    height = float(np.ptp(pos[:, 1])) if len(pos) else 0.0
    names = mapping.names(sk)
    data = {
        "file": str(avatar.source),
        "name": avatar.name,
        "joints": sk.n_joints,
        "meshes": len(avatar.meshes),
        "vertices": avatar.vertex_count,
        "method": mapping.method,
        "rest_pose": kind,
        "arm_angle_below_horizontal_deg": round(angle, 1),
        "skeleton_height": round(height, 4),
        "mapping": names,
    }
    how = {
        "vrm": "the file's VRM humanoid map",
        "names": "bone names",
        "hierarchy": "the hierarchy's shape",
        "override": "the project's overrides",
    }
    label = "default avatar" if avatar.source == "default" else Path(avatar.source).name
    lines = [
        f"{label}: {sk.n_joints} joints, {len(avatar.meshes)} skinned mesh{'' if len(avatar.meshes) == 1 else 'es'}, "
        f"{avatar.vertex_count} vertices",
        f"rest pose: {kind} (arms {angle:.0f} degrees below horizontal); limbs found by {how.get(mapping.method, mapping.method)}",
    ]
    width = max(len(r) for r in ROLE_NAMES)
    lines += [f"  {role:<{width}}  {' > '.join(names[role])}" for role in ROLE_NAMES]
    if mapping.confidence:
        data["confidence"] = {r: round(mapping.confidence.get(r, 0.0), 2) for r in ROLE_NAMES}
        data["reasons"] = {r: mapping.reasons.get(r, "") for r in ROLE_NAMES}
        lines += [
            f"  {role:<{width}}  {mapping.confidence.get(role, 0.0):.0%} sure: {mapping.reasons.get(role, '')}"
            for role in ROLE_NAMES
        ]
    if avatar.turned_degrees % 360:
        data["turned_degrees"] = round(avatar.turned_degrees, 1)
        lines.append(
            f"turned {avatar.turned_degrees:.0f} degrees to face the viewer ({avatar.facing_reason})"
        )
    if mirrored_labels(avatar, mapping):
        data["mirrored_side_labels"] = True
        lines.append(
            "note: the file labels its sides the other way round; StickAnimator's left is the "
            "avatar's +x side, the arm seen on the screen's right"
        )
    return "\n".join(lines), data
