"""Body proportions for lifting: each stick bone's length as a fraction of standing height.

`adult` follows Drillis & Contini (1966), "Body segment parameters", as tabulated in
D. A. Winter, *Biomechanics and Motor Control of Human Movement* (4th ed., 2009), Fig. 4.1:
shoulder height 0.818 H, hip 0.530 H, chin 0.870 H, upper arm 0.186 H, forearm 0.146 H,
thigh 0.245 H, shank 0.246 H. `child` uses the proportions of a 5–6-year-old (about 5.5 head
heights, legs ~0.42 H; after the growth charts summarised by Huelke 1998, "An overview of
anatomical considerations of infants and children in the adult world of automobile safety
design"). `cartoon` is the common 3-heads-tall character sheet (short limbs, long torso).
Only the ratios matter: one scale for the whole animation is fitted to the drawing.
"""

from __future__ import annotations

import numpy as np

# the lifted bones and the presets are the anatomy table's (BONE_NAMES re-exported for lift.py)
from .anatomy import BONE_NAMES, PROPORTION_PRESETS

__all__ = ["BONE_NAMES", "PRESETS", "bone_ratios", "upper_fraction"]

_PRESETS: dict[str, dict[str, float]] = {
    # neck: chin (head circle) to shoulder line; trunk: shoulder line to hip joint
    "adult": {"neck": 0.052, "trunk": 0.288, "upper_arm": 0.186, "forearm": 0.146,
              "thigh": 0.245, "shank": 0.246},
    "child": {"neck": 0.040, "trunk": 0.300, "upper_arm": 0.165, "forearm": 0.135,
              "thigh": 0.210, "shank": 0.200},
    "cartoon": {"neck": 0.030, "trunk": 0.250, "upper_arm": 0.140, "forearm": 0.130,
                "thigh": 0.150, "shank": 0.150},
}  # fmt: skip

#: tests/core/test_anatomy.py checks that every preset has its ratios here
PRESETS = PROPORTION_PRESETS


def bone_ratios(preset: str) -> np.ndarray:
    """(10,) bone lengths as fractions of height, in BONE_NAMES order."""
    if preset not in _PRESETS:
        raise ValueError(f"proportions must be one of {', '.join(PRESETS)}, got {preset!r}")
    p = _PRESETS[preset]
    limbs = [p["upper_arm"], p["forearm"]] * 2 + [p["thigh"], p["shank"]] * 2
    return np.array([p["neck"], p["trunk"], *limbs])


def upper_fraction(preset: str) -> np.ndarray:
    """(4,) for each limb (left arm, right arm, left leg, right leg): the upper bone's share
    of the limb, used to place the elbow or knee on a limb drawn straight."""
    r = bone_ratios(preset)[2:].reshape(4, 2)
    return r[:, 0] / r.sum(axis=1)
