"""The anatomy table is the one source: the .stick schema, the settings, the proportions and
the retargeter's roles must say what it says."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core import anatomy, proportions
from stickanimator.core.project import Settings
from stickanimator.io import stickfile


@pytest.fixture(scope="module")
def schema() -> dict:
    return stickfile.schema()


def test_the_schema_names_the_tables_parts_points_and_segments(schema):
    defs = schema["$defs"]
    keyframe = defs["keyframe"]["properties"]
    assert tuple(keyframe["parts"]["properties"]) == anatomy.PART_NAMES
    assert tuple(keyframe["depth"]["properties"]) == anatomy.PART_NAMES
    assert defs["points"]["minItems"] == defs["points"]["maxItems"] == anatomy.N_POINTS
    assert defs["flags"]["minItems"] == defs["flags"]["maxItems"] == anatomy.N_SEGMENTS
    assert sorted(defs["flags"]["items"]["enum"]) == sorted(anatomy.DEPTH_FLAGS)
    eyes = keyframe["head"]["properties"]["eyes"]["items"]
    assert (eyes["minimum"], eyes["maximum"]) == (-anatomy.EYES_LIMIT, anatomy.EYES_LIMIT)


def test_the_schema_holds_the_tables_settings_limits_and_choices(schema):
    settings = schema["properties"]["settings"]["properties"]
    assert (settings["fps"]["minimum"], settings["fps"]["maximum"]) == (
        anatomy.FPS_MIN,
        anatomy.FPS_MAX,
    )
    duration = settings["duration_frames"]
    assert (duration["minimum"], duration["maximum"]) == (
        anatomy.DURATION_MIN,
        anatomy.DURATION_MAX,
    )
    assert tuple(settings["interpolation"]["enum"]) == anatomy.INTERPOLATIONS
    assert tuple(settings["proportions"]["enum"]) == anatomy.PROPORTION_PRESETS
    assert schema["properties"]["version"]["const"] == anatomy.FORMAT_VERSION
    assert stickfile.VERSION == anatomy.FORMAT_VERSION


def test_settings_accept_exactly_the_tables_limits():
    Settings(fps=anatomy.FPS_MAX, duration_frames=anatomy.DURATION_MAX)
    Settings(fps=anatomy.FPS_MIN, duration_frames=anatomy.DURATION_MIN)
    for bad in (
        {"fps": anatomy.FPS_MAX + 1},
        {"fps": anatomy.FPS_MIN - 1},
        {"duration_frames": anatomy.DURATION_MAX + 1},
        {"interpolation": "cubic"},
    ):
        with pytest.raises(ValueError):
            Settings(**bad)
    for preset in anatomy.PROPORTION_PRESETS:
        ratios = proportions.bone_ratios(preset)
        assert ratios.shape == (anatomy.N_BONES,) and np.all(ratios > 0)


def test_attach_points_and_bone_layout():
    assert anatomy.LIMB_ATTACH == (anatomy.SHOULDER,) * 2 + (anatomy.PELVIS,) * 2
    for part in range(anatomy.N_PARTS):
        cols = anatomy.BONE_NAMES[anatomy.bone_columns(part)]
        assert len(cols) == anatomy.BONES_PER_PART
    assert anatomy.BONE_NAMES[anatomy.bone_columns(anatomy.PART_INDEX["left_leg"])] == (
        "left_thigh",
        "left_shank",
    )
    for a, b in anatomy.PAIRS.values():
        assert a.startswith("left_") and b == a.replace("left_", "right_")


def test_roles_are_the_parts_and_the_head():
    assert set(anatomy.PART_OF_ROLE) == set(anatomy.PART_NAMES)
    assert anatomy.PART_OF_ROLE["torso"] == (anatomy.TORSO, True)
    assert set(anatomy.ROLE_NAMES) == {*anatomy.PART_NAMES, "head"}
    assert anatomy.label("left_arm") == "left arm"
    assert anatomy.label_capitalised("right_leg") == "Right leg"
    assert anatomy.label_title("left_arm") == "Left Arm"


def test_the_mappings_roles_are_the_tables():
    from stickanimator.core.mapping import ROLES

    assert ROLES == anatomy.ROLE_NAMES
