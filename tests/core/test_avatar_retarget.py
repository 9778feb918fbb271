"""What you draw is what you see: retargeting onto the default avatar and every humanoid in
../shared/assets, plus the retarget math checked against scipy one pair at a time."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stickanimator.core.retarget import (
    HEAD_PITCH_LIMIT_DEG,
    HEAD_YAW_LIMIT_DEG,
    Retargeter,
    keep_hemisphere,
    retarget,
    smallest_rotation_quats,
)
from stickanimator.core.skinning import skin
from stickanimator.io.avatar import default_avatar, load_humanoid
from tests.conftest import asset
from tests.io.avatar_poses import POSES, angle_deg, figure, pose_errors, random_poses

AVATARS = {
    "default": None,
    "rigged_figure_a_pose": ("gltf", "rigged_figure.glb"),
    "kaykit_t_pose": ("gltf", "kaykit_mannequin", "manny_med_mod.gltf"),
    "bob_md5": ("md5", "bob", "Bob.md5mesh"),
    "vrm_mapping_only": ("vrm", "VRMC_materials_mtoon_UV_Animation_Test.vrm"),
    "vrm0_cryptovoxels_minus_z": ("vrm", "cryptovoxels.vrm"),
    "rigify_metarig_plus_x": ("gltf", "orangejuice_male_base_mesh.glb"),
    "unreal_names_mannequiny": ("gltf", "gdquest_mannequiny.glb"),
    "ik_controls_robot": ("gltf", "godot_platformer_robot.glb"),
    "unnamed_z_up_cesium": ("gltf", "cesium_man_2017_unnamed.glb"),
    "mixamo_node_pose_not_bind": ("gltf", "sketchfab_mixamo_male_basemesh.glb"),
}
_CACHE: dict = {}


@pytest.fixture(params=sorted(AVATARS))
def humanoid(request):
    key = request.param
    parts = AVATARS[key]
    if key not in _CACHE:
        source = default_avatar() if parts is None else asset(*parts)
        _CACHE[key] = load_humanoid(source)
    return _CACHE[key]


ALL_POSES = list(POSES.values()) + random_poses(40, seed=3)


def test_what_you_draw_is_what_you_see(humanoid):
    avatar, mapping = humanoid
    stick = np.stack(ALL_POSES)
    motion = Retargeter(avatar, mapping).solve(stick, np.zeros((len(stick), 2)), root_motion=False)
    rest = avatar.skeleton.rest_world_positions()
    front, bones = [], []
    for f, pose in enumerate(ALL_POSES):
        a, b = pose_errors(rest, mapping, motion.world_positions[f], pose)
        front += a
        bones += b
    assert len(front) > 7 * len(ALL_POSES) and len(bones) >= 10 * len(ALL_POSES)
    for errors in (np.array(front), np.array(bones)):
        assert np.median(errors) <= 3.0
        assert np.percentile(errors, 95) <= 10.0


@pytest.mark.parametrize("name", sorted(POSES))
def test_each_named_pose_on_the_default_avatar(name):
    avatar, mapping = load_humanoid(default_avatar())
    pose = POSES[name]
    motion = retarget(avatar, mapping, pose[None], None, root_motion=False)
    front, bones = pose_errors(
        avatar.skeleton.rest_world_positions(), mapping, motion.world_positions[0], pose
    )
    # bones follow the drawn chords exactly; root->end can differ by a few degrees where the
    # avatar's upper/lower limb proportions differ from the drawing's (lengths never change)
    assert max(bones) <= 1.0
    assert max(front) <= 10.0


def test_bone_lengths_never_change(humanoid):
    avatar, mapping = humanoid
    sk = avatar.skeleton
    motion = Retargeter(avatar, mapping).solve(np.stack(ALL_POSES), root_motion=True)
    rest = sk.rest_world_positions()
    has_parent = sk.parents >= 0
    rest_len = np.linalg.norm(rest[has_parent] - rest[sk.parents[has_parent]], axis=1)
    posed = motion.world_positions
    posed_len = np.linalg.norm(posed[:, has_parent] - posed[:, sk.parents[has_parent]], axis=2)
    scale = max(rest_len.max(), 1e-12)
    np.testing.assert_allclose(
        posed_len, np.broadcast_to(rest_len, posed_len.shape), rtol=1e-6, atol=1e-6 * scale
    )


def test_skinned_meshes_stay_finite(humanoid):
    avatar, mapping = humanoid
    if not avatar.meshes:
        pytest.skip(f"{avatar.name} has no skinned mesh (mapping only)")
    motion = Retargeter(avatar, mapping).solve(np.stack(list(POSES.values())))
    rest_extent = np.ptp(avatar.skeleton.rest_world_positions(), axis=0).max()
    for f in range(motion.frame_count):
        for mesh in avatar.meshes:
            pos, nrm = skin(mesh, motion.world_matrices[f])
            assert np.isfinite(pos).all() and np.isfinite(nrm).all()
            # nothing flies off: every vertex stays within a few body sizes of the joints
            assert np.abs(pos - motion.world_positions[f].mean(axis=0)).max() < 5 * rest_extent


def test_one_frame_at_a_time_matches_the_batch(humanoid):
    avatar, mapping = humanoid
    stick = np.stack(ALL_POSES[:12])
    eyes = np.random.default_rng(1).uniform(-1, 1, (12, 2))
    rt = Retargeter(avatar, mapping)
    batch = rt.solve(stick, eyes, root_motion=True)
    scale, ref = rt.height_scale(stick), stick[0, 0, 4]
    for f in range(len(stick)):
        one = rt.solve(
            stick[f], eyes[f : f + 1], root_motion=True, reference_pelvis=ref, height_scale=scale
        )
        np.testing.assert_allclose(one.world_matrices[0], batch.world_matrices[f], atol=1e-9)
        q_one, q_batch = one.local_rotations[0], batch.local_rotations[f]
        same = np.abs(np.sum(q_one * q_batch, axis=1))  # equal up to sign
        np.testing.assert_allclose(same, 1.0, atol=1e-9)


def _head_forward(avatar, mapping, motion):
    """World 'forward' of the head per frame: rest forward (+z) carried by the head's turn."""
    rest = Rotation.from_matrix(avatar.skeleton.rest_world_matrices()[mapping.head[0], :3, :3])
    local_forward = rest.inv().apply([0.0, 0.0, 1.0])
    rot = motion.world_matrices[:, mapping.head[0], :3, :3]
    rot = rot / np.linalg.norm(rot, axis=1, keepdims=True)
    return np.einsum("fij,j->fi", rot, local_forward)


def test_head_turns_with_the_eyes(humanoid):
    avatar, mapping = humanoid
    upright = figure(torso_dir=(0, -1, 0))
    eyes = np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1], [0.5, 0.5]], dtype=float)
    motion = Retargeter(avatar, mapping).solve(
        np.repeat(upright[None], len(eyes), axis=0), eyes, root_motion=False
    )
    fwd = _head_forward(avatar, mapping, motion)
    yaw = np.degrees(np.arctan2(fwd[:, 0], fwd[:, 2]))
    pitch = np.degrees(np.arcsin(np.clip(fwd[:, 1], -1, 1)))
    # relative to eyes (0, 0): the torso may lean a little from its rest to the drawn upright
    np.testing.assert_allclose(
        yaw[1:3] - yaw[0], [HEAD_YAW_LIMIT_DEG, -HEAD_YAW_LIMIT_DEG], atol=4.0
    )
    np.testing.assert_allclose(
        pitch[3:5] - pitch[0], [HEAD_PITCH_LIMIT_DEG, -HEAD_PITCH_LIMIT_DEG], atol=4.0
    )
    assert yaw[5] - yaw[0] > 20 and pitch[5] - pitch[0] > 10


def test_root_follows_the_drawn_pelvis_scaled_by_heights(humanoid):
    avatar, mapping = humanoid
    base = figure()
    moved = base + np.array([30.0, -20.0, 10.0])
    rt = Retargeter(avatar, mapping)
    motion = rt.solve(np.stack([base, moved]), root_motion=True)
    scale = rt.avatar_height / float(rt.figure_height(base[None])[0])
    np.testing.assert_allclose(motion.root_translation[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(
        motion.root_translation[1], np.array([30.0, -20.0, 10.0]) * scale, rtol=1e-9
    )
    pelvis = mapping.torso[0]
    np.testing.assert_allclose(
        motion.world_positions[1, pelvis] - motion.world_positions[0, pelvis],
        motion.root_translation[1],
        atol=1e-9,
    )
    still = rt.solve(np.stack([base, moved]), root_motion=False)
    assert np.all(still.root_translation == 0)


def test_quaternions_stay_in_one_hemisphere():
    avatar, mapping = load_humanoid(default_avatar())
    # the left arm swings all the way round over 120 frames
    angles = np.linspace(0, 2 * np.pi, 120)
    frames = [
        figure(
            left_arm=((np.cos(a), np.sin(a), 0.2), (np.cos(a), np.sin(a), 0.2)),
            right_arm=((-np.cos(a), 0.3, np.sin(a)), (-1, 0, 0)),
        )
        for a in angles
    ]
    q = Retargeter(avatar, mapping).solve(np.stack(frames)).local_rotations
    dots = np.sum(q[1:] * q[:-1], axis=2)
    assert dots.min() > 0.0


def test_keep_hemisphere_flips_signs_only():
    rng = np.random.default_rng(0)
    q = Rotation.random(50 * 3, random_state=1).as_quat().reshape(50, 3, 4)
    q[rng.random((50, 3)) < 0.5] *= -1
    fixed = keep_hemisphere(q, np.tile([0, 0, 0, 1.0], (3, 1)))
    np.testing.assert_allclose(np.abs(np.sum(fixed * q, axis=2)), 1.0, atol=1e-12)
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=2) >= 0)
    assert np.all(fixed[0, :, 3] >= 0)


def test_undrawn_part_keeps_its_rest_rotations():
    avatar, mapping = load_humanoid(default_avatar())
    pose = POSES["arms_up"].copy()
    pose[2] = np.nan  # right arm not drawn
    motion = Retargeter(avatar, mapping).solve(pose)
    for j in mapping.right_arm:
        assert abs(
            np.dot(motion.local_rotations[0, j], avatar.skeleton.rest_rotations[j])
        ) == pytest.approx(1.0)
    assert np.isfinite(motion.world_matrices).all()


def test_smallest_rotation_matches_scipy_align_vectors():
    rng = np.random.default_rng(7)
    a = rng.normal(size=(200, 3))
    b = rng.normal(size=(200, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    perp = np.cross(a, [0.0, 0.0, 1.0])
    q = smallest_rotation_quats(a, b, perp / np.linalg.norm(perp, axis=1, keepdims=True))
    ours = Rotation.from_quat(q)
    np.testing.assert_allclose(ours.apply(a), b, atol=1e-12)
    for i in range(0, 200, 10):
        ref, _ = Rotation.align_vectors(b[i : i + 1], a[i : i + 1])
        assert (ours[i] * ref.inv()).magnitude() < 1e-6
        # smallest: the angle is the angle between the vectors (no twist added)
        assert ours[i].magnitude() == pytest.approx(
            np.arccos(np.clip(a[i] @ b[i], -1, 1)), abs=1e-9
        )
    # opposite vectors: a half turn about the fallback axis
    q = smallest_rotation_quats(a[:1], -a[:1], perp[:1] / np.linalg.norm(perp[:1]))
    np.testing.assert_allclose(Rotation.from_quat(q).apply(a[:1]), -a[:1], atol=1e-12)


def test_twist_about_the_bone_stays_as_rest():
    avatar, mapping = load_humanoid(default_avatar())
    rt = Retargeter(avatar, mapping)
    motion = rt.solve(np.stack(ALL_POSES[:10]))
    for bone in rt._bones:
        delta = (
            Rotation.from_quat(motion.local_rotations[:, bone.joint])
            * Rotation.from_quat(avatar.skeleton.rest_rotations[bone.joint]).inv()
        )
        rotvec = delta.as_rotvec()
        # the delta turns about an axis perpendicular to the rest bone: no twist component
        np.testing.assert_allclose(rotvec @ bone.rest_dir, 0.0, atol=1e-9)


def test_angle_measure_can_fail():
    # the measure itself must notice a wrong pose: a mirrored figure gives large errors
    avatar, mapping = load_humanoid(default_avatar())
    pose = POSES["bent_elbows_knees"]
    motion = retarget(avatar, mapping, pose[None], None, root_motion=False)
    mirrored = pose * np.array([-1.0, 1.0, 1.0])
    front, _ = pose_errors(
        avatar.skeleton.rest_world_positions(), mapping, motion.world_positions[0], mirrored
    )
    assert max(front) > 30
    assert angle_deg(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])) == pytest.approx(90)


def test_height_scale_without_legs_uses_the_torsos():
    avatar, mapping = load_humanoid(default_avatar())
    rt = Retargeter(avatar, mapping)
    pose = figure()
    legless = pose.copy()
    legless[3:] = np.nan
    torso_len = np.linalg.norm(np.diff(pose[0], axis=0), axis=1).sum()
    assert rt.height_scale(legless[None]) == pytest.approx(rt.avatar_torso / torso_len)
    assert rt.height_scale(pose[None]) == pytest.approx(
        rt.avatar_height / rt.figure_height(pose[None])[0]
    )
    nothing = np.full((1, 5, 5, 3), np.nan)
    assert rt.height_scale(nothing) == 0.0
    assert np.all(rt.solve(nothing).root_translation == 0)


def _hips_yaw(avatar, mapping, world_positions) -> np.ndarray:
    """(F,) the way the avatar's hips face, in degrees (0 the viewer, 90 the screen's right),
    from its left and right upper legs' positions."""
    names = avatar.skeleton.names
    left = names.index(mapping.names(avatar.skeleton)["left_leg"][0])
    right = names.index(mapping.names(avatar.skeleton)["right_leg"][0])
    across = world_positions[:, left] - world_positions[:, right]
    return np.degrees(np.arctan2(-across[:, 2], across[:, 0]))


@pytest.mark.parametrize("yaw", [90.0, -90.0, 180.0, 45.0])
def test_the_avatar_turns_to_its_facing_and_still_follows_the_drawing(humanoid, yaw):
    avatar, mapping = humanoid
    stick = np.stack(ALL_POSES)
    facing = np.full(len(stick), yaw)
    motion = Retargeter(avatar, mapping).solve(stick, None, root_motion=False, facing=facing)
    rest = avatar.skeleton.rest_world_positions()
    bones = []
    for f, pose in enumerate(ALL_POSES):
        bones += pose_errors(rest, mapping, motion.world_positions[f], pose)[1]
    assert np.median(bones) <= 3.0 and np.percentile(bones, 95) <= 10.0
    # standing upright, the hips face the way the figure faces
    upright = Retargeter(avatar, mapping).solve(figure()[None], None, False, facing=[yaw])
    got = _hips_yaw(avatar, mapping, upright.world_positions)[0]
    assert abs((got - yaw + 180) % 360 - 180) <= 20.0
    # the exported representation (local rotations + root translation) says the same
    again = avatar.skeleton.world_matrices(motion.local_rotations, motion.root_translation)
    assert np.allclose(again, motion.world_matrices, atol=1e-6)


def test_a_figure_seen_from_behind_turns_the_avatar_round_with_its_limbs_uncrossed():
    avatar, mapping = load_humanoid(default_avatar())
    drawn = figure(left_arm=((-1, -0.6, 0), (-1, -0.6, 0)), right_arm=((1, -0.6, 0), (1, -0.6, 0)))
    motion = Retargeter(avatar, mapping).solve(drawn[None], None, False, facing=[180.0])
    names = avatar.skeleton.names
    hand = {
        s: names.index(mapping.names(avatar.skeleton)[f"{s}_arm"][-1]) for s in ("left", "right")
    }
    w = motion.world_positions[0]
    assert w[hand["left"], 0] < 0 < w[hand["right"], 0]  # the left hand is on the screen's left
    # and on the avatar's own left: the shoulder it hangs from is there too, so nothing crosses
    shoulder = {s: names.index(mapping.names(avatar.skeleton)[f"{s}_arm"][0]) for s in hand}
    assert w[shoulder["left"], 0] < 0 < w[shoulder["right"], 0]
    assert abs(_hips_yaw(avatar, mapping, motion.world_positions)[0]) > 160


def test_skinned_mesh_stays_within_its_rest_size_and_is_not_mirrored(humanoid):
    avatar, mapping = humanoid
    if not avatar.meshes:
        pytest.skip(f"{avatar.name} has no skinned mesh (mapping only)")
    rest_world = avatar.skeleton.rest_world_matrices()
    rest = np.concatenate([skin(m, rest_world)[0] for m in avatar.meshes])
    rest_size = np.linalg.norm(np.ptp(rest, axis=0))
    motion = Retargeter(avatar, mapping).solve(np.stack(list(POSES.values())), root_motion=False)
    for f in range(motion.frame_count):
        posed = np.concatenate([skin(m, motion.world_matrices[f])[0] for m in avatar.meshes])
        assert np.isfinite(posed).all()
        assert np.linalg.norm(np.ptp(posed, axis=0)) <= 1.2 * rest_size
        for mesh in avatar.meshes:
            used = np.unique(mesh.joints[mesh.weights > 0])
            linear = (motion.world_matrices[f][used] @ mesh.inverse_bind[used])[:, :3, :3]
            assert (np.linalg.det(linear) > 0).all()  # no joint turns the mesh inside out


def test_every_rig_faces_the_viewer_after_loading(humanoid):
    from stickanimator.core.rig_facing import facing_of

    avatar, mapping = humanoid
    assert facing_of(avatar).degrees == 0.0
    pos = avatar.skeleton.rest_world_positions()
    # the mapped left arm is on the viewer's right (+x)
    assert pos[list(mapping.left_arm), 0].mean() > pos[list(mapping.right_arm), 0].mean()


def test_half_a_figure_stands_as_drawn_not_hunched():
    """While a figure is being drawn (a torso alone, then one arm), the avatar takes the
    drawing flat: a torso drawn straight down stands upright, whatever depth it lifted to."""
    avatar, mapping = load_humanoid(default_avatar())
    pose = figure()
    partial = pose.copy()
    partial[1:] = np.nan  # the torso alone
    partial[0, :, 2] = np.linspace(0.0, -70.0, 5)  # lifted as leaning 45 degrees
    with_arm = pose.copy()
    with_arm[2:] = np.nan
    with_arm[0, :, 2] = np.linspace(0.0, 30.0, 5)
    r = Retargeter(avatar, mapping)
    rest = r.solve(np.full((1, 5, 5, 3), np.nan), None, False).world_positions[0]
    names = mapping.names(avatar.skeleton)
    idx = [avatar.skeleton.names.index(n) for n in names["torso"]]
    for drawn in (partial, with_arm):
        w = r.solve(drawn[None], None, False).world_positions[0]
        spine = w[idx[-1]] - w[idx[0]]
        rest_spine = rest[idx[-1]] - rest[idx[0]]
        cos = spine @ rest_spine / (np.linalg.norm(spine) * np.linalg.norm(rest_spine))
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))) < 3.0
    # a complete figure keeps its depth: the same lean is followed
    leaning = pose.copy()
    leaning[0, :, 2] = np.linspace(0.0, -70.0, 5)
    w = r.solve(leaning[None], None, False).world_positions[0]
    spine = w[idx[-1]] - w[idx[0]]
    assert abs(spine[2]) > 0.2 * np.linalg.norm(spine)
