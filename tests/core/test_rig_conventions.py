"""Every common naming convention, on a small synthetic skeleton each; IK helpers that
deform nothing, twist segments, leaf-bone tips, facing, and the bind pose from inverse binds."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.mapping import complete_limbs, detect_mapping
from stickanimator.core.rig_facing import face_viewer, facing_of
from stickanimator.core.skeleton import Avatar, Skeleton, SkinnedMesh, turned_about_y
from stickanimator.core.skinning import skin
from tests.core.test_avatar_mapping import _sided, make_skeleton


def _names(pattern: dict[str, str]) -> dict[str, str]:
    return _sided(pattern)


CONVENTIONS = {
    "mixamo_namespace_and_suffixes": _names(
        {
            "Hips": "mixamorig1:Hips_01",
            "Spine": "mixamorig1:Spine_02",
            "Chest": "mixamorig1:Spine1_03",
            "Neck": "mixamorig1:Neck_04",
            "Head": "mixamorig1:Head_05",
            "Clav": "mixamorig1:{side}Shoulder_06",
            "Upper": "mixamorig1:{side}Arm_07",
            "Lower": "mixamorig1:{side}ForeArm_08",
            "Hand": "mixamorig1:{side}Hand_09",
            "Finger": "mixamorig1:{side}HandIndex1_010",
            "FingerTip": "mixamorig1:{side}HandIndex4_end_011",
            "UpLeg": "mixamorig1:{side}UpLeg_012",
            "Leg": "mixamorig1:{side}Leg_013",
            "Foot": "mixamorig1:{side}Foot_014",
            "Toe": "mixamorig1:{side}Toe_End_015",
        }
    ),
    "unreal": _names(
        {
            "Hips": "pelvis",
            "Spine": "spine_01",
            "Chest": "spine_03",
            "Neck": "neck_01",
            "Head": "head",
            "Clav": "clavicle_{lo}",
            "Upper": "upperarm_{lo}",
            "Lower": "lowerarm_{lo}",
            "Hand": "hand_{lo}",
            "Finger": "index_01_{lo}",
            "UpLeg": "thigh_{lo}",
            "Leg": "calf_{lo}",
            "Foot": "foot_{lo}",
            "Toe": "ball_{lo}",
        }
    ),
    "rigify_metarig": _names(
        {
            "Hips": "spine",
            "Spine": "spine.001",
            "Chest": "spine.003",
            "Neck": "spine.004",
            "Head": "spine.006",
            "Clav": "shoulder.{dot}",
            "Upper": "upper_arm.{dot}",
            "Lower": "forearm.{dot}",
            "Hand": "hand.{dot}",
            "Finger": "f_index.01.{dot}",
            "UpLeg": "thigh.{dot}",
            "Leg": "shin.{dot}",
            "Foot": "foot.{dot}",
            "Toe": "toe.{dot}",
        }
    ),
    "biped": _names(
        {
            "Hips": "Bip01 Pelvis",
            "Spine": "Bip01 Spine",
            "Chest": "Bip01 Spine2",
            "Neck": "Bip01 Neck",
            "Head": "Bip01 Head",
            "Clav": "Bip01 {s} Clavicle",
            "Upper": "Bip01 {s} UpperArm",
            "Lower": "Bip01 {s} Forearm",
            "Hand": "Bip01 {s} Hand",
            "Finger": "Bip01 {s} Finger0",
            "UpLeg": "Bip01 {s} Thigh",
            "Leg": "Bip01 {s} Calf",
            "Foot": "Bip01 {s} Foot",
            "Toe": "Bip01 {s} Toe0",
        }
    ),
    "makehuman": _names(
        {
            "Hips": "root",
            "Spine": "spine05",
            "Chest": "spine02",
            "Neck": "neck01",
            "Head": "head",
            "Clav": "clavicle.{dot}",
            "Upper": "upperarm01.{dot}",
            "Lower": "lowerarm01.{dot}",
            "Hand": "wrist.{dot}",
            "Finger": "finger2-1.{dot}",
            "UpLeg": "upperleg01.{dot}",
            "Leg": "lowerleg01.{dot}",
            "Foot": "foot.{dot}",
            "Toe": "toe1-1.{dot}",
        }
    ),
    "daz": _names(
        {
            "Hips": "hip",
            "Spine": "abdomen",
            "Chest": "chest",
            "Neck": "neck",
            "Head": "head",
            "Clav": "{lo}Collar",
            "Upper": "{lo}Shldr",
            "Lower": "{lo}ForeArm",
            "Hand": "{lo}Hand",
            "Finger": "{lo}Index1",
            "UpLeg": "{lo}Thigh",
            "Leg": "{lo}Shin",
            "Foot": "{lo}Foot",
            "Toe": "{lo}Toe",
        }
    ),
    "spaced_words": _names(
        {
            "Hips": "Hips",
            "Spine": "Spine",
            "Chest": "Chest",
            "Neck": "Neck",
            "Head": "Head",
            "Clav": "{side} shoulder",
            "Upper": "{side} arm",
            "Lower": "{side} elbow",
            "Hand": "{side} wrist",
            "Finger": "IndexFinger1_{s}",
            "FingerTip": "IndexFinger3_{s}_End",
            "UpLeg": "{side} leg",
            "Leg": "{side} knee",
            "Foot": "{side} ankle",
            "Toe": "{side} toe",
        }
    ),
    "cmu_motionbuilder": _names(
        {
            "Hips": "Hips",
            "Spine": "LowerBack",
            "Chest": "Spine1",
            "Neck": "Neck1",
            "Head": "Head",
            "Clav": "{side}Shoulder",
            "Upper": "{side}Arm",
            "Lower": "{side}ForeArm",
            "Hand": "{side}Hand",
            "Finger": "{s}Fingers",
            "UpLeg": "{side}UpLeg",
            "Leg": "{side}Leg",
            "Foot": "{side}Foot",
            "Toe": "{side}ToeBase",
        }
    ),
}


def _expected(names: dict[str, str]) -> dict[str, list[str]]:
    return {
        "torso": [names[k] for k in ("Hips", "Spine", "Chest", "Neck", "Head")],
        "left_arm": [names[k] for k in ("UpperL", "LowerL", "HandL")],
        "right_arm": [names[k] for k in ("UpperR", "LowerR", "HandR")],
        "left_leg": [names[k] for k in ("UpLegL", "LegL", "FootL")],
        "right_leg": [names[k] for k in ("UpLegR", "LegR", "FootR")],
        "head": [names["Head"]],
    }


@pytest.mark.parametrize("convention", sorted(CONVENTIONS))
def test_each_convention_maps_by_names(convention):
    names = CONVENTIONS[convention]
    sk = make_skeleton(names)
    mapping = detect_mapping(sk)
    assert mapping.method == "names"
    assert mapping.names(sk) == _expected(names)
    assert all(0 < mapping.confidence[r] <= 1 and mapping.reasons[r] for r in mapping.chains())


def _twisted_rigify() -> tuple[Skeleton, dict[str, str]]:
    names = _names(
        {
            "Hips": "DEF-spine",
            "Spine": "DEF-spine.001",
            "Chest": "DEF-spine.003",
            "Neck": "DEF-spine.004",
            "Head": "DEF-spine.006",
            "Clav": "DEF-shoulder.{dot}",
            "Upper": "DEF-upper_arm.{dot}",
            "Lower": "DEF-forearm.{dot}",
            "Hand": "DEF-hand.{dot}",
            "UpLeg": "DEF-thigh.{dot}",
            "Leg": "DEF-shin.{dot}",
            "Foot": "DEF-foot.{dot}",
            "Toe": "DEF-toe.{dot}",
        }
    )
    return names


def test_rigify_def_bones_with_twist_segments_join_their_chain():
    names = _twisted_rigify()
    base = make_skeleton(names)
    pos = base.rest_world_positions()
    # insert a twist segment half way along each upper arm and thigh: DEF-upper_arm.L.001
    spec_names = list(base.names)
    parents = list(base.parents)
    world = list(pos)
    for s in ("L", "R"):
        for upper, lower in (("upper_arm", "forearm"), ("thigh", "shin")):
            a = spec_names.index(f"DEF-{upper}.{s}")
            b = spec_names.index(f"DEF-{lower}.{s}")
            spec_names.append(f"DEF-{upper}.{s}.001")
            parents.append(a)
            world.append((pos[a] + pos[b]) / 2)
            parents[b] = len(spec_names) - 1
    sk = _skeleton_from_world(spec_names, parents, np.array(world))
    mapping = detect_mapping(sk)
    got = mapping.names(sk)
    assert got["left_arm"] == [
        "DEF-upper_arm.L",
        "DEF-upper_arm.L.001",
        "DEF-forearm.L",
        "DEF-hand.L",
    ]
    assert got["right_leg"] == ["DEF-thigh.R", "DEF-thigh.R.001", "DEF-shin.R", "DEF-foot.R"]
    assert got["torso"][0] == "DEF-spine" and got["head"] == ["DEF-spine.006"]


def _skeleton_from_world(names, parents, world) -> Skeleton:
    """A skeleton from world positions with parents in any order (re-sorted parents first)."""
    order: list[int] = []
    kids = {i: [c for c, p in enumerate(parents) if p == i] for i in range(len(names))}

    def visit(i):
        order.append(i)
        for c in kids[i]:
            visit(c)

    for i, p in enumerate(parents):
        if p < 0:
            visit(i)
    new = {old: k for k, old in enumerate(order)}
    par = np.array([new[parents[o]] if parents[o] >= 0 else -1 for o in order])
    w = np.asarray(world, dtype=float)[order]
    local = w - np.where(par[:, None] >= 0, w[np.maximum(par, 0)], 0.0)
    n = len(order)
    return Skeleton(
        [names[o] for o in order],
        par,
        local,
        np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
        np.ones((n, 3)),
    )


def _avatar(sk: Skeleton, deforming: set[str] | None = None, leaf_vertices=None) -> Avatar:
    """An avatar whose mesh puts a few vertices on every joint in `deforming` (default all),
    plus `leaf_vertices` {joint name: (N, 3) points} bound to that joint."""
    pos = sk.rest_world_positions()
    pts, joints = [], []
    for j, name in enumerate(sk.names):
        if deforming is None or name in deforming:
            for off in ((0.01, 0, 0), (-0.01, 0, 0), (0, 0.01, 0), (0, 0, 0.01)):
                pts.append(pos[j] + off)
                joints.append(j)
    for name, extra in (leaf_vertices or {}).items():
        for p in extra:
            pts.append(p)
            joints.append(sk.index(name))
    world = sk.rest_world_matrices()
    mesh = SkinnedMesh(
        positions=np.array(pts),
        normals=np.tile([0.0, 0.0, 1.0], (len(pts), 1)),
        indices=np.zeros((0, 3)),
        joints=np.array(joints)[:, None],
        weights=np.ones((len(pts), 1)),
        inverse_bind=np.linalg.inv(world),
    )
    return Avatar("synthetic", "synthetic", sk, [mesh])


def test_ik_controls_and_fk_copies_that_deform_nothing_are_never_limbs():
    names = CONVENTIONS["unreal"]
    helpers = {
        "thigh_ik_l": ("Hips", (0.1, 0.95, 0)),
        "calf_ik_l": ("thigh_ik_l", (0.1, 0.5, 0.3)),
        "foot_ik_l": ("calf_ik_l", (0.1, 0.08, 0.3)),
        "upperarm_fk_l": ("Chest", (0.18, 1.45, 0)),
        "lowerarm_fk_l": ("upperarm_fk_l", (0.45, 1.45, 0)),
        "hand_fk_l": ("lowerarm_fk_l", (0.7, 1.45, 0)),
        "ik_foot_root": ("Hips", (0, 0, 0)),
        "ik_foot_l": ("ik_foot_root", (0.1, 0.08, 0)),
        "leg_pole_l": ("Hips", (0.1, 0.5, 0.6)),
    }
    sk = make_skeleton({**names, **{k: k for k in helpers}}, extra=helpers)
    avatar = _avatar(sk, deforming={v for k, v in names.items() if k in names})
    mapping = detect_mapping(avatar)
    got = mapping.names(sk)
    assert got["left_leg"] == ["thigh_l", "calf_l", "foot_l"]
    assert got["left_arm"] == ["upperarm_l", "lowerarm_l", "hand_l"]
    used = {j for chain in mapping.chains().values() for j in chain}
    assert not used & {sk.index(k) for k in helpers}


def test_hand_less_and_one_bone_limbs_take_their_end_from_the_vertices():
    names = _names(
        {
            "Hips": "hip",
            "Spine": "waist",
            "Chest": "chest",
            "Neck": "neck",
            "Head": "head",
            "Upper": "{lo}-arm",
            "Lower": "{lo}-forearm",
            "UpLeg": "{lo}-thigh",
            "Leg": "{lo}-leg",
            "Foot": "{lo}-foot",
        }
    )
    full = make_skeleton(names, clavicle=False)
    keep = [
        i
        for i, n in enumerate(full.names)
        if not n.startswith("x") and "Hand" not in n and "hand" not in n
    ]
    pos = full.rest_world_positions()
    par = [keep.index(int(full.parents[i])) if full.parents[i] in keep else -1 for i in keep]
    sk = _skeleton_from_world([full.names[i] for i in keep], par, pos[keep])
    # the forearm's vertices reach out to where a hand would be (x = +-0.7)
    leaf = {
        f"{s}-forearm": np.array(
            [[sx * x, 1.45 + dy, 0.0] for x in (0.5, 0.6, 0.7) for dy in (-0.02, 0.02)]
        )
        for s, sx in (("l", 1.0), ("r", -1.0))
    }
    avatar = _avatar(sk, leaf_vertices=leaf)
    mapping = detect_mapping(avatar)
    assert mapping.names(sk)["left_arm"] == ["l-arm", "l-forearm"]
    completed, full_mapping = complete_limbs(avatar, mapping)
    arm = full_mapping.names(completed.skeleton)["left_arm"]
    assert arm == ["l-arm", "l-forearm", "l-forearm_tip"]
    tip = completed.skeleton.rest_world_positions()[completed.skeleton.index("l-forearm_tip")]
    np.testing.assert_allclose(tip, [0.7, 1.45, 0.0], atol=0.02)
    # the rest mesh is unchanged by the added joint
    world = completed.skeleton.rest_world_matrices()
    np.testing.assert_allclose(
        skin(completed.meshes[0], world)[0], avatar.meshes[0].positions, atol=1e-9
    )


def test_vrm_maps_of_both_versions_win_over_names():
    names = CONVENTIONS["unreal"]
    sk = make_skeleton(names)
    vrm = {
        "hips": "pelvis",
        "head": "head",
        "leftUpperArm": "upperarm_l",
        "leftLowerArm": "lowerarm_l",
        "leftHand": "hand_l",
        "rightUpperArm": "upperarm_r",
        "rightLowerArm": "lowerarm_r",
        "rightHand": "hand_r",
        "leftUpperLeg": "thigh_l",
        "leftLowerLeg": "calf_l",
        "leftFoot": "foot_l",
        "rightUpperLeg": "thigh_r",
        "rightLowerLeg": "calf_r",
        "rightFoot": "foot_r",
    }
    avatar = Avatar("v", "v", sk, [], {k: sk.index(v) for k, v in vrm.items()})
    mapping = detect_mapping(avatar)
    assert mapping.method == "vrm" and mapping.confidence["left_arm"] == 1.0
    assert mapping.names(sk)["left_leg"] == ["thigh_l", "calf_l", "foot_l"]


@pytest.mark.parametrize("degrees", [180.0, 90.0, -90.0, 30.0])
@pytest.mark.parametrize("named", [True, False])
def test_a_rig_facing_any_way_is_turned_to_face_the_viewer(degrees, named):
    names = CONVENTIONS["unreal"] if named else {}
    sk = make_skeleton(names)
    avatar = turned_about_y(_avatar(sk), degrees)
    off = (facing_of(avatar).degrees - degrees + 180.0) % 360.0 - 180.0
    assert off == pytest.approx(0.0, abs=1e-6)
    turned = face_viewer(avatar)
    np.testing.assert_allclose(
        turned.skeleton.rest_world_positions(), sk.rest_world_positions(), atol=1e-9
    )
    mapping = detect_mapping(turned)
    pos = turned.skeleton.rest_world_positions()
    assert pos[list(mapping.left_arm), 0].mean() > 0.1  # the rig's own left, seen on the right
    if named:
        assert mapping.names(turned.skeleton)["left_arm"][0] == "upperarm_l"


def test_a_foot_hanging_off_the_root_is_the_legs_end_and_follows_the_leg():
    from stickanimator.core.retarget import Retargeter
    from tests.io.avatar_poses import POSES

    names = CONVENTIONS["unreal"]
    base = make_skeleton(names)
    pos = base.rest_world_positions()
    parents = list(base.parents)
    for s in ("l", "r"):
        parents[base.index(f"foot_{s}")] = base.index("pelvis")  # IK style: foot under the root
    sk = _skeleton_from_world(base.names, parents, pos)
    avatar = _avatar(sk)
    mapping = detect_mapping(avatar)
    assert mapping.names(sk)["left_leg"] == ["thigh_l", "calf_l", "foot_l"]
    done, full = complete_limbs(avatar, mapping)
    dsk = done.skeleton
    assert dsk.names[dsk.parents[dsk.index("foot_l")]] == "calf_l"
    assert dsk.names[dsk.parents[dsk.index("ball_l")]] == "foot_l"  # the toe comes along
    np.testing.assert_allclose(
        skin(done.meshes[0], dsk.rest_world_matrices())[0], avatar.meshes[0].positions, atol=1e-9
    )
    # posed, the foot stays at the shin's end
    motion = Retargeter(done, full).solve(POSES["side_kick"][None], root_motion=False)
    p = motion.world_positions[0]
    calf, foot = dsk.index("calf_l"), dsk.index("foot_l")
    rest = dsk.rest_world_positions()
    assert np.linalg.norm(p[foot] - p[calf]) == pytest.approx(
        np.linalg.norm(rest[foot] - rest[calf])
    )
    assert not np.allclose(p[foot], rest[foot], atol=1e-3)


def test_one_bone_limbs_without_names_map_by_shape_with_ends_from_the_vertices():
    from stickanimator.core.mapping import find_humanoid

    world = {
        "a": (-1, (0, 1.0, 0)),  # hips
        "b": (0, (0, 1.05, 0)),
        "c": (1, (0, 1.45, 0)),  # chest
        "d": (2, (0, 1.5, 0)),  # neck
        "e": (3, (0, 1.58, 0)),  # head (leaf)
        "f": (2, (0.18, 1.45, 0)),  # one-bone arms
        "g": (2, (-0.18, 1.45, 0)),
        "h": (0, (0.1, 0.95, 0)),  # one-bone legs
        "i": (0, (-0.1, 0.95, 0)),
        "s1": (5, (0.5, 1.45, 0.1)),  # sockets that deform nothing
        "s2": (6, (-0.5, 1.45, 0.1)),
    }
    keys = list(world)
    sk = _skeleton_from_world(keys, [p for p, _ in world.values()], [w for _, w in world.values()])
    line = np.linspace(0.1, 1.0, 8)[:, None]
    leaf = {
        "f": np.array([0.18, 1.45, 0]) + line * np.array([0.5, -0.1, 0]),
        "g": np.array([-0.18, 1.45, 0]) + line * np.array([-0.5, -0.1, 0]),
        "h": np.array([0.1, 0.95, 0]) + line * np.array([0.02, -0.9, 0]),
        "i": np.array([-0.1, 0.95, 0]) + line * np.array([-0.02, -0.9, 0]),
        "e": np.array([0, 1.58, 0]) + line * np.array([0, 0.22, 0]),
    }
    avatar = _avatar(sk, deforming=set("abcdefghi"), leaf_vertices=leaf)
    with pytest.raises(Exception, match="found only"):
        detect_mapping(avatar)
    done, mapping = find_humanoid(avatar)
    got = mapping.names(done.skeleton)
    assert got["left_arm"] == ["f", "f_tip"] and got["right_leg"] == ["i", "i_tip"]
    assert got["head"] == ["e"] and got["torso"][0] == "a"
    tip = done.skeleton.rest_world_positions()[done.skeleton.index("h_tip")]
    np.testing.assert_allclose(tip, [0.12, 0.05, 0.0], atol=0.02)
