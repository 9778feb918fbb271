"""Hostile and broken avatar files (issue 15): each case is built in a temporary folder and
gives an avatar or one sentence naming the file; nothing is read outside the avatar's folder,
nothing is allocated beyond what the file holds, no FIFO hangs the reader."""

from __future__ import annotations

import io
import json
import os
import struct
import sys

import numpy as np
import pytest
from PIL import Image

from stickanimator.io import gltf as gltf_io
from stickanimator.io import limits
from stickanimator.io.avatar import AvatarError, load_avatar
from tests.io.hostile import (
    MD5_TRIANGLE,
    SHORT,
    embedded,
    glb_bytes,
    skinned_triangle,
    with_texture,
    write_gltf,
)


def refusal(path) -> str:
    with pytest.raises(AvatarError) as err:
        load_avatar(path)
    message = str(err.value)
    assert path.name[:60] in message or limits.shown(path.name)[:60] in message
    assert "\n" not in message and "Traceback" not in message and message.endswith(".")
    return message


# -- URIs: resolved beside the glTF file, never outside its folder --------------------------
def test_buffer_uri_is_resolved_relative_to_the_gltf_file(tmp_path, monkeypatch):
    doc, blob = skinned_triangle()
    (tmp_path / "rig" / "data").mkdir(parents=True)
    (tmp_path / "rig" / "data" / "hero.bin").write_bytes(blob)
    doc["buffers"][0]["uri"] = "data/hero.bin"
    path = write_gltf(tmp_path / "rig", doc, None)
    monkeypatch.chdir(tmp_path)  # not the glTF's folder
    assert load_avatar(path).skeleton.names == ["Hips", "Spine"]
    doc["buffers"][0]["uri"] = "data/hero%20copy.bin"  # percent-encoded names are decoded
    (tmp_path / "rig" / "data" / "hero copy.bin").write_bytes(blob)
    assert load_avatar(write_gltf(tmp_path / "rig", doc, None)).meshes


@pytest.mark.parametrize(
    "uri, words",
    [
        ("../secret.bin", "outside the avatar's folder"),
        ("data/../../secret.bin", "outside the avatar's folder"),
        ("..%2Fsecret.bin", "outside the avatar's folder"),
        ("%2E%2E/secret.bin", "outside the avatar's folder"),
        ("/etc/passwd", "absolute path"),
        ("%2Fetc%2Fpasswd", "absolute path"),
        ("file:///etc/passwd", "address StickAnimator does not read"),
        ("https://example.org/x.bin", "address StickAnimator does not read"),
    ],
)
def test_buffer_uris_outside_the_folder_are_refused(tmp_path, uri, words):
    doc, blob = skinned_triangle()
    (tmp_path / "secret.bin").write_bytes(blob)  # a real file, readable, just not the avatar's
    doc["buffers"][0]["uri"] = uri
    message = refusal(write_gltf(tmp_path / "rig", doc, None))
    assert words in message and uri in message


def test_a_symlink_out_of_the_folder_is_refused(tmp_path):
    doc, blob = skinned_triangle()
    (tmp_path / "secret.bin").write_bytes(blob)
    (tmp_path / "rig").mkdir()
    os.symlink(tmp_path / "secret.bin", tmp_path / "rig" / "hero.bin")
    doc["buffers"][0]["uri"] = "hero.bin"
    assert "outside the avatar's folder" in refusal(write_gltf(tmp_path / "rig", doc, None))


def test_image_uris_outside_the_folder_are_refused(tmp_path):
    doc, blob = skinned_triangle()
    Image.new("RGB", (4, 4), "red").save(tmp_path / "secret.png")
    doc = with_texture(doc, "../secret.png")
    message = refusal(write_gltf(tmp_path / "rig", doc, blob))
    assert "../secret.png" in message and "outside the avatar's folder" in message


# -- sizes and indices checked before anything is allocated ------------------------------------
@pytest.mark.parametrize(
    "change, words",
    [
        # no bufferView and count 2**31: 24 GiB of zeros before
        (lambda d: d["accessors"][0].update(bufferView=None, count=2**31), "million numbers"),
        (lambda d: d["accessors"][0].update(byteOffset=-12), "byteOffset"),
        (lambda d: d["accessors"][0].update(bufferView=-1), "bufferView -1"),
        (lambda d: d["accessors"][0].update(bufferView=99), "bufferView 99"),
        (lambda d: d["accessors"][0].update(count=4), "need 48 bytes of bufferView 0"),
        (lambda d: d["bufferViews"][0].update(byteStride=400), "byteStride"),
        (lambda d: d["bufferViews"][1].update(byteOffset=10**6), "reaches byte"),
        (lambda d: d["bufferViews"][1].update(buffer=3), "buffer 3"),
        (lambda d: d["nodes"][0].update(children=[0]), "more than one parent"),
        (lambda d: d["nodes"][1].update(children=[0]), "loop"),
        (lambda d: d["skins"][0].update(joints=[0, 7]), "joint node 7"),
        (lambda d: d["meshes"][0]["primitives"][0].update(indices=2), "indices"),
        (lambda d: d["accessors"][2].update(count=2), "different counts"),
        (lambda d: d["accessors"][4].update(count=1), "inverse bind matrices"),
        (
            lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]),
            "KHR_draco_mesh_compression",
        ),
    ],
)
def test_bad_indices_offsets_and_counts_are_refused(tmp_path, change, words):
    doc, blob = skinned_triangle()
    change(doc)
    assert words in refusal(write_gltf(tmp_path, doc, blob))


def test_triangle_indices_past_the_vertices_are_refused(tmp_path):
    doc, blob = skinned_triangle()
    blob = bytearray(blob)
    start = doc["bufferViews"][3]["byteOffset"]
    blob[start : start + 2] = struct.pack("<H", 9)
    assert "refer past its 3 vertices" in refusal(write_gltf(tmp_path, doc, bytes(blob)))


def test_a_buffer_shorter_than_declared_is_refused(tmp_path):
    doc, blob = skinned_triangle()
    path = write_gltf(tmp_path, doc, blob[:-20])
    doc["buffers"][0]["byteLength"] = len(blob)
    path.write_text(json.dumps({**doc, "buffers": [{"byteLength": len(blob), "uri": "hero.bin"}]}))
    assert "fewer than" in refusal(path)


def test_a_missing_buffer_file_is_named(tmp_path):
    doc, blob = skinned_triangle()
    doc["buffers"][0]["uri"] = "gone.bin"
    assert "gone.bin" in refusal(write_gltf(tmp_path, doc, None))


def test_glb_lengths_must_fit_the_file(tmp_path):
    doc, blob = skinned_triangle()
    good = glb_bytes(doc, blob)
    path = tmp_path / "hero.glb"
    path.write_bytes(good)
    assert load_avatar(path).meshes
    path.write_bytes(good[:8] + struct.pack("<I", len(good) + 4096) + good[12:])
    assert "bytes long" in refusal(path)
    json_len = struct.unpack_from("<I", good, 12)[0]
    bin_at = 20 + json_len
    path.write_bytes(good[:bin_at] + struct.pack("<I", 2**31) + good[bin_at + 4 :])
    assert "GLB chunk" in refusal(path)
    path.write_bytes(good[:12] + struct.pack("<I", 2**32 - 1) + good[16:])
    assert "GLB chunk" in refusal(path)


def test_data_uris_are_capped(tmp_path, monkeypatch):
    doc, blob = skinned_triangle()
    path = write_gltf(tmp_path, embedded(doc, blob), None)
    assert load_avatar(path).meshes
    monkeypatch.setattr(gltf_io, "MAX_DATA_URI_BYTES", 64)
    assert "embedded data" in refusal(path)


@pytest.mark.parametrize("name", ["hero.glb", "hero.gltf", "hero.vrm", "hero.md5mesh"])
def test_an_empty_file_is_called_empty(tmp_path, name):
    """An empty .glb was refused as 'not a glTF file (its JSON is not valid: Expecting value,
    line 1)', a JSON error for a binary format; it is now called empty."""
    (tmp_path / name).write_bytes(b"")
    assert refusal(tmp_path / name) == f"{name} is empty (0 bytes)."


def test_an_oversized_avatar_is_refused_before_it_is_read(tmp_path, monkeypatch):
    doc, blob = skinned_triangle()
    path = tmp_path / "hero.glb"
    path.write_bytes(glb_bytes(doc, blob))
    monkeypatch.setattr(gltf_io, "MAX_AVATAR_FILE_BYTES", 100)
    read = []
    monkeypatch.setattr(os, "read", lambda *a: read.append(a) or b"")
    assert "larger than" in refusal(path)
    assert all(size <= 16 for _fd, size in read)  # at most the kind sniffing, never the body


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
@pytest.mark.timeout(20)
@pytest.mark.parametrize("name", ["hero.glb", "hero.gltf", "hero.md5mesh", "hero"])
def test_a_fifo_is_refused_without_hanging(tmp_path, name):
    os.mkfifo(tmp_path / name)
    assert "FIFO" in refusal(tmp_path / name)


def test_a_fifo_buffer_is_refused_without_hanging(tmp_path):
    doc, blob = skinned_triangle()
    (tmp_path / "rig").mkdir()
    os.mkfifo(tmp_path / "rig" / "hero.bin")
    doc["buffers"][0]["uri"] = "hero.bin"
    assert "FIFO" in refusal(write_gltf(tmp_path / "rig", doc, None))


@pytest.mark.parametrize("kind", ["name too long", "not a folder"])
def test_paths_that_stat_refuses_give_one_sentence(tmp_path, kind):
    if kind == "name too long":
        path = tmp_path / ("a" * 300 + ".glb")
    else:
        (tmp_path / "file.glb").write_bytes(b"x")
        path = tmp_path / "file.glb" / "hero.glb"
    assert "could not be read" in refusal(path)


def test_a_buffer_name_too_long_for_the_system_gives_one_sentence(tmp_path):
    doc, blob = skinned_triangle()
    doc["buffers"][0]["uri"] = "b" * 300 + ".bin"
    assert "could not be read" in refusal(write_gltf(tmp_path, doc, None))
    doc, blob = skinned_triangle()
    doc = with_texture(doc, "t" * 300 + ".png")
    assert "could not be read" in refusal(write_gltf(tmp_path, doc, blob))


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root enters any folder")
def test_an_avatar_in_a_folder_that_cannot_be_entered(tmp_path):
    doc, blob = skinned_triangle()
    path = write_gltf(tmp_path / "locked", doc, blob)
    os.chmod(tmp_path / "locked", 0)
    try:
        assert "permission denied" in refusal(path)
    finally:
        os.chmod(tmp_path / "locked", 0o755)


# -- bad numbers: refused with a sentence naming the node -------------------------------------
@pytest.mark.parametrize(
    "field, value",
    [
        ("rotation", [float("nan"), 0.0, 0.0, 1.0]),
        ("rotation", [0.0, 0.0, 0.0, 0.0]),
        ("translation", [float("inf"), 0.0, 0.0]),
        ("translation", [1e300, 0.0, 0.0]),
        ("scale", [1.0, float("nan"), 1.0]),
        ("matrix", [float("nan")] * 16),
    ],
)
def test_non_finite_node_transforms_name_the_node(tmp_path, field, value):
    doc, blob = skinned_triangle()
    doc["nodes"][1][field] = value
    path = write_gltf(tmp_path, doc, blob)  # json.dumps writes NaN and Infinity as such
    assert 'node 1 ("Spine")' in refusal(path)


def _poisoned(doc: dict, blob: bytes, view: int, dtype, row: int) -> bytes:
    data = bytearray(blob)
    start = doc["bufferViews"][view]["byteOffset"] + row * np.dtype(dtype).itemsize
    data[start : start + 4] = struct.pack("<f", float("nan"))
    return bytes(data)


def test_nan_inverse_bind_matrix_names_the_joint(tmp_path):
    doc, blob = skinned_triangle()
    message = refusal(write_gltf(tmp_path, doc, _poisoned(doc, blob, 4, np.float32, 16)))
    assert 'inverse bind matrix, of node 1 ("Spine")' in message


def test_nan_positions_name_the_mesh_and_node(tmp_path):
    doc, blob = skinned_triangle()
    message = refusal(write_gltf(tmp_path, doc, _poisoned(doc, blob, 0, np.float32, 4)))
    assert 'POSITION value in mesh 0 ("Body") on node 2 ("Body")' in message


# -- textures: Pillow's limits, downscaling, WebP ---------------------------------------------
def _png(size, mode="1") -> bytes:
    out = io.BytesIO()
    Image.new(mode, size).save(out, "PNG")
    return out.getvalue()


def test_a_decompression_bomb_texture_is_refused(tmp_path):
    doc, blob = skinned_triangle()
    (tmp_path / "bomb.png").write_bytes(_png((10_000, 10_000)))  # ~12 KB, 100 M pixels
    message = refusal(write_gltf(tmp_path, with_texture(doc, "bomb.png"), blob))
    assert "10000 x 10000 pixels" in message


def test_a_large_texture_is_downscaled(tmp_path, monkeypatch):
    monkeypatch.setattr(limits, "MAX_TEXTURE_SIDE", 64)
    doc, blob = skinned_triangle()
    (tmp_path / "skin.png").write_bytes(_png((200, 100), "RGB"))
    avatar = load_avatar(write_gltf(tmp_path, with_texture(doc, "skin.png"), blob))
    assert avatar.meshes[0].texture.shape == (32, 64, 4)


def test_webp_texture_through_ext_texture_webp(tmp_path):
    doc, blob = skinned_triangle()
    Image.new("RGB", (8, 4), (10, 200, 30)).save(tmp_path / "skin.webp", "WEBP", lossless=True)
    doc = with_texture(doc, "skin.webp")
    doc["textures"] = [{"extensions": {"EXT_texture_webp": {"source": 0}}}]
    doc["extensionsUsed"] = doc["extensionsRequired"] = ["EXT_texture_webp"]
    texture = load_avatar(write_gltf(tmp_path, doc, blob)).meshes[0].texture
    assert texture.shape == (4, 8, 4) and tuple(texture[0, 0]) == (10, 200, 30, 255)


# -- compressed glTF: EXT_meshopt_compression and KHR_mesh_quantization -----------------------
def test_meshopt_compressed_buffers_load_like_the_plain_file(tmp_path):
    import meshopt

    doc, blob = skinned_triangle()
    plain = load_avatar(write_gltf(tmp_path / "plain", doc, blob))
    arrays = [
        np.frombuffer(blob, np.uint8, view["byteLength"], view["byteOffset"])
        for view in doc["bufferViews"]
    ]
    compressed = b""
    for i, (view, raw) in enumerate(zip(doc["bufferViews"], arrays, strict=True)):
        if i == 3:  # the indices: triangles mode, 2-byte indices
            data = meshopt.encode_gltf_buffer(
                raw[:6].view(np.uint16).astype(np.uint32), "TRIANGLES"
            )
            ext = {"count": 3, "byteStride": 2, "mode": "TRIANGLES"}
            view["byteLength"] = 6
        else:
            stride = view["byteLength"] // doc["accessors"][i]["count"]
            data = meshopt.encode_gltf_buffer(raw.reshape(-1, stride), "ATTRIBUTES")
            ext = {
                "count": doc["accessors"][i]["count"],
                "byteStride": stride,
                "mode": "ATTRIBUTES",
            }
        ext.update(buffer=1, byteOffset=len(compressed), byteLength=len(data))
        compressed += data + b"\0" * (-len(data) % 4)
        view["extensions"] = {"EXT_meshopt_compression": ext}
    fallback = {
        "byteLength": len(blob),
        "extensions": {"EXT_meshopt_compression": {"fallback": True}},
    }
    (tmp_path / "packed").mkdir()
    (tmp_path / "packed" / "packed.bin").write_bytes(compressed)
    doc["buffers"] = [fallback, {"byteLength": len(compressed), "uri": "packed.bin"}]
    doc["extensionsUsed"] = doc["extensionsRequired"] = ["EXT_meshopt_compression"]
    path = tmp_path / "packed" / "hero.gltf"
    path.write_text(json.dumps(doc))
    packed = load_avatar(path)
    np.testing.assert_array_equal(packed.meshes[0].positions, plain.meshes[0].positions)
    np.testing.assert_array_equal(packed.meshes[0].indices, plain.meshes[0].indices)
    np.testing.assert_array_equal(packed.meshes[0].weights, plain.meshes[0].weights)
    # damaged compressed data is refused with a sentence
    (tmp_path / "packed" / "packed.bin").write_bytes(b"\xff" * len(compressed))
    assert "EXT_meshopt_compression" in refusal(path)


def test_quantized_positions_khr_mesh_quantization(tmp_path):
    doc, blob = skinned_triangle()
    quantized = np.array([[0, 0, 0, 0], [100, 0, 0, 0], [0, 100, 0, 0]], np.int16)  # padded rows
    view = {"buffer": 0, "byteOffset": len(blob), "byteLength": quantized.nbytes, "byteStride": 8}
    doc["bufferViews"].append(view)
    doc["accessors"][0] = {"bufferView": 6, "componentType": SHORT, "count": 3, "type": "VEC3"}
    doc["buffers"][0]["byteLength"] = len(blob) + quantized.nbytes
    doc["extensionsUsed"] = doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    avatar = load_avatar(write_gltf(tmp_path, doc, blob + quantized.tobytes()))
    np.testing.assert_array_equal(avatar.meshes[0].positions, quantized[:, :3])


# -- skeletons --------------------------------------------------------------------------------
def test_duplicate_joint_names_are_made_unique(tmp_path):
    doc, blob = skinned_triangle()
    doc["nodes"][1]["name"] = "Hips"
    assert load_avatar(write_gltf(tmp_path, doc, blob)).skeleton.names == ["Hips", "Hips_1"]


def test_too_many_skin_joints_are_refused(tmp_path, monkeypatch):
    monkeypatch.setattr("stickanimator.io.gltf_checks.MAX_JOINTS", 1)
    doc, blob = skinned_triangle()
    assert "more than 1 skin joints" in refusal(write_gltf(tmp_path, doc, blob))


# -- MD5 --------------------------------------------------------------------------------------
def write_md5(tmp_path, text: str):
    path = tmp_path / "hero.md5mesh"
    path.write_text(text, encoding="latin-1")
    return path


def test_md5_triangle_loads(tmp_path):
    avatar = load_avatar(write_md5(tmp_path, MD5_TRIANGLE))
    assert avatar.skeleton.names == ["origin", "spine"] and len(avatar.meshes[0].positions) == 3


@pytest.mark.timeout(60)
def test_md5_text_that_made_the_regexes_quadratic_is_read_in_linear_time(tmp_path):
    # 700 KB of unclosed blocks and numbers without their parentheses: >150 s before
    body = "joints {\n" + '"j" 0 ( 1 1 1 ) ( 0 0 \n' * 30_000
    message = refusal(write_md5(tmp_path, "MD5Version 10\n" + body))
    assert "line 3" in message
    text = "MD5Version 10\n" + "mesh {\n vert 0 ( 0 0 ) 0 1\n" * 25_000
    assert load_avatar(write_md5(tmp_path, MD5_TRIANGLE + text)) is not None


@pytest.mark.parametrize(
    "old, new, words",
    [
        ("vert 2 ( 0.0 1.0 ) 2 2", "vert 2 ( 0.0 1.0 ) 2 5000000", "missing vertex or weight"),
        ("vert 2 ( 0.0 1.0 ) 2 2", "vert 2 ( 0.0 1.0 ) 4 1", "missing vertex or weight"),
        ("vert 2 ( 0.0 1.0 ) 2 2", "vert 2 ( 0.0 1.0 ) -1 2", "missing vertex or weight"),
        ("tri 0 0 2 1", "tri 0 0 2 7", "missing vertex or weight"),
        ("weight 3 0 0.5", "weight 3 9 0.5", "joint that does not exist"),
        ("( 0.0 0.0 10.0 )", "( nan 0.0 10.0 )", "not finite"),
        ("vert 1 (", "vert 0 (", "missing or repeated"),
        ('"spine"\t0', '"spine"\t5', "before its parent"),
        ("MD5Version 10", "MD5Version 11", "version 10"),
    ],
)
def test_md5_counts_and_numbers_are_checked_against_the_lines_there(tmp_path, old, new, words):
    assert old in MD5_TRIANGLE
    assert words in refusal(write_md5(tmp_path, MD5_TRIANGLE.replace(old, new)))


# -- the error net: a reader bug is not a damaged file -----------------------------------------
def test_a_reader_bug_is_not_reported_as_a_damaged_file(tmp_path, monkeypatch):
    doc, blob = skinned_triangle()
    path = write_gltf(tmp_path, doc, blob)

    def broken(*_args, **_kwargs):
        raise KeyError("a bug")

    monkeypatch.setattr(gltf_io, "skeleton_from_nodes", broken)
    with pytest.raises(KeyError):
        load_avatar(path)


def test_library_warnings_go_to_the_log(tmp_path, caplog):
    # Pillow warns about a 100-million-pixel image when it opens it
    doc, blob = skinned_triangle()
    (tmp_path / "bomb.png").write_bytes(_png((10_000, 10_000)))
    path = write_gltf(tmp_path, with_texture(doc, "bomb.png"), blob)
    with caplog.at_level("INFO", logger="stickanimator.io"):
        refusal(path)  # pytest turns warnings into errors: none escapes the reader
    assert any("DecompressionBombWarning" in r.getMessage() for r in caplog.records)


def test_shown_escapes_terminal_controls():
    assert limits.shown("a\x1b[2Jb\u202e\x07\n") == "a\\x1b[2Jb\\u202e\\x07\\x0a"
    assert limits.shown("Gürtel…") == "Gürtel…"
    assert limits.shown("x" * 100, 10) == "x" * 9 + "…"


def test_escape_sequences_in_an_avatar_name_are_escaped(tmp_path):
    path = tmp_path / "evil\x1b]0;owned\x07.glb"
    path.write_bytes(b"glTF\x02\x00\x00\x00garbage")
    message = refusal(path)
    assert "\x1b" not in message and "\x07" not in message and "evil\\x1b]0;owned" in message


if sys.platform == "win32":  # pragma: no cover - FIFOs and symlinks are POSIX cases
    pytestmark = pytest.mark.skip("POSIX file kinds")
