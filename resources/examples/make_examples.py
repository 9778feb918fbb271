"""Make the example projects shipped under File ▸ Open Example.

Run from the repository: `python resources/examples/make_examples.py`. Each pose is built from
joint angles (a simple two-bone limb per arm and leg), resampled to 5 points by arc length with
the engine's own `resample_polyline`, so the files hold exactly what drawing would give.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stickanimator.core.pose import Pose
from stickanimator.core.project import Project, Settings
from stickanimator.core.strokes import resample_polyline
from stickanimator.io.stickfile import write_project

HERE = Path(__file__).resolve().parent
HEAD = np.array([0.0, 120.0])
RADIUS = 25.0
NECK, PELVIS = np.array([0.0, 95.0]), np.array([0.0, -20.0])
UPPER_ARM, FOREARM = 52.0, 48.0
THIGH, SHIN = 66.0, 62.0


def direction(degrees: float) -> np.ndarray:
    """A unit vector: 0 degrees points straight down, positive angles turn toward +x."""
    a = np.radians(degrees)
    return np.array([np.sin(a), -np.cos(a)])


def limb(root, upper_deg, lower_deg, upper_len, lower_len) -> np.ndarray:
    """(5, 2) points of a two-bone limb; `lower_deg` is the absolute angle of the lower bone."""
    middle = root + upper_len * direction(upper_deg)
    end = middle + lower_len * direction(lower_deg)
    return resample_polyline(np.array([root, middle, end]))


def figure(
    left_arm=(30, 20),
    right_arm=(-30, -20),
    left_leg=(8, 4),
    right_leg=(-8, -4),
    lean: float = 0.0,
    rise: float = 0.0,
    eyes=(0.0, 0.0),
) -> Pose:
    """A pose from (upper, lower) angles per limb; `lean` tilts the torso (degrees),
    `rise` lifts the whole figure (canvas units)."""
    lift = np.array([0.0, rise])
    pelvis = PELVIS + lift
    top = pelvis + (NECK[1] - PELVIS[1]) * -direction(lean)
    torso = resample_polyline(np.array([top, pelvis]))
    head = top + (HEAD - NECK) + np.array([0.0, 0.0])
    shoulder, hip = torso[1], torso[4]
    parts = np.stack(
        [
            torso,
            limb(shoulder, *left_arm, UPPER_ARM, FOREARM),
            limb(shoulder, *right_arm, UPPER_ARM, FOREARM),
            limb(hip, *left_leg, THIGH, SHIN),
            limb(hip, *right_leg, THIGH, SHIN),
        ]
    )
    return Pose(head_center=head, head_radius=RADIUS, eyes=eyes, parts=parts)


def wave() -> Project:
    """Raise the left hand and wave three times, then put it down again (3 s at 30 fps)."""
    rest = figure(left_arm=(25, 15))
    up_a = figure(left_arm=(115, 160), eyes=(0.4, 0.1))
    up_b = figure(left_arm=(115, 200), eyes=(0.4, 0.1), lean=-3)
    keys = {0: rest, 14: up_a, 24: up_b, 34: up_a, 44: up_b, 54: up_a, 64: up_b, 76: rest}
    return Project(settings=Settings(fps=30, duration_frames=90), keys=keys)


def jumping_jacks() -> Project:
    """Two jumping jacks: arms and legs out in a star as the figure hops (2 s at 30 fps)."""
    closed = figure(left_arm=(12, 8), right_arm=(-12, -8), left_leg=(3, 2), right_leg=(-3, -2))
    crouch = figure(
        left_arm=(20, 10), right_arm=(-20, -10), left_leg=(10, -8), right_leg=(-10, 8), rise=-12
    )
    star = figure(
        left_arm=(140, 160),
        right_arm=(-140, -160),
        left_leg=(24, 24),
        right_leg=(-24, -24),
        rise=14,
        eyes=(0.0, 0.3),
    )
    keys = {0: closed, 8: crouch, 16: star, 24: crouch, 32: star, 40: crouch, 50: closed}
    return Project(settings=Settings(fps=30, duration_frames=60), keys=keys)


def main() -> None:
    for name, project in (("wave", wave()), ("jumping-jacks", jumping_jacks())):
        path = HERE / f"{name}.stick"
        write_project(project, path, backup=False)
        print(f"wrote {path} ({len(project.keys)} keys)")


if __name__ == "__main__":
    main()
