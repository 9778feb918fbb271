"""Loading avatars (glTF, GLB, VRM 0.x/1.0, MD5), refusals, the default avatar and its
validation, the inspect report and the frames-export avatar section."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from stickanimator.core.retarget import Retargeter
from stickanimator.core.skinning import skin
from stickanimator.io.avatar import AvatarError, default_avatar, load_avatar, load_humanoid
from stickanimator.io.avatar_export import avatar_frames_section, inspect_report
from stickanimator.io.default_avatar import write_default_avatar
from stickanimator.resources import resource_path
from tests.conftest import asset
from tests.io.avatar_poses import POSES

VALIDATOR_SCRIPT = Path(__file__).with_name("validate_gltf.mjs")


def _one_sentence(message: str, file_name: str) -> None:
    assert file_name in message
    assert "\n" not in message and "Traceback" not in message
    assert message.endswith(".") and message.count(". ") == 0


def _rest_skin(avatar):
    world = avatar.skeleton.rest_world_matrices()
    return [skin(mesh, world)[0] for mesh in avatar.meshes]


# -- the default avatar ------------------------------------------------------------------------
def test_default_avatar_is_a_clear_human_figure():
    avatar, mapping = load_humanoid(default_avatar())
    assert avatar.source == "default" and mapping.method == "names"
    sk = avatar.skeleton
    for name in (
        "Hips",
        "Spine",
        "Chest",
        "Neck",
        "Head",
        "LeftUpperArm",
        "RightLowerLeg",
        "LeftFoot",
    ):
        assert name in sk.names
    pos = sk.rest_world_positions()
    assert (
        pos[sk.index("Head"), 1] > pos[sk.index("Hips"), 1] > pos[sk.index("LeftFoot"), 1] >= 0
    )  # Y-up
    assert pos[sk.index("LeftHand"), 0] > 0.5 > -0.5 > pos[sk.index("RightHand"), 0]  # left at +x
    assert pos[sk.index("LeftToes"), 2] > pos[sk.index("LeftFoot"), 2]  # toes point +z: faces +z
    verts = np.concatenate(_rest_skin(avatar))
    assert 1.5 < np.ptp(verts[:, 1]) < 2.0  # metres
    assert 4 <= len(avatar.meshes) and avatar.vertex_count > 3000
    for mesh in avatar.meshes:
        np.testing.assert_allclose(mesh.weights.sum(axis=1), 1.0, atol=1e-6)
        assert mesh.base_color[3] == 1.0


#: How far the generated default avatar's float data may drift from the shipped file: 0.01 mm
#: on positions, 1e-5 on unit normals, weights and matrices. The generator is not bit-for-bit
#: deterministic across numpy/trimesh releases and CPUs (trimesh 5.2.5 with numpy 2.4.6 on
#: another machine changed 838 bytes of the binary chunk, the JSON identical), so the test
#: compares what the file means, not its bytes.
GLB_FLOAT_ATOL = 1e-5
_GLTF_DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
                5125: np.uint32, 5126: np.float32}  # fmt: skip
_GLTF_WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def _glb_meaning(path: Path) -> tuple[dict, list[np.ndarray]]:
    """A GLB's JSON (accessors' min/max set aside, they summarise float data) and every
    accessor's data decoded to its type."""
    import pygltflib

    gltf = pygltflib.GLTF2().load_binary(str(path))
    doc = json.loads(gltf.to_json())
    blob = gltf.binary_blob()
    arrays = []
    for acc in doc["accessors"]:
        view = doc["bufferViews"][acc["bufferView"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        width = _GLTF_WIDTHS[acc["type"]]
        dtype = np.dtype(_GLTF_DTYPES[acc["componentType"]])
        data = np.frombuffer(blob, dtype, acc["count"] * width, start)
        arrays.append(data.reshape(acc["count"], width))
    return doc, arrays


def assert_glb_means_the_same(path: Path, expected: Path) -> None:
    """The glTF JSON exactly (accessor min/max within GLB_FLOAT_ATOL), integer data (indices,
    joints) exactly, float data (positions, normals, weights, matrices) within GLB_FLOAT_ATOL."""
    made, made_arrays = _glb_meaning(path)
    shipped, shipped_arrays = _glb_meaning(expected)
    bounds = [[acc.pop(k, None) for k in ("min", "max")] for acc in made["accessors"]]
    shipped_bounds = [[acc.pop(k, None) for k in ("min", "max")] for acc in shipped["accessors"]]
    assert made == shipped
    for index, (ours, theirs) in enumerate(zip(bounds, shipped_bounds, strict=True)):
        for a, b in zip(ours, theirs, strict=True):
            assert (a is None) == (b is None), f"accessor {index}"
            if a is not None:
                np.testing.assert_allclose(a, b, rtol=0, atol=GLB_FLOAT_ATOL, err_msg=f"{index}")
    for index, (ours, theirs) in enumerate(zip(made_arrays, shipped_arrays, strict=True)):
        if ours.dtype.kind == "f":
            np.testing.assert_allclose(
                ours, theirs, rtol=0, atol=GLB_FLOAT_ATOL, err_msg=f"{index}"
            )
        else:
            np.testing.assert_array_equal(ours, theirs, err_msg=f"accessor {index}")


def test_default_avatar_shows_where_it_faces():
    """Eyes, brows and mouth on the +z front of the head, hair over its back: a user (and a
    pose detector, docs/video.md) tells the front view from the back view."""
    from stickanimator.io.default_avatar import build_parts

    joints, parts = build_parts()
    head = dict((n, p) for n, _, p in joints)["Head"]
    by_material: dict[str, list[np.ndarray]] = {}
    for material, mesh, bone, *_ in parts:
        by_material.setdefault(material, []).append(np.asarray(mesh.vertices))
        if material in ("eye_white", "features", "lips", "hair"):
            assert bone == "Head"
    face = np.concatenate(by_material["eye_white"] + by_material["features"] + by_material["lips"])
    hair = np.concatenate(by_material["hair"])
    assert face[:, 2].min() > head[2] + 0.06  # on the front of the face
    assert hair[:, 2].mean() < head[2] - 0.01  # over the back of the head
    assert hair[:, 2].max() > head[2] + 0.05  # and its top, to the brow


def test_default_avatar_file_is_what_the_generator_writes(tmp_path):
    """The shipped default.glb is what the generator writes, compared as what it means
    (assert_glb_means_the_same), not byte for byte: see GLB_FLOAT_ATOL."""
    made = write_default_avatar(tmp_path / "default.glb")
    assert_glb_means_the_same(made, resource_path("avatars", "default.glb"))


def _with_changed_data(path: Path, out: Path, accessor_kind, change) -> Path:
    """A copy of the GLB `path` with `change` applied to the first value of the first
    accessor for which accessor_kind(accessor) is true."""
    import pygltflib

    gltf = pygltflib.GLTF2().load_binary(str(path))
    blob = bytearray(gltf.binary_blob())
    acc = next(a for a in gltf.accessors if accessor_kind(a))
    start = (gltf.bufferViews[acc.bufferView].byteOffset or 0) + (acc.byteOffset or 0)
    dtype = np.dtype(_GLTF_DTYPES[acc.componentType])
    value = np.frombuffer(bytes(blob[start : start + dtype.itemsize]), dtype)
    blob[start : start + dtype.itemsize] = change(value).astype(dtype).tobytes()
    gltf.set_binary_blob(bytes(blob))
    gltf.save_binary(str(out))
    return out


def test_the_default_avatar_comparison_sees_real_changes_only(tmp_path):
    """Float noise below the tolerance passes; a vertex moved by 0.1 mm or one changed
    triangle index fails."""
    made = write_default_avatar(tmp_path / "default.glb")
    shipped = resource_path("avatars", "default.glb")

    def positions(acc):
        return acc.componentType == 5126 and acc.type == "VEC3"

    def indices(acc):
        return acc.componentType == 5123

    noise = _with_changed_data(made, tmp_path / "noise.glb", positions, lambda v: v + 1e-7)
    assert_glb_means_the_same(noise, shipped)
    moved = _with_changed_data(made, tmp_path / "moved.glb", positions, lambda v: v + 1e-4)
    with pytest.raises(AssertionError):
        assert_glb_means_the_same(moved, shipped)
    index = _with_changed_data(made, tmp_path / "index.glb", indices, lambda v: v + 1)
    with pytest.raises(AssertionError):
        assert_glb_means_the_same(index, shipped)


def _validator_report(path: Path) -> dict:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    run = subprocess.run(
        [node, str(VALIDATOR_SCRIPT), str(path)], capture_output=True, text=True, timeout=120
    )
    if run.returncode != 0 and "gltf-validator" in run.stderr:
        pytest.skip("npm package gltf-validator is not installed (npm install -g gltf-validator)")
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def test_default_avatar_passes_the_khronos_validator():
    report = _validator_report(resource_path("avatars", "default.glb"))
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"][:5]
    assert report["info"]["hasSkins"] is True and report["info"]["animationCount"] == 0


def test_validator_reports_errors_in_a_broken_file(tmp_path):
    # the check can fail: damage the accessor's count and the validator must say so
    import pygltflib

    doc = pygltflib.GLTF2().load(str(resource_path("avatars", "default.glb")))
    doc.accessors[0].count += 100
    broken = tmp_path / "broken.glb"
    doc.save_binary(str(broken))
    assert _validator_report(broken)["issues"]["numErrors"] > 0


# -- third-party assets ------------------------------------------------------------------------
def test_rigged_figure_glb_with_matrix_node_and_a_pose():
    avatar, mapping = load_humanoid(asset("gltf", "rigged_figure.glb"))
    sk = avatar.skeleton
    assert sk.n_joints == 21 and sk.names[0] == "Z_UP"  # 19 skin joints + 2 ancestors
    pos = sk.rest_world_positions()
    assert pos[sk.index("neck_joint_2"), 1] == pytest.approx(1.19, abs=0.01)  # Z_UP matrix applied
    assert [len(m.positions) for m in avatar.meshes] == [370]
    _, report = inspect_report(asset("gltf", "rigged_figure.glb"))
    assert report["rest_pose"] == "A-pose" and 20 < report["arm_angle_below_horizontal_deg"] < 35
    verts = _rest_skin(avatar)[0]
    assert verts[:, 1].min() == pytest.approx(0.0, abs=0.02) and 1.3 < verts[:, 1].max() < 1.6


def test_kaykit_gltf_with_external_buffer_and_texture():
    path = asset("gltf", "kaykit_mannequin", "manny_med_mod.gltf")
    avatar, mapping = load_humanoid(path)
    assert len(avatar.meshes) == 8
    textured = [m for m in avatar.meshes if m.texture is not None]
    assert textured and all(
        m.uvs is not None and m.texture.dtype == np.uint8 and m.texture.shape[2] == 4
        for m in textured
    )
    _, report = inspect_report(path)
    assert report["rest_pose"] == "T-pose"
    assert mapping.names(avatar.skeleton)["left_arm"] == ["upperarm.l", "lowerarm.l", "wrist.l"]
    assert all(np.isfinite(v).all() for v in _rest_skin(avatar))


def test_bob_md5mesh_is_converted_to_y_up_facing_plus_z():
    path = asset("md5", "bob", "Bob.md5mesh")
    avatar, mapping = load_humanoid(path)
    sk = avatar.skeleton
    assert sk.n_joints == 33 and len(avatar.meshes) == 6
    assert avatar.vertex_count == 875 and sum(len(m.indices) for m in avatar.meshes) == 1027
    pos = sk.rest_world_positions()
    assert pos[sk.index("head"), 1] > pos[sk.index("pelvis"), 1] > pos[sk.index("ankle.L"), 1]
    assert pos[sk.index("tiptoe.L"), 2] > pos[sk.index("ankle.L"), 2]  # toes toward +z
    # Bob's ".L" bones sit at -x once he faces +z: the drawing's left arm drives ".R"
    assert mapping.names(sk)["left_arm"] == ["upperarm.R", "forearm.R", "wrist.R"]
    text, data = inspect_report(path)
    assert data["mirrored_side_labels"] is True and "other way round" in text
    assert "mirrored_side_labels" not in inspect_report(resource_path("avatars", "default.glb"))[1]
    assert any(m.texture is not None for m in avatar.meshes)
    # the MD5 weights put every vertex where the bind pose skins it
    for mesh, verts in zip(avatar.meshes, _rest_skin(avatar), strict=True):
        np.testing.assert_allclose(verts, mesh.positions, atol=1e-6)
        # outward normals on the whole: counter-clockwise winding after conversion
    allv = np.concatenate(_rest_skin(avatar))
    body = avatar.meshes[0]
    centre = np.array([allv[:, 0].mean(), 0.0, allv[:, 2].mean()])
    radial = body.positions - centre
    radial[:, 1] = 0
    assert np.mean(np.sum(body.normals * radial, axis=1) > 0) > 0.6


def test_vrm_1_humanoid_map_is_used():
    avatar, mapping = load_humanoid(asset("vrm", "VRMC_materials_mtoon_UV_Animation_Test.vrm"))
    assert mapping.method == "vrm" and len(avatar.named_mapping) == 53
    assert avatar.meshes == []  # the sample has no skin, only a humanoid bone map
    names = mapping.names(avatar.skeleton)
    assert names["left_arm"] == ["upper_arm.L", "lower_arm.L", "hand.L"]
    assert names["torso"][0] == "hips" and names["torso"][-1] == "head"


def test_vrm_0_humanoid_list_and_facing(tmp_path):
    import pygltflib

    src = asset("vrm", "VRMC_materials_mtoon_UV_Animation_Test.vrm")
    doc = pygltflib.GLTF2().load_binary(str(src))
    bones = doc.extensions.pop("VRMC_vrm")["humanoid"]["humanBones"]
    doc.extensions["VRM"] = {
        "humanoid": {"humanBones": [{"bone": k, "node": v["node"]} for k, v in bones.items()]}
    }
    doc.extensionsUsed = ["VRM"]
    out = tmp_path / "vrm0.vrm"
    doc.save_binary(str(out))
    avatar, mapping = load_humanoid(out)
    assert mapping.method == "vrm" and len(avatar.named_mapping) == 53
    pos = avatar.skeleton.rest_world_positions()
    # the file faces +z although VRM 0.x files usually face -z: it is turned half round as
    # VRM 0.x, then its toes say it faces away, so it is turned back to face the viewer
    assert pos[avatar.skeleton.index("upper_arm.L"), 0] > 0
    assert mapping.names(avatar.skeleton)["left_arm"][0] == "upper_arm.L"
    assert avatar.turned_degrees % 360 == 0 and "feet" in avatar.facing_reason


# -- refusals ----------------------------------------------------------------------------------
def test_fox_quadruped_is_refused():
    with pytest.raises(AvatarError) as err:
        load_humanoid(asset("gltf", "Fox.glb"))
    assert "is not a humanoid" in str(err.value) and "quadruped" in str(err.value)
    _one_sentence(str(err.value), "Fox.glb")


def test_simple_skin_strip_is_refused():
    path = asset("gltf", "SimpleSkin.gltf")
    avatar = load_avatar(path)  # embedded base64 buffers load fine
    assert len(avatar.meshes) == 1 and len(avatar.meshes[0].positions) == 10
    with pytest.raises(AvatarError) as err:
        load_humanoid(path)
    assert "is not a humanoid" in str(err.value)
    _one_sentence(str(err.value), "SimpleSkin.gltf")


def test_missing_file(tmp_path):
    with pytest.raises(AvatarError) as err:
        load_avatar(tmp_path / "nobody.glb")
    _one_sentence(str(err.value), "nobody.glb")


def test_unknown_format(tmp_path):
    path = tmp_path / "figure.obj"
    path.write_text("v 0 0 0\n")
    with pytest.raises(AvatarError, match="not an avatar format") as err:
        load_avatar(path)
    _one_sentence(str(err.value), "figure.obj")


@pytest.mark.parametrize("name", ["broken.glb", "broken.gltf", "broken.md5mesh", "broken.vrm"])
def test_damaged_files(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(
        b"glTF\x02\x00\x00\x00garbage" if name.endswith((".glb", ".vrm")) else b"{ not json"
    )
    with pytest.raises(AvatarError) as err:
        load_avatar(path)
    _one_sentence(str(err.value), name)


@pytest.mark.parametrize("name", ["default.glb", "kaykit.gltf", "Bob.md5mesh"])
def test_damaged_bytes_give_an_avatar_or_one_sentence(tmp_path, name):
    """Seeded byte flips and truncations: the reader returns an avatar or refuses politely."""
    src = {
        "default.glb": lambda: resource_path("avatars", "default.glb"),
        "kaykit.gltf": lambda: asset("gltf", "kaykit_mannequin", "manny_med_mod.gltf"),
        "Bob.md5mesh": lambda: asset("md5", "bob", "Bob.md5mesh"),
    }[name]()
    data = src.read_bytes()
    for extra in ("manny_med_mod.bin", "mannequin_texture.png") if name == "kaykit.gltf" else ():
        shutil.copy(src.parent / extra, tmp_path / extra)
    rng = np.random.default_rng(11)
    refused = 0
    for trial in range(24):
        raw = bytearray(data)
        if trial % 3 == 0:
            raw = raw[: int(rng.integers(16, len(raw)))]
        else:
            for pos in rng.integers(0, min(len(raw), 4000) if trial % 2 else len(raw), size=8):
                raw[pos] = int(rng.integers(0, 256))
        path = tmp_path / f"t{trial}{Path(name).suffix}"
        path.write_bytes(bytes(raw))
        try:
            load_humanoid(path)
        except AvatarError as exc:
            refused += 1
            _one_sentence(str(exc), path.name)
    assert refused >= 1  # the truncations at least must be noticed


def test_gltf_without_skeleton(tmp_path):
    import pygltflib

    doc = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0"),
        nodes=[pygltflib.Node(name="Cube")],
        scenes=[pygltflib.Scene(nodes=[0])],
    )
    path = tmp_path / "cube.gltf"
    doc.save_json(str(path))
    with pytest.raises(AvatarError, match="has no skeleton") as err:
        load_avatar(path)
    _one_sentence(str(err.value), "cube.gltf")


def test_md5_without_joints(tmp_path):
    path = tmp_path / "empty.md5mesh"
    path.write_text('MD5Version 10\ncommandline ""\nnumJoints 0\nnumMeshes 0\njoints {\n}\n')
    with pytest.raises(AvatarError, match="has no skeleton") as err:
        load_avatar(path)
    _one_sentence(str(err.value), "empty.md5mesh")


# -- inspect and the frames export -------------------------------------------------------------
def test_inspect_report_text_and_json():
    text, data = inspect_report(resource_path("avatars", "default.glb"))
    assert "left_arm" in text and "LeftUpperArm > LeftLowerArm > LeftHand" in text
    assert json.loads(json.dumps(data))["mapping"]["left_leg"] == [
        "LeftUpperLeg",
        "LeftLowerLeg",
        "LeftFoot",
    ]
    assert data["joints"] == 21 and data["method"] == "names" and data["rest_pose"] == "A-pose"


def test_inspect_report_applies_overrides_and_refuses_bad_ones():
    path = resource_path("avatars", "default.glb")
    _, data = inspect_report(
        path, overrides={"left_arm": ["LeftShoulder", "LeftUpperArm", "LeftHand"]}
    )
    assert data["mapping"]["left_arm"][0] == "LeftShoulder" and data["method"] == "override"
    with pytest.raises(AvatarError, match="cannot be used") as err:
        inspect_report(path, overrides={"left_arm": ["LeftHand", "LeftUpperArm"]})
    _one_sentence(str(err.value), "default.glb")


def test_frames_section_layout():
    avatar, mapping = load_humanoid(default_avatar())
    stick = np.stack([POSES["kick"], POSES["squat"], POSES["arms_up"]])
    motion = Retargeter(avatar, mapping).solve(stick, np.zeros((3, 2)))
    section = json.loads(json.dumps(avatar_frames_section(avatar, motion, mapping)))
    assert list(section) == [
        "source",
        "joints",
        "parents",
        "mapping",
        "local_rotations",
        "root_translation",
        "world_positions",
    ]
    assert section["source"] == "default"
    J = avatar.skeleton.n_joints
    assert np.array(section["local_rotations"]).shape == (3, J, 4)
    assert np.array(section["root_translation"]).shape == (3, 3)
    assert np.array(section["world_positions"]).shape == (3, J, 3)
    assert section["parents"][0] == -1 and len(section["joints"]) == J
    assert section["mapping"]["torso"] == [
        "Hips",
        "Spine",
        "Chest",
        "Neck",
        "Head",
    ]  # pelvis to head
    assert section["mapping"]["left_arm"][0] == "LeftUpperArm"  # not the clavicle
    np.testing.assert_allclose(
        np.array(section["world_positions"]), motion.world_positions, atol=1e-6
    )


# -- the same model stored every way glTF allows --------------------------------------------
def _mesh_summary(avatar):
    return [(m.positions, m.weights, m.joints, m.texture) for m in avatar.meshes]


@pytest.mark.parametrize("how", ["embedded_data_uris", "glb"])
def test_kaykit_stored_embedded_or_as_glb_loads_the_same(tmp_path, how):
    import base64

    import pygltflib

    src = asset("gltf", "kaykit_mannequin", "manny_med_mod.gltf")
    reference = load_avatar(src)
    doc = pygltflib.GLTF2().load(str(src))
    png = [(src.parent / image.uri).read_bytes() for image in doc.images]
    (buffer,) = doc.buffers
    raw = (src.parent / buffer.uri).read_bytes()
    if how == "glb":
        buffer.uri = None
        blob = bytearray(raw)
        for image, data in zip(doc.images, png, strict=True):
            while len(blob) % 4:
                blob.append(0)
            doc.bufferViews.append(
                pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data))
            )
            blob.extend(data)
            image.uri, image.bufferView, image.mimeType = (
                None,
                len(doc.bufferViews) - 1,
                "image/png",
            )
        doc.buffers[0].byteLength = len(blob)
        doc.set_binary_blob(bytes(blob))
        out = tmp_path / "kaykit.glb"
        doc.save_binary(str(out))
    else:
        buffer.uri = "data:application/octet-stream;base64," + base64.b64encode(raw).decode()
        for image, data in zip(doc.images, png, strict=True):
            image.uri = "data:image/png;base64," + base64.b64encode(data).decode()
        out = tmp_path / "kaykit_embedded.gltf"
        doc.save_json(str(out))
    assert not (tmp_path / "mannequin_texture.png").exists()
    got = load_avatar(out)
    assert got.skeleton.names == reference.skeleton.names
    for (p1, w1, j1, t1), (p2, w2, j2, t2) in zip(
        _mesh_summary(got), _mesh_summary(reference), strict=True
    ):
        np.testing.assert_array_equal(p1, p2)
        np.testing.assert_array_equal(w1, w2)
        np.testing.assert_array_equal(j1, j2)
        assert (t1 is None) == (t2 is None)
        if t1 is not None:
            np.testing.assert_array_equal(t1, t2)


def test_second_joints_and_weights_set_is_read(tmp_path):
    """JOINTS_1/WEIGHTS_1 (influences 5-8): move half of each weight into the second set."""
    import pygltflib

    doc = pygltflib.GLTF2().load(str(resource_path("avatars", "default.glb")))
    blob = bytearray(doc.binary_blob())
    prim = doc.meshes[0].primitives[0]
    reference = load_avatar(resource_path("avatars", "default.glb"))

    def read(acc_index, dtype, width):
        acc = doc.accessors[acc_index]
        view = doc.bufferViews[acc.bufferView]
        start = (view.byteOffset or 0) + (acc.byteOffset or 0)
        return np.frombuffer(bytes(blob), dtype, count=acc.count * width, offset=start).reshape(
            acc.count, width
        )

    def append(array, comp, kind):
        while len(blob) % 4:
            blob.append(0)
        data = np.ascontiguousarray(array).tobytes()
        doc.bufferViews.append(
            pygltflib.BufferView(
                buffer=0, byteOffset=len(blob), byteLength=len(data), target=pygltflib.ARRAY_BUFFER
            )
        )
        blob.extend(data)
        doc.accessors.append(
            pygltflib.Accessor(
                bufferView=len(doc.bufferViews) - 1, componentType=comp, count=len(array), type=kind
            )
        )
        return len(doc.accessors) - 1

    joints = read(prim.attributes.JOINTS_0, np.uint8, 4)
    weights = read(prim.attributes.WEIGHTS_0, np.float32, 4).copy()
    half = (weights / 2).astype(np.float32)
    doc.accessors[prim.attributes.WEIGHTS_0].bufferView = doc.accessors[
        append(half, pygltflib.FLOAT, pygltflib.VEC4)
    ].bufferView
    prim.attributes.JOINTS_1 = append(joints.copy(), pygltflib.UNSIGNED_BYTE, pygltflib.VEC4)
    prim.attributes.WEIGHTS_1 = append(weights - half, pygltflib.FLOAT, pygltflib.VEC4)
    doc.buffers[0].byteLength = len(blob)
    doc.set_binary_blob(bytes(blob))
    out = tmp_path / "eight.glb"
    doc.save_binary(str(out))
    got = load_avatar(out)
    assert got.meshes[0].joints.shape[1] == 8
    world = got.skeleton.rest_world_matrices()
    from scipy.spatial.transform import Rotation

    posed = got.skeleton.world_matrices(
        Rotation.random(got.skeleton.n_joints, random_state=1).as_quat()[None]
    )[0]
    np.testing.assert_allclose(
        skin(got.meshes[0], posed)[0], skin(reference.meshes[0], posed)[0], atol=1e-6
    )
    np.testing.assert_allclose(
        skin(got.meshes[0], world)[0], reference.meshes[0].positions, atol=1e-6
    )


@pytest.mark.parametrize(
    "parts",
    [
        ("gltf", "rigged_figure.glb"),
        ("gltf", "kaykit_mannequin", "manny_med_mod.gltf"),
        ("md5", "bob", "Bob.md5mesh"),
    ],
)
def test_names_and_hierarchy_shape_agree_on_the_assets(parts):
    from stickanimator.core.mapping import _by_shape, _finish, detect_mapping

    avatar = load_avatar(asset(*parts))
    pos = avatar.skeleton.rest_world_positions()
    by_names = detect_mapping(avatar)
    by_shape = _finish(_by_shape(avatar.skeleton, pos, avatar.deforming_joints()), pos, "hierarchy")
    assert by_names.method == "names"
    for role in ("left_arm", "right_arm", "left_leg", "right_leg", "head"):
        assert getattr(by_shape, role) == getattr(by_names, role), role
    # the torso may start one joint lower by shape (Bob's pubis carries the legs)
    assert by_shape.torso[-len(by_names.torso) :] == by_names.torso


def test_node_pose_that_is_not_the_bind_pose_is_replaced_by_the_inverse_binds(tmp_path):
    # an exporter that writes an animation frame into the nodes (Sketchfab does): the rest
    # pose must still be the pose the skin was bound in, as Blender and three.js read it
    import pygltflib
    from scipy.spatial.transform import Rotation

    from stickanimator.resources import resource_path

    src = resource_path("avatars", "default.glb")
    reference = load_avatar(src)
    doc = pygltflib.GLTF2().load_binary(str(src))
    for node in doc.nodes:
        if node.name in ("LeftUpperArm", "RightLowerLeg", "Spine"):
            node.rotation = (
                Rotation.from_euler("xyz", [40, 20, -30], degrees=True).as_quat().tolist()
            )
    out = tmp_path / "posed_nodes.glb"
    doc.save_binary(str(out))
    got = load_avatar(out)
    np.testing.assert_allclose(
        got.skeleton.rest_world_positions(), reference.skeleton.rest_world_positions(), atol=1e-5
    )
    rest = got.skeleton.rest_world_matrices()
    np.testing.assert_allclose(
        skin(got.meshes[0], rest)[0], reference.meshes[0].positions, atol=1e-5
    )
    avatar, mapping = load_humanoid(out)
    assert mapping.names(avatar.skeleton)["left_arm"][0] == "LeftUpperArm"


def test_sketchfab_mixamo_rest_pose_is_the_bind_pose_under_its_scaled_z_up_ancestors():
    # the nodes hold an animation frame under two cancelling Z-up matrices and a x100 scale
    avatar, mapping = load_humanoid(asset("gltf", "sketchfab_mixamo_male_basemesh.glb"))
    world = avatar.skeleton.rest_world_matrices()
    for mesh in avatar.meshes:
        used = np.unique(mesh.joints[mesh.weights > 0])
        joint_matrices = world[used] @ mesh.inverse_bind[used]
        np.testing.assert_allclose(
            joint_matrices,
            np.broadcast_to(joint_matrices[0], joint_matrices.shape),
            atol=1e-3 * 100,
        )
    pos = avatar.skeleton.rest_world_positions()
    for role in ("left_arm", "right_arm"):
        arm = pos[list(getattr(mapping, role))]
        drop = np.degrees(np.arctan2(arm[0, 1] - arm[-1, 1], abs(arm[-1, 0] - arm[0, 0])))
        assert abs(drop) < 15  # the bind T-pose, not the animation frame's arms
