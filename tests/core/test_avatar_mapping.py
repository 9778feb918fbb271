"""Finding torso, arms, legs and head: by VRM map, by names in each convention, by shape."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.mapping import (
    ROLES,
    Mapping,
    NotHumanoidError,
    apply_overrides,
    check_humanoid,
    detect_mapping,
    parse_name,
)
from stickanimator.core.skeleton import Skeleton

# generic key -> (parent key, world position); left side keys end in L and sit at +x
_BODY = {
    "Hips": (None, (0, 1.0, 0)),
    "Spine": ("Hips", (0, 1.1, 0)),
    "Chest": ("Spine", (0, 1.3, 0)),
    "Neck": ("Chest", (0, 1.5, 0)),
    "Head": ("Neck", (0, 1.6, 0)),
}


def _side(s: str, sx: float, clavicle: bool, hip_offset: bool) -> dict:
    out = {}
    arm_parent = "Chest"
    if clavicle:
        out[f"Clav{s}"] = ("Chest", (sx * 0.03, 1.45, 0))
        arm_parent = f"Clav{s}"
    out[f"Upper{s}"] = (arm_parent, (sx * 0.18, 1.45, 0))
    out[f"Lower{s}"] = (f"Upper{s}", (sx * 0.45, 1.45, 0))
    out[f"Hand{s}"] = (f"Lower{s}", (sx * 0.70, 1.45, 0))
    out[f"Finger{s}"] = (f"Hand{s}", (sx * 0.78, 1.45, 0.02))
    out[f"FingerTip{s}"] = (f"Finger{s}", (sx * 0.83, 1.45, 0.02))
    out[f"Thumb{s}"] = (f"Hand{s}", (sx * 0.74, 1.44, 0.05))
    out[f"ThumbTip{s}"] = (f"Thumb{s}", (sx * 0.77, 1.43, 0.08))
    leg_parent = "Hips"
    if hip_offset:
        out[f"HipJoint{s}"] = ("Hips", (0, 1.0, 0))
        leg_parent = f"HipJoint{s}"
    out[f"UpLeg{s}"] = (leg_parent, (sx * 0.1, 0.95, 0))
    out[f"Leg{s}"] = (f"UpLeg{s}", (sx * 0.1, 0.5, 0.01))
    out[f"Foot{s}"] = (f"Leg{s}", (sx * 0.1, 0.08, 0))
    out[f"Toe{s}"] = (f"Foot{s}", (sx * 0.1, 0.02, 0.12))
    return out


def make_skeleton(names: dict[str, str], clavicle=True, hip_offset=False, extra=None) -> Skeleton:
    """A humanoid skeleton whose generic keys are renamed by `names` (keys not in `names`
    keep a neutral name); `extra` adds joints {name: (parent key or name, position)}."""
    spec = dict(_BODY)
    spec.update(_side("L", 1.0, clavicle, hip_offset))
    spec.update(_side("R", -1.0, clavicle, hip_offset))
    spec.update(extra or {})
    keys = list(spec)
    index = {k: i for i, k in enumerate(keys)}
    world = np.array([spec[k][1] for k in keys], dtype=float)
    parents = np.array([index[spec[k][0]] if spec[k][0] else -1 for k in keys])
    local = world - np.where(parents[:, None] >= 0, world[np.maximum(parents, 0)], 0.0)
    n = len(keys)
    return Skeleton(
        names=[names.get(k, f"x{i:02d}") for i, k in enumerate(keys)],
        parents=parents,
        rest_translations=local,
        rest_rotations=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
        rest_scales=np.ones((n, 3)),
    )


def _sided(pattern: dict[str, str]) -> dict[str, str]:
    """Expand {'Upper': 'mixamorig:{side}Arm'} with side words per convention."""
    out = {}
    for key, template in pattern.items():
        if "{" not in template:
            out[key] = template
            continue
        for s, words in (("L", ("Left", "L", "l", "L")), ("R", ("Right", "R", "r", "R"))):
            out[f"{key}{s}"] = template.format(side=words[0], s=words[1], lo=words[2], dot=words[3])
    return out


CONVENTIONS = {
    "mixamo": _sided(
        {
            "Hips": "mixamorig:Hips",
            "Spine": "mixamorig:Spine",
            "Chest": "mixamorig:Spine1",
            "Neck": "mixamorig:Neck",
            "Head": "mixamorig:Head",
            "Clav": "mixamorig:{side}Shoulder",
            "Upper": "mixamorig:{side}Arm",
            "Lower": "mixamorig:{side}ForeArm",
            "Hand": "mixamorig:{side}Hand",
            "Finger": "mixamorig:{side}HandIndex1",
            "FingerTip": "mixamorig:{side}HandIndex2",
            "UpLeg": "mixamorig:{side}UpLeg",
            "Leg": "mixamorig:{side}Leg",
            "Foot": "mixamorig:{side}Foot",
            "Toe": "mixamorig:{side}ToeBase",
        }
    ),
    "mixamo_no_prefix": _sided(
        {
            "Hips": "Hips",
            "Spine": "Spine",
            "Chest": "Spine2",
            "Neck": "Neck",
            "Head": "Head",
            "Clav": "{side}Shoulder",
            "Upper": "{side}Arm",
            "Lower": "{side}ForeArm",
            "Hand": "{side}Hand",
            "UpLeg": "{side}UpLeg",
            "Leg": "{side}Leg",
            "Foot": "{side}Foot",
            "Toe": "{side}ToeBase",
        }
    ),
    "unity_vrm": _sided(
        {
            "Hips": "Hips",
            "Spine": "Spine",
            "Chest": "Chest",
            "Neck": "Neck",
            "Head": "Head",
            "Clav": "{side}Shoulder",
            "Upper": "{side}UpperArm",
            "Lower": "{side}LowerArm",
            "Hand": "{side}Hand",
            "UpLeg": "{side}UpperLeg",
            "Leg": "{side}LowerLeg",
            "Foot": "{side}Foot",
            "Toe": "{side}Toes",
        }
    ),
    "blender": _sided(
        {
            "Hips": "hips",
            "Spine": "spine",
            "Chest": "chest",
            "Neck": "neck",
            "Head": "head",
            "Clav": "shoulder.{dot}",
            "Upper": "upper_arm.{dot}",
            "Lower": "forearm.{dot}",
            "Hand": "hand.{dot}",
            "UpLeg": "thigh.{dot}",
            "Leg": "shin.{dot}",
            "Foot": "foot.{dot}",
            "Toe": "toe.{dot}",
        }
    ),
    "blender_lower": _sided(
        {
            "Hips": "hips",
            "Spine": "spine",
            "Chest": "chest",
            "Neck": "neck",
            "Head": "head",
            "Upper": "upperarm.{lo}",
            "Lower": "lowerarm.{lo}",
            "Hand": "hand.{lo}",
            "UpLeg": "upperleg.{lo}",
            "Leg": "lowerleg.{lo}",
            "Foot": "foot.{lo}",
        }
    ),
    "biped": _sided(
        {
            "Hips": "Bip01 Pelvis",
            "Spine": "Bip01 Spine",
            "Chest": "Bip01 Spine1",
            "Neck": "Bip01 Neck",
            "Head": "Bip01 Head",
            "Clav": "Bip01 {s} Clavicle",
            "Upper": "Bip01 {s} UpperArm",
            "Lower": "Bip01 {s} Forearm",
            "Hand": "Bip01 {s} Hand",
            "UpLeg": "Bip01 {s} Thigh",
            "Leg": "Bip01 {s} Calf",
            "Foot": "Bip01 {s} Foot",
            "Toe": "Bip01 {s} Toe0",
        }
    ),
    "numbered": _sided(
        {
            "Hips": "torso_joint_1",
            "Spine": "torso_joint_2",
            "Chest": "torso_joint_3",
            "Neck": "neck_joint_1",
            "Head": "neck_joint_2",
            "Upper": "arm_joint_{s}_1",
            "Lower": "arm_joint_{s}_2",
            "Hand": "arm_joint_{s}_3",
            "UpLeg": "leg_joint_{s}_1",
            "Leg": "leg_joint_{s}_2",
            "Foot": "leg_joint_{s}_3",
            "Toe": "leg_joint_{s}_5",
        }
    ),
}


def _expected(names: dict[str, str], hips="Hips") -> dict[str, list[str]]:
    return {
        "left_arm": [names[k] for k in ("UpperL", "LowerL", "HandL")],
        "right_arm": [names[k] for k in ("UpperR", "LowerR", "HandR")],
        "left_leg": [names[k] for k in ("UpLegL", "LegL", "FootL")],
        "right_leg": [names[k] for k in ("UpLegR", "LegR", "FootR")],
        "head": [names["Head"]],
        "torso": [names[k] for k in (hips, "Spine", "Chest", "Neck", "Head")],
    }


@pytest.mark.parametrize("convention", sorted(CONVENTIONS))
def test_names_of_each_convention(convention):
    names = CONVENTIONS[convention]
    sk = make_skeleton(names, clavicle=convention not in ("numbered", "blender_lower"))
    mapping = detect_mapping(sk)
    assert mapping.method == "names"
    assert mapping.names(sk) == _expected(names)


def test_cmu_clavicle_and_hip_offset_are_left_out():
    # MotionBuilder/CMU: LeftShoulder is the clavicle, LHipJoint a pelvis offset bone
    names = _sided(
        {
            "Hips": "Hips",
            "Spine": "LowerBack",
            "Chest": "Spine1",
            "Neck": "Neck",
            "Head": "Head",
            "Clav": "{side}Shoulder",
            "Upper": "{side}Arm",
            "Lower": "{side}ForeArm",
            "Hand": "{side}Hand",
            "HipJoint": "{s}HipJoint",
            "UpLeg": "{side}UpLeg",
            "Leg": "{side}Leg",
            "Foot": "{side}Foot",
            "Toe": "{side}ToeBase",
        }
    )
    sk = make_skeleton(names, hip_offset=True)
    got = detect_mapping(sk).names(sk)
    assert got["left_arm"] == ["LeftArm", "LeftForeArm", "LeftHand"]
    assert got["left_leg"] == ["LeftUpLeg", "LeftLeg", "LeftFoot"]


def test_sides_follow_position_not_labels():
    # a file whose .L bones sit at -x (Bob.md5mesh does this): the drawing's left arm must
    # drive the arm seen on the screen's right, so position wins
    names = CONVENTIONS["blender"]
    swapped = {
        k: (v.replace(".L", ".tmp").replace(".R", ".L").replace(".tmp", ".R"))
        for k, v in names.items()
    }
    sk = make_skeleton(swapped)
    got = detect_mapping(sk).names(sk)
    assert got["left_arm"] == ["upper_arm.R", "forearm.R", "hand.R"]
    assert got["right_leg"] == ["thigh.L", "shin.L", "foot.L"]


def test_hierarchy_shape_without_names_skips_helpers():
    helpers = {
        "ik_hand_target.L": ("Hips", (0.7, 1.45, 0.3)),
        "pole_knee.L": ("Hips", (0.1, 0.5, 0.6)),
        "pole_knee_tip.L": ("pole_knee.L", (0.1, 0.5, 0.9)),
        "weapon_socket": ("HandR", (-0.72, 1.4, 0.0)),
        "sword": ("weapon_socket", (-0.72, 1.0, 0.0)),
        "sword_tip": ("sword", (-0.72, 0.2, 0.0)),
    }
    sk = make_skeleton({name: name for name in helpers}, extra=helpers)
    mapping = detect_mapping(sk)
    assert mapping.method == "hierarchy"
    pos = sk.rest_world_positions()
    arm, leg = list(mapping.left_arm), list(mapping.left_leg)
    np.testing.assert_allclose(pos[arm], [[0.18, 1.45, 0], [0.45, 1.45, 0], [0.70, 1.45, 0]])
    np.testing.assert_allclose(pos[leg], [[0.1, 0.95, 0], [0.1, 0.5, 0.01], [0.1, 0.08, 0]])
    np.testing.assert_allclose(pos[list(mapping.right_arm)][0], [-0.18, 1.45, 0])
    np.testing.assert_allclose(pos[list(mapping.torso)][[0, -1]], [[0, 1.0, 0], [0, 1.6, 0]])
    assert not any(sk.names[j] in helpers for chain in mapping.chains().values() for j in chain)


def test_quadruped_named_like_a_humanoid_is_refused():
    names = CONVENTIONS["unity_vrm"]
    sk = make_skeleton(names)
    # tip the whole body forward 90 degrees: spine horizontal, "arms" become front legs
    pos = sk.rest_world_positions()
    tipped = pos @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=float).T
    local = tipped - np.where(sk.parents[:, None] >= 0, tipped[np.maximum(sk.parents, 0)], 0.0)
    quad = Skeleton(sk.names, sk.parents, local, sk.rest_rotations, sk.rest_scales)
    with pytest.raises(NotHumanoidError, match="quadruped"):
        detect_mapping(quad)
    # and the mapped chains' own check says why: the spine is not upright
    with pytest.raises(NotHumanoidError, match="not upright"):
        check_humanoid(detect_mapping(sk), tipped)


def test_too_few_chains_names_the_count():
    sk = Skeleton(
        names=[f"j{i}" for i in range(6)],
        parents=[-1, 0, 1, 2, 3, 4],
        rest_translations=np.tile([0.0, 0.2, 0.0], (6, 1)),
        rest_rotations=np.tile([0.0, 0.0, 0.0, 1.0], (6, 1)),
        rest_scales=np.ones((6, 3)),
    )
    with pytest.raises(NotHumanoidError, match="found only 1 chain"):
        detect_mapping(sk)


def test_one_leg_is_refused_with_the_leg_count():
    sk = make_skeleton({})
    keep = [i for i, n in enumerate(sk.names)]
    pos = sk.rest_world_positions()
    # drop the right leg (all joints at x < 0 and below the hips)
    drop = {i for i in keep if pos[i, 0] < 0 and pos[i, 1] < 1.0}
    kept = [i for i in keep if i not in drop]
    remap = {old: new for new, old in enumerate(kept)}
    parents = [remap[int(sk.parents[i])] if sk.parents[i] >= 0 else -1 for i in kept]
    one_leg = Skeleton(
        [sk.names[i] for i in kept],
        parents,
        sk.rest_translations[kept],
        sk.rest_rotations[kept],
        sk.rest_scales[kept],
    )
    with pytest.raises(NotHumanoidError, match="found 1 leg chain"):
        detect_mapping(one_leg)


def test_overrides_replace_roles_and_check_order():
    names = CONVENTIONS["unity_vrm"]
    sk = make_skeleton(names)
    base = detect_mapping(sk)
    got = apply_overrides(
        base, sk, {"left_arm": ["LeftShoulder", "LeftUpperArm", "LeftHand"], "head": "Neck"}
    )
    assert got.names(sk)["left_arm"] == ["LeftShoulder", "LeftUpperArm", "LeftHand"]
    assert got.names(sk)["head"] == ["Neck"]
    assert got.right_leg == base.right_leg and got.method == "override"
    with pytest.raises(NotHumanoidError, match="does not have"):
        apply_overrides(base, sk, {"left_arm": ["LeftUpperArm", "Nope"]})
    with pytest.raises(NotHumanoidError, match="does not hang below"):
        apply_overrides(base, sk, {"left_leg": ["LeftFoot", "LeftUpperLeg"]})
    with pytest.raises(NotHumanoidError, match="not a role"):
        apply_overrides(base, sk, {"tail": ["Hips", "Spine"]})
    with pytest.raises(NotHumanoidError, match="has no"):
        apply_overrides(None, sk, {"torso": ["Hips", "Head"]})


def test_full_override_without_detection():
    sk = make_skeleton({})
    nm = sk.names
    pos = sk.rest_world_positions()
    full = {
        "torso": [nm[0], nm[4]],
        "left_arm": [nm[i] for i in np.flatnonzero((pos[:, 0] > 0.1) & (pos[:, 1] > 1.4))[:3]],
        "right_arm": [nm[i] for i in np.flatnonzero((pos[:, 0] < -0.1) & (pos[:, 1] > 1.4))[:3]],
        "left_leg": [nm[i] for i in np.flatnonzero((pos[:, 0] > 0.05) & (pos[:, 1] < 1.0))[:3]],
        "right_leg": [nm[i] for i in np.flatnonzero((pos[:, 0] < -0.05) & (pos[:, 1] < 1.0))[:3]],
        "head": [nm[4]],
    }
    got = apply_overrides(None, sk, full)
    assert isinstance(got, Mapping) and set(got.chains()) == set(ROLES)


@pytest.mark.parametrize(
    ("name", "side", "base", "number"),
    [
        ("mixamorig:LeftUpLeg", "left", "upleg", None),
        ("mixamorig1:RightForeArm", "right", "forearm", None),
        ("LeftArm", "left", "arm", None),
        ("upper_arm.L", "left", "upperarm", None),
        ("upperarm.r", "right", "upperarm", None),
        ("Bip01 L Thigh", "left", "thigh", None),
        ("J_Bip_R_LowerLeg", "right", "lowerleg", None),
        ("arm_joint_L_1", "left", "arm", 1),
        ("LHipJoint", "left", "hip", None),
        ("DEF-shin.R", "right", "shin", None),
        ("Spine1", None, "spine", 1),
        ("LowerBack", None, "lowerback", None),
    ],
)
def test_parse_name(name, side, base, number):
    got = parse_name(name)
    assert (got.side, got.base, got.number) == (side, base, number)
