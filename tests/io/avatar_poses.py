"""Synthetic lifted stick poses (5, 5, 3) in canvas units for the avatar tests, and the
angle measures of "what you draw is what you see", written independently of core.retarget."""

from __future__ import annotations

import numpy as np

TORSO_LEN = 100.0
ARM_LEN = 90.0
LEG_LEN = 110.0


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def limb(root, upper_dir, lower_dir, length) -> np.ndarray:
    """5 points: two straight halves (upper, lower) of `length`, bend at point 2."""
    u, lo = _unit(upper_dir), _unit(lower_dir)
    root = np.asarray(root, dtype=float)
    half = length / 2
    return np.array(
        [
            root,
            root + u * half / 2,
            root + u * half,
            root + u * half + lo * half / 2,
            root + u * half + lo * half,
        ]
    )


def figure(
    left_arm=((1, -0.6, 0), (1, -0.6, 0)),
    right_arm=((-1, -0.6, 0), (-1, -0.6, 0)),
    left_leg=((0.1, -1, 0), (0, -1, 0)),
    right_leg=((-0.1, -1, 0), (0, -1, 0)),
    torso_dir=(0, -1, 0),
    torso_bend=(0, -1, 0),
    pelvis=(0.0, 0.0, 0.0),
) -> np.ndarray:
    """A (5, 5, 3) pose; each limb is (upper direction, lower direction); the torso runs from
    the neck (point 0) down to the pelvis, its lower half along `torso_bend`."""
    top = limb((0, 0, 0), torso_dir, torso_bend, TORSO_LEN)
    torso = top - top[4] + np.asarray(pelvis, dtype=float)
    shoulder, hip = torso[1], torso[4]
    return np.stack(
        [
            torso,
            limb(shoulder, *left_arm, ARM_LEN),
            limb(shoulder, *right_arm, ARM_LEN),
            limb(hip, *left_leg, LEG_LEN),
            limb(hip, *right_leg, LEG_LEN),
        ]
    )


POSES: dict[str, np.ndarray] = {
    "rest": figure(),
    "arms_up": figure(left_arm=((0.3, 1, 0), (0.2, 1, 0)), right_arm=((-0.3, 1, 0), (-0.2, 1, 0))),
    "arms_crossed": figure(
        left_arm=((0.4, -0.6, 0.7), (-1, 0.2, 0.15)), right_arm=((-0.4, -0.5, 0.75), (1, 0.25, 0.1))
    ),
    "reach_toward_viewer": figure(
        left_arm=((0.25, 0.05, 1), (0.15, 0.05, 1)), right_arm=((-0.3, -0.2, 0.9), (-0.1, 0.1, 1))
    ),
    "reach_away": figure(
        left_arm=((0.3, 0.1, -1), (0.2, 0.2, -1)), right_arm=((-0.3, -0.3, -0.9), (-0.2, -0.2, -1))
    ),
    "kick": figure(
        right_leg=((-0.1, -0.3, 1), (0, 0.4, 1)),
        left_arm=((1, 0.3, -0.2), (1, 0.5, 0)),
        right_arm=((-0.6, -0.8, 0.3), (-0.2, -0.5, 0.8)),
    ),
    "side_kick": figure(left_leg=((1, -0.5, 0), (1, 0.2, 0))),
    "squat": figure(
        left_leg=((0.25, -0.35, 1), (0.05, -1, -0.35)),
        right_leg=((-0.25, -0.35, 1), (-0.05, -1, -0.35)),
        left_arm=((0.3, -0.2, 1), (0.2, 0, 1)),
        right_arm=((-0.3, -0.2, 1), (-0.2, 0, 1)),
        torso_dir=(0, -1, -0.35),
        torso_bend=(0, -1, -0.2),
        pelvis=(0, -60, -10),
    ),
    "bent_elbows_knees": figure(
        left_arm=((1, -0.3, 0), (0.1, 1, 0)),
        right_arm=((-1, -0.3, 0), (-0.1, -1, 0.2)),
        left_leg=((0.6, -1, 0.2), (-0.1, -1, 0)),
        right_leg=((-0.3, -0.7, 0.7), (0, -1, -0.5)),
    ),
    "lean_and_wave": figure(
        torso_dir=(0.4, -1, 0),
        torso_bend=(0.1, -1, 0.1),
        left_arm=((1, 1, 0), (-0.3, 1, 0)),
        right_arm=((-1, -1.5, 0.3), (-0.4, -1, 0)),
    ),
}


def random_poses(n: int, seed: int = 0) -> list[np.ndarray]:
    """Seeded random limb directions (upper halves roughly where a body could put them)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):

        def rnd(bias):
            return np.asarray(bias, dtype=float) + rng.normal(size=3) * 0.8

        out.append(
            figure(
                left_arm=(rnd((1, 0, 0)), rnd((1, 0, 0))),
                right_arm=(rnd((-1, 0, 0)), rnd((-1, 0, 0))),
                left_leg=(rnd((0.2, -1, 0.2)), rnd((0, -1, 0))),
                right_leg=(rnd((-0.2, -1, 0.2)), rnd((0, -1, 0))),
                torso_dir=rnd((0, -2, 0)) * 0.5,
                torso_bend=rnd((0, -2, 0)) * 0.5,
            )
        )
    return out


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    cos = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def point_at_fraction(points: np.ndarray, fraction: float) -> np.ndarray:
    """Point at an arc-length fraction of a polyline (N, 3), by np.interp per coordinate."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    s = fraction * cum[-1]
    return np.array([np.interp(s, cum, points[:, k]) for k in range(points.shape[1])])


PART_OF_ROLE = {"torso": 0, "left_arm": 1, "right_arm": 2, "left_leg": 3, "right_leg": 4}


def drawn_part(pose: np.ndarray, role: str) -> np.ndarray:
    """The part's points from the torso outward (the torso reversed: pelvis to neck)."""
    pts = pose[PART_OF_ROLE[role]]
    return pts[::-1] if role == "torso" else pts


def pose_errors(rest_positions, mapping, posed_positions, pose) -> tuple[list[float], list[float]]:
    """(front-view errors, 3D bone errors) in degrees for one pose.

    Front view: each chain's root->end and root->middle-joint directions projected on (x, y)
    against the drawn part's; directions whose projection is shorter than a quarter of their
    3D length (pointing at the viewer) are left out of the 2D measure (their angle is
    undefined on screen) but kept in the 3D one. 3D: every chain bone against the drawn
    polyline's chord between the points at the bone's end joints' rest arc-length fractions.
    """
    front, bones = [], []
    for role in PART_OF_ROLE:
        chain = list(getattr(mapping, role))
        drawn = drawn_part(pose, role)
        rest = rest_positions[chain]
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(rest, axis=0), axis=1))])
        frac = cum / cum[-1]
        targets = np.array([point_at_fraction(drawn, f) for f in frac])
        posed = posed_positions[chain]
        mid = len(chain) // 2
        for a_idx, b_idx in ((0, len(chain) - 1), (0, mid)):
            got = posed[b_idx] - posed[a_idx]
            want = targets[b_idx] - targets[a_idx]
            if np.linalg.norm(want[:2]) >= 0.25 * np.linalg.norm(want):
                front.append(float(angle_deg(got[:2], want[:2])))
        bones.extend(angle_deg(np.diff(posed, axis=0), np.diff(targets, axis=0)).tolist())
    return front, bones
