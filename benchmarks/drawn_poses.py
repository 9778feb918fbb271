"""Stick figures drawn as a user draws them, for the facing benchmark of drawings
(`benchmarks/facing_drawn.py`): five strokes each in canvas units (+y up, the head at its
default place, the torso from just below the head to the pelvis, then two arms from the
shoulder and two legs from the pelvis), each with the facing its drawer meant. They were
written down once, before the guess was run on them, from how people draw these poses (a
profile walk's contact and passing poses, a run, a crouch, a kick, sitting, a boxing guard;
from the front: standing, a star jump, hands on hips, a wave, a squat, a flex, walking toward
the viewer, a yoga tree pose); no rule in core/facing.py is fitted to them. Facing left is the
mirror image of facing right.

Each stroke is given by its corners; `dense` puts points between them as a mouse drag does.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

Stroke = list[tuple[float, float]]

_TORSO: Stroke = [(0, 95), (0, -45)]

#: Profile poses facing the screen's right (+x is forward).
PROFILE_RIGHT: dict[str, list[Stroke]] = {
    "walk, contact": [
        _TORSO,
        [(0, 60), (16, 22), (51, -19)],
        [(0, 60), (-15, 15), (-29, -45)],
        [(0, -45), (30, -123), (23, -207)],
        [(0, -45), (-25, -122), (-55, -197)],
    ],
    "walk, passing": [
        _TORSO,
        [(0, 60), (4, 5), (14, -40)],
        [(0, 60), (-6, 5), (-8, -45)],
        [(0, -45), (2, -125), (0, -205)],
        [(0, -45), (28, -115), (8, -190)],
    ],
    "run": [
        [(6, 95), (0, -45)],
        [(0, 60), (15, 10), (55, 25)],
        [(0, 60), (-30, 20), (-20, -20)],
        [(0, -45), (45, -100), (30, -175)],
        [(0, -45), (-25, -120), (-80, -140)],
    ],
    "crouch": [
        _TORSO,
        [(0, 60), (-25, 15), (-45, -25)],
        [(0, 60), (-22, 17), (-40, -28)],
        [(0, -45), (50, -90), (8, -150)],
        [(0, -45), (45, -95), (0, -152)],
    ],
    "front kick": [
        _TORSO,
        [(0, 60), (20, 25), (50, 40)],
        [(0, 60), (-30, 20), (-50, -10)],
        [(0, -45), (60, -75), (130, -90)],
        [(0, -45), (-5, -125), (-5, -205)],
    ],
    "sitting": [
        _TORSO,
        [(0, 60), (10, 0), (45, -30)],
        [(0, 60), (8, 2), (40, -32)],
        [(0, -45), (70, -50), (70, -130)],
        [(0, -45), (65, -48), (62, -128)],
    ],
    "boxing guard": [
        _TORSO,
        [(0, 60), (25, 30), (55, 55)],
        [(0, 60), (15, 20), (35, 45)],
        [(0, -45), (25, -125), (30, -205)],
        [(0, -45), (-25, -125), (-40, -205)],
    ],
}

_LEGS: list[Stroke] = [[(0, -45), (10, -125), (15, -205)], [(0, -45), (-10, -125), (-15, -205)]]

#: Poses facing the viewer.
FRONT: dict[str, list[Stroke]] = {
    "standing": [_TORSO, [(0, 60), (22, 15), (35, -35)], [(0, 60), (-22, 15), (-35, -35)], *_LEGS],
    "star jump": [
        _TORSO,
        [(0, 60), (45, 95), (85, 130)],
        [(0, 60), (-45, 95), (-85, 130)],
        [(0, -45), (35, -120), (65, -195)],
        [(0, -45), (-35, -120), (-65, -195)],
    ],
    "hands on hips": [
        _TORSO,
        [(0, 60), (35, 25), (12, -20)],
        [(0, 60), (-35, 25), (-12, -20)],
        *_LEGS,
    ],
    "wave": [_TORSO, [(0, 60), (20, 10), (28, -40)], [(0, 60), (-45, 70), (-50, 120)], *_LEGS],
    "squat": [
        _TORSO,
        [(0, 60), (8, 30), (10, 10)],
        [(0, 60), (-8, 30), (-10, 10)],
        [(0, -45), (45, -85), (40, -155)],
        [(0, -45), (-45, -85), (-40, -155)],
    ],
    "flex": [_TORSO, [(0, 60), (45, 65), (45, 110)], [(0, 60), (-45, 65), (-45, 110)], *_LEGS],
    "walk toward the viewer": [
        _TORSO,
        [(0, 60), (18, 10), (25, -40)],
        [(0, 60), (-18, 10), (-25, -40)],
        [(0, -45), (8, -118), (10, -195)],
        [(0, -45), (-8, -125), (-12, -205)],
    ],
    "tree pose": [
        _TORSO,
        [(0, 60), (10, 100), (3, 140)],
        [(0, 60), (-10, 100), (-3, 140)],
        [(0, -45), (45, -100), (2, -125)],
        [(0, -45), (-3, -125), (-3, -205)],
    ],
}

#: Sequences of keys (15 frames apart) as a user draws an animation, of the poses above.
SEQUENCES: dict[str, list[str]] = {
    "walk cycle": ["walk, contact", "walk, passing", "walk, contact", "walk, passing"],
    "run and land": ["run", "walk, contact", "run"],
    "guard, kick, guard": ["boxing guard", "front kick", "boxing guard"],
    "crouch and sit": ["crouch", "sitting", "crouch"],
}
FRONT_SEQUENCES: dict[str, list[str]] = {
    "stand, wave, hips": ["standing", "wave", "hands on hips"],
    "squat and jump": ["squat", "star jump", "squat"],
}


def dense(corners: Stroke, per_side: int = 12) -> np.ndarray:
    """A stroke's points (n, 2) through its corners, `per_side` points per side."""
    pts = np.asarray(corners, dtype=float)
    out = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        out.extend(a + (b - a) * s / per_side for s in range(1, per_side + 1))
    return np.array(out)


def mirrored(strokes: list[Stroke]) -> list[Stroke]:
    return [[(-x, y) for x, y in s] for s in strokes]


def poses(module=None) -> Iterator[tuple[str, list[Stroke], float]]:
    """(name, strokes, the facing meant, in degrees) for every pose of a drawing set (this
    module's, or another `module` with the same tables), both profiles."""
    profile_right, front = (
        (PROFILE_RIGHT, FRONT) if module is None else (module.PROFILE_RIGHT, module.FRONT)
    )
    for name, strokes in profile_right.items():
        yield f"profile right: {name}", strokes, 90.0
        yield f"profile left: {name}", mirrored(strokes), -90.0
    for name, strokes in front.items():
        yield f"front: {name}", strokes, 0.0


def sequences(module=None) -> Iterator[tuple[str, list[list[Stroke]], float]]:
    """(name, each key's strokes, the facing meant) for every sequence of a drawing set (as
    for `poses`), both profiles."""
    m = module
    profile_right = PROFILE_RIGHT if m is None else m.PROFILE_RIGHT
    front = FRONT if m is None else m.FRONT
    for name, names in (SEQUENCES if m is None else m.SEQUENCES).items():
        keys = [profile_right[n] for n in names]
        yield f"profile right: {name}", keys, 90.0
        yield f"profile left: {name}", [mirrored(k) for k in keys], -90.0
    for name, names in (FRONT_SEQUENCES if m is None else m.FRONT_SEQUENCES).items():
        yield f"front: {name}", [front[n] for n in names], 0.0
