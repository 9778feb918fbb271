"""The stick figure's anatomy and the project's settings, as data: the one table that the
engine, the document, the file format (its schema is checked against this by
tests/core/test_anatomy.py), the UI and the avatar code read. Nothing else restates a part
index, an attach point, the bone layout, a role, a display name or a settings limit.

CONVENTIONS.md, "The stick figure", describes the same figure in words.
"""

from __future__ import annotations

from dataclasses import dataclass

#: The `.stick` format version this code writes and reads (older ones are migrated).
FORMAT_VERSION = 2

# -- parts and points ---------------------------------------------------------------------------
#: The five parts, always in this order (a pose's `parts` axis).
PART_NAMES: tuple[str, ...] = ("torso", "left_arm", "right_arm", "left_leg", "right_leg")
PART_INDEX: dict[str, int] = {name: i for i, name in enumerate(PART_NAMES)}
N_PARTS = len(PART_NAMES)
#: Points per part (resampled by arc length from the stroke) and segments between them.
N_POINTS = 5
N_SEGMENTS = N_POINTS - 1

TORSO = PART_INDEX["torso"]
#: The limbs, in part order, and their part indices.
LIMB_NAMES: tuple[str, ...] = PART_NAMES[1:]
LIMB_INDICES: tuple[int, ...] = tuple(PART_INDEX[name] for name in LIMB_NAMES)

#: Torso points: 0 the neck (touching the head circle), 1 the shoulder, 4 the pelvis.
NECK, SHOULDER, PELVIS = 0, 1, N_POINTS - 1
#: For each limb, the torso point it hangs from.
ATTACH_POINT: dict[str, int] = {
    "left_arm": SHOULDER,
    "right_arm": SHOULDER,
    "left_leg": PELVIS,
    "right_leg": PELVIS,
}
#: The same in limb order (LIMB_NAMES), for indexing arrays of every limb at once.
LIMB_ATTACH: tuple[int, ...] = tuple(ATTACH_POINT[name] for name in LIMB_NAMES)
#: The left/right pairs that "swap sides" exchanges.
PAIRS: dict[str, tuple[str, str]] = {
    "arms": ("left_arm", "right_arm"),
    "legs": ("left_leg", "right_leg"),
}

# -- bones --------------------------------------------------------------------------------------
#: Each part carries two lifted bones (torso: neck and trunk; a limb: upper and lower, split
#: at the elbow or knee found per frame), laid out part after part.
BONES_PER_PART = 2
BONE_NAMES: tuple[str, ...] = (
    "neck",
    "trunk",
    "left_upper_arm",
    "left_forearm",
    "right_upper_arm",
    "right_forearm",
    "left_thigh",
    "left_shank",
    "right_thigh",
    "right_shank",
)
N_BONES = len(BONE_NAMES)


def bone_columns(part: int) -> slice:
    """The columns of part `part`'s bones in an array laid out in BONE_NAMES order."""
    return slice(BONES_PER_PART * part, BONES_PER_PART * (part + 1))


# -- avatar roles -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Role:
    """A chain of avatar joints that one piece of the drawing drives. `part` is the stick
    part feeding it (None: the head, driven by the eyes); `reversed` when the chain runs
    the other way to the part's points (the torso chain goes pelvis -> head, its points
    neck -> pelvis)."""

    name: str
    part: int | None
    reversed: bool = False


ROLE_TABLE: tuple[Role, ...] = (
    Role("torso", TORSO, reversed=True),
    *(Role(name, PART_INDEX[name]) for name in LIMB_NAMES),
    Role("head", None),
)
ROLE_NAMES: tuple[str, ...] = tuple(role.name for role in ROLE_TABLE)
#: Roles driven by a stick part: role -> (part index, reversed).
PART_OF_ROLE: dict[str, tuple[int, bool]] = {
    role.name: (role.part, role.reversed) for role in ROLE_TABLE if role.part is not None
}

# -- display names ------------------------------------------------------------------------------
#: How a part or a role is named in a sentence ("the left arm is not drawn").
LABELS: dict[str, str] = {name: name.replace("_", " ") for name in (*PART_NAMES, "head")}


def label(name: str) -> str:
    """'left_arm' -> 'left arm' (in a sentence)."""
    return LABELS.get(name, name.replace("_", " "))


def label_capitalised(name: str) -> str:
    """'left_arm' -> 'Left arm' (a menu entry, a tooltip's first word)."""
    return label(name).capitalize()


def label_title(name: str) -> str:
    """'left_arm' -> 'Left Arm' (an undo step's name)."""
    return label(name).title()


# -- settings -----------------------------------------------------------------------------------
FPS_MIN, FPS_MAX = 1, 240
#: The longest animation: 20 minutes at 30 fps (see core.project.MAX_DURATION_FRAMES).
DURATION_MIN, DURATION_MAX = 1, 36_000
INTERPOLATIONS: tuple[str, ...] = ("spline", "linear", "bspline")
PROPORTION_PRESETS: tuple[str, ...] = ("adult", "child", "cartoon")
#: Depth flags per segment: 0 infer, +1 the far end comes toward the viewer, -1 it goes away.
DEPTH_AUTO, DEPTH_TOWARD, DEPTH_AWAY = 0, 1, -1
DEPTH_FLAGS: tuple[int, ...] = (DEPTH_AWAY, DEPTH_AUTO, DEPTH_TOWARD)
#: The eyes' offset lies in [-EYES_LIMIT, EYES_LIMIT]² (see CONVENTIONS.md).
EYES_LIMIT = 1.0
