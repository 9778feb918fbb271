"""Stick figures drawn as a user draws them, a tuning set for the facing guess of drawings
(`benchmarks/facing_drawn.py --tuning`), kept apart from `benchmarks/drawn_poses.py`, which is
held out (run once, after rules are chosen here and on the mocap tuning subjects). Written down
before the guess was run on them, in the same way: five strokes each in canvas units (+y up,
the torso from just below the head to the pelvis, two arms from the shoulder, two legs from
the pelvis), with the facing meant. Other profile walks, runs, jumps and fights than the
held-out set's, drawn with gentle bends as well as deep ones, and front poses, including ones
that bend a knee or an elbow sideways in the picture plane (a dancer's raised knee, a shrug).
Facing left is the mirror image of facing right.
"""

from __future__ import annotations

from benchmarks.drawn_poses import Stroke

_TORSO: Stroke = [(0, 95), (0, -45)]

#: Profile poses facing the screen's right (+x is forward).
PROFILE_RIGHT: dict[str, list[Stroke]] = {
    "stroll, contact": [
        _TORSO,
        [(0, 60), (12, 15), (30, -25)],
        [(0, 60), (-12, 15), (-20, -30)],
        [(0, -45), (22, -125), (38, -203)],
        [(0, -45), (-18, -125), (-40, -198)],
    ],
    "stroll, passing": [
        _TORSO,
        [(0, 60), (2, 10), (8, -38)],
        [(0, 60), (-4, 10), (-4, -38)],
        [(0, -45), (3, -125), (0, -205)],
        [(0, -45), (20, -115), (5, -185)],
    ],
    "stroll, straight arms": [
        _TORSO,
        [(0, 60), (10, 12), (20, -35)],
        [(0, 60), (-10, 12), (-20, -35)],
        [(0, -45), (20, -124), (34, -204)],
        [(0, -45), (-16, -124), (-36, -200)],
    ],
    "sprint": [
        [(8, 95), (0, -45)],
        [(0, 60), (18, 20), (42, 40)],
        [(0, 60), (-25, 25), (-15, -15)],
        [(0, -45), (40, -95), (25, -165)],
        [(0, -45), (-30, -120), (-65, -185)],
    ],
    "jump, crouch": [
        [(10, 90), (0, -45)],
        [(0, 60), (-20, 20), (-35, -15)],
        [(0, 60), (-18, 22), (-30, -18)],
        [(0, -45), (40, -95), (0, -140)],
        [(0, -45), (38, -98), (-3, -142)],
    ],
    "jump, tuck": [
        _TORSO,
        [(0, 60), (20, 30), (45, 45)],
        [(0, 60), (18, 28), (40, 42)],
        [(0, -45), (50, -60), (30, -110)],
        [(0, -45), (45, -65), (25, -115)],
    ],
    "punch": [
        _TORSO,
        [(0, 60), (35, 62), (70, 64)],
        [(0, 60), (12, 25), (30, 50)],
        [(0, -45), (28, -122), (40, -203)],
        [(0, -45), (-22, -124), (-38, -203)],
    ],
    "push": [
        [(15, 92), (0, -45)],
        [(0, 60), (30, 55), (62, 58)],
        [(0, 60), (28, 50), (60, 52)],
        [(0, -45), (20, -125), (30, -203)],
        [(0, -45), (-30, -120), (-60, -190)],
    ],
    "climb a step": [
        _TORSO,
        [(0, 60), (8, 12), (22, -30)],
        [(0, 60), (-8, 14), (-10, -34)],
        [(0, -45), (45, -85), (40, -150)],
        [(0, -45), (-5, -125), (-10, -205)],
    ],
}

#: Poses facing the viewer.
FRONT: dict[str, list[Stroke]] = {
    "standing, arms down": [
        _TORSO,
        [(0, 60), (12, 10), (18, -40)],
        [(0, 60), (-12, 10), (-18, -40)],
        [(0, -45), (12, -125), (18, -205)],
        [(0, -45), (-12, -125), (-18, -205)],
    ],
    "jumping jack": [
        _TORSO,
        [(0, 60), (40, 65), (80, 70)],
        [(0, 60), (-40, 65), (-80, 70)],
        [(0, -45), (30, -120), (55, -195)],
        [(0, -45), (-30, -120), (-55, -195)],
    ],
    "shrug": [
        _TORSO,
        [(0, 60), (35, 30), (55, 60)],
        [(0, 60), (-35, 30), (-55, 60)],
        [(0, -45), (10, -125), (12, -205)],
        [(0, -45), (-10, -125), (-12, -205)],
    ],
    "hands up": [
        _TORSO,
        [(0, 60), (35, 70), (40, 115)],
        [(0, 60), (-35, 70), (-40, 115)],
        [(0, -45), (14, -125), (20, -205)],
        [(0, -45), (-14, -125), (-20, -205)],
    ],
    "dance, knee raised": [
        _TORSO,
        [(0, 60), (40, 90), (60, 125)],
        [(0, 60), (-30, 25), (-8, -15)],
        [(0, -45), (45, -80), (10, -120)],
        [(0, -45), (-8, -125), (-10, -205)],
    ],
    "sitting, facing us": [
        _TORSO,
        [(0, 60), (20, 15), (25, -30)],
        [(0, 60), (-20, 15), (-25, -30)],
        [(0, -45), (25, -70), (28, -140)],
        [(0, -45), (-25, -70), (-28, -140)],
    ],
    "run toward the viewer": [
        _TORSO,
        [(0, 60), (20, 20), (15, 40)],
        [(0, 60), (-20, 15), (-28, -30)],
        [(0, -45), (10, -100), (12, -160)],
        [(0, -45), (-10, -125), (-14, -205)],
    ],
}

#: Sequences of keys (15 frames apart) of the poses above.
SEQUENCES: dict[str, list[str]] = {
    "stroll cycle": ["stroll, contact", "stroll, passing", "stroll, contact", "stroll, passing"],
    "stroll, straight arms": ["stroll, straight arms", "stroll, passing", "stroll, straight arms"],
    "sprint cycle": ["sprint", "stroll, passing", "sprint", "stroll, passing"],
    "jump": ["jump, crouch", "jump, tuck", "jump, crouch"],
    "punch and push": ["punch", "push", "punch"],
    "climb": ["climb a step", "stroll, passing", "climb a step"],
}
FRONT_SEQUENCES: dict[str, list[str]] = {
    "jumping jacks": ["standing, arms down", "jumping jack", "standing, arms down", "jumping jack"],
    "dance": ["shrug", "dance, knee raised", "hands up"],
    "run toward us, sit": ["run toward the viewer", "standing, arms down", "sitting, facing us"],
}
