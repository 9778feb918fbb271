"""Stick figures for tests, drawn as a user would: strokes of many points."""

from __future__ import annotations

import numpy as np

from stickanimator.core.pose import Pose
from stickanimator.core.strokes import build_pose

NECK = np.array([0.0, 95.0])
SHOULDER_DROP = 23.75  # torso point 1 sits a quarter of the way down a straight torso
PELVIS = np.array([0.0, 0.0])


def line(a, b, n: int = 25) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(a, float) + t * (np.asarray(b, float) - np.asarray(a, float))


def polyline(*points, n: int = 40) -> np.ndarray:
    """A stroke through the given corners, densely sampled."""
    pts = np.asarray(points, float)
    segs = [line(pts[i], pts[i + 1], n)[:-1] for i in range(len(pts) - 1)]
    return np.vstack(segs + [pts[-1:]])


def arm_stroke(
    angle_deg: float, length: float = 80.0, shoulder=(0.0, 95.0 - SHOULDER_DROP)
) -> np.ndarray:
    a = np.radians(angle_deg)
    return line(shoulder, np.asarray(shoulder) + length * np.array([np.cos(a), np.sin(a)]))


def figure(
    left_arm_deg: float = -60.0,
    right_arm_deg: float = -120.0,
    arm_length: float = 80.0,
    left_leg=(25.0, -100.0),
    right_leg=(-25.0, -100.0),
) -> Pose:
    """A complete figure: straight torso from the head down, arms at the given angles."""
    strokes = [
        line((0.0, 100.0), PELVIS),  # starts inside the head circle: clipped at the neck
        arm_stroke(left_arm_deg, arm_length),
        arm_stroke(right_arm_deg, arm_length),
        line(PELVIS, left_leg),
        line(PELVIS, right_leg),
    ]
    pose, results = build_pose(strokes)
    assert all(r.accepted for r in results), [r.reason for r in results]
    return pose


def random_figure(rng, min_arm: float = 60.0) -> Pose:
    """A complete figure with arms and legs at random angles (seeded `rng`), eyes forward."""
    return figure(
        rng.uniform(-170, 10),
        rng.uniform(170, 350),
        rng.uniform(min_arm, 90),
        left_leg=(rng.uniform(5, 60), rng.uniform(-110, -60)),
        right_leg=(rng.uniform(-60, -5), rng.uniform(-110, -60)),
    )
