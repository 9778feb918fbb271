"""Exports checked by the tools users open them in: the Khronos glTF validator, Blender
(headless) and a BVH parser from PyPI, and decoded GIF/MP4 frames. Each test skips cleanly
where its tool is absent; `.ci/run` installs them all."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from stickanimator.api import Animation
from stickanimator.cli_exports import posed_avatar
from stickanimator.io.bvh import read_bvh
from stickanimator.io.bvh_export import STICK_JOINTS, avatar_bvh, bvh_text, stick_bvh, write_bvh
from stickanimator.io.frames_export import avatar_section, dumps_frames, frames_document
from stickanimator.io.gltf_export import write_animated_gltf
from stickanimator.io.video_export import StickPainter, gif_durations, write_gif, write_mp4
from tests.conftest import asset

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "resources" / "examples" / "jumping-jacks.stick"
VALIDATOR = Path(__file__).with_name("validate_gltf.mjs")
PROBE = Path(__file__).with_name("blender_probe.py")
#: frames compared in Blender
CHECK_FRAMES = (0, 13, 27, 44, 59)


@pytest.fixture(scope="module")
def anim() -> Animation:
    return Animation.load(EXAMPLE)


@pytest.fixture(scope="module")
def posed(anim):
    return posed_avatar(anim)


def _validator_available() -> bool:
    if shutil.which("node") is None:
        return False
    probe = subprocess.run(
        [
            "node",
            "-e",
            'require(require("path").join(require("child_process").execSync("npm root -g").toString().trim(), "gltf-validator"))',
        ],
        capture_output=True,
        cwd="/",
    )
    return probe.returncode == 0


def validate(path: Path) -> dict:
    if not _validator_available():
        pytest.skip("gltf-validator (npm install -g gltf-validator) is not installed")
    done = subprocess.run(
        ["node", str(VALIDATOR), str(path)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)["issues"]


def _assert_valid(path: Path) -> None:
    issues = validate(path)
    bad = [m for m in issues["messages"] if m["severity"] <= 1]
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, bad[:5]


# -- GLB / glTF --------------------------------------------------------------------------------
def test_default_avatar_glb_is_valid_and_holds_the_animation(anim, posed, tmp_path):
    import pygltflib

    out = tmp_path / "jacks.glb"
    assert write_animated_gltf(out, posed.avatar, posed.motion, anim.settings.fps, "jacks")
    _assert_valid(out)
    gltf = pygltflib.GLTF2().load_binary(str(out))
    (animation,) = gltf.animations
    assert animation.name == "jacks"
    times = gltf.accessors[animation.samplers[0].input]
    assert times.count == anim.settings.duration_frames
    assert times.max[0] == pytest.approx((times.count - 1) / anim.settings.fps)
    paths = {(gltf.nodes[c.target.node].name, c.target.path) for c in animation.channels}
    moving = (
        np.abs(
            np.einsum(
                "fjk,jk->fj", posed.motion.local_rotations, posed.avatar.skeleton.rest_rotations
            )
        ).min(axis=0)
        < 1 - 1e-7
    )
    animated = {n for n, m in zip(posed.avatar.skeleton.names, moving, strict=True) if m}
    assert {n for n, p in paths if p == "rotation"} == animated
    assert ("Hips", "translation") in paths
    # continuous quaternions: no sign flip between neighbouring frames
    blob = gltf.binary_blob()
    for channel in animation.channels:
        if channel.target.path != "rotation":
            continue
        acc = gltf.accessors[animation.samplers[channel.sampler].output]
        view = gltf.bufferViews[acc.bufferView]
        q = np.frombuffer(blob, np.float32, acc.count * 4, view.byteOffset).reshape(-1, 4)
        assert np.all(np.einsum("fk,fk->f", q[1:], q[:-1]) > 0)


def test_gltf_with_embedded_data_is_valid(anim, posed, tmp_path):
    out = tmp_path / "jacks.gltf"
    write_animated_gltf(out, posed.avatar, posed.motion, anim.settings.fps, "jacks")
    _assert_valid(out)


@pytest.mark.assets
@pytest.mark.parametrize(
    "rig",
    [
        ("gltf", "cesium_man_2017_unnamed.glb"),  # textured
        ("gltf", "rigged_figure.glb"),
        ("vrm", "cryptovoxels.vrm"),
    ],
)
def test_real_rigs_export_valid_glb_that_loads_back(anim, rig, tmp_path):
    from stickanimator.io.avatar import load_humanoid

    posed = posed_avatar(anim, asset(*rig))
    out = tmp_path / "rig.glb"
    write_animated_gltf(out, posed.avatar, posed.motion, anim.settings.fps, "jacks")
    _assert_valid(out)
    back, _ = load_humanoid(out)
    assert back.skeleton.names == posed.avatar.skeleton.names
    assert back.vertex_count == posed.avatar.vertex_count
    assert sum(m.texture is not None for m in back.meshes) == sum(
        m.texture is not None for m in posed.avatar.meshes
    )


def test_cancelled_glb_writes_nothing(anim, posed, tmp_path):
    out = tmp_path / "x.glb"
    assert not write_animated_gltf(
        out, posed.avatar, posed.motion, 30, "x", progress=lambda f: f < 0.5
    )
    assert not out.exists()


# -- BVH ---------------------------------------------------------------------------------------
def test_avatar_bvh_reproduces_the_avatar_motion(anim, posed, tmp_path):
    out = tmp_path / "avatar.bvh"
    write_bvh(out, avatar_bvh(posed.avatar.skeleton, posed.motion, anim.settings.fps))
    text = out.read_text()
    assert "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" in text
    back = read_bvh(out)
    assert back.frame_count == anim.settings.duration_frames
    assert back.frame_time == pytest.approx(1 / anim.settings.fps)
    names = posed.avatar.skeleton.names
    got = back.world_positions()[:, [back.index(n) for n in names]]
    assert np.abs(got - posed.motion.world_positions).max() < 1e-4


def test_stick_bvh_reproduces_the_lifted_figure(anim, tmp_path):
    s3 = anim.stick3d()
    out = tmp_path / "stick.bvh"
    write_bvh(out, stick_bvh(s3, anim.settings.fps))
    back = read_bvh(out)
    got = back.world_positions()[:, [back.index(n) for n, _, _ in STICK_JOINTS]]
    want = np.stack([s3[:, part, point] for _, (part, point), _ in STICK_JOINTS], axis=1)
    assert np.abs(got - want).max() < 1e-3


def test_stick_bvh_keeps_undrawn_parts_at_rest(anim):
    s3 = anim.stick3d().copy()
    s3[:, 2] = np.nan  # no right arm
    text = bvh_text(stick_bvh(s3, 30))
    assert "nan" not in text.lower()


@pytest.mark.parametrize("kind", ["avatar", "stick"])
def test_a_pypi_bvh_parser_reads_our_files_back(anim, posed, kind, tmp_path):
    bvh = pytest.importorskip("bvh")
    data = (
        avatar_bvh(posed.avatar.skeleton, posed.motion, 30)
        if kind == "avatar"
        else stick_bvh(anim.stick3d(), 30)
    )
    out = tmp_path / f"{kind}.bvh"
    write_bvh(out, data)
    tree = bvh.Bvh(out.read_text())
    assert tree.get_joints_names() == data.names
    assert tree.nframes == anim.settings.duration_frames
    assert tree.frame_time == pytest.approx(1 / 30, abs=1e-6)
    ours = read_bvh(out)
    col = 0
    for j, name in enumerate(ours.names):
        chans = ours.channels[j]
        if not chans:
            continue
        assert tree.joint_channels(name) == chans
        theirs = np.array(tree.frames_joint_channels(name, chans), dtype=float)
        np.testing.assert_allclose(theirs, ours.motion[:, col : col + len(chans)], atol=1e-6)
        col += len(chans)


# -- Blender -----------------------------------------------------------------------------------
def _blender(kind: str, path: Path, fps: int, first: int, names: list[str]) -> dict:
    exe = shutil.which("blender")
    if exe is None:
        pytest.skip("Blender is not installed (apt install blender python3-numpy)")
    done = subprocess.run(
        [
            exe,
            "--background",
            "--factory-startup",
            "--python",
            str(PROBE),
            "--",
            kind,
            str(path),
            str(fps),
            str(first),
            ",".join(map(str, CHECK_FRAMES)),
            ",".join(names),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    line = next((x for x in done.stdout.splitlines() if x.startswith("PROBE ")), None)
    assert line is not None, done.stdout[-2000:] + done.stderr[-2000:]
    return json.loads(line[len("PROBE ") :])


def _to_blender(points: np.ndarray) -> np.ndarray:
    """Y-up glTF/BVH axes -> Blender's Z-up (both importers: x, -z, y)."""
    return np.stack([points[..., 0], -points[..., 2], points[..., 1]], axis=-1)


def _frames_export(anim, tmp_path, avatar_path=None) -> dict:
    posed = posed_avatar(anim, avatar_path)
    doc = frames_document(
        anim.settings.fps,
        anim.frames2d(),
        anim.stick3d(),
        None,
        avatar_section(posed.avatar, posed.motion, posed.mapping),
    )
    return json.loads(dumps_frames(doc))


def _extremities(frames: dict) -> tuple[list[str], np.ndarray, float]:
    av = frames["avatar"]
    m = av["mapping"]
    names = [m["left_arm"][-1], m["right_arm"][-1], m["left_leg"][-1], m["right_leg"][-1]]
    names.append(m["head"][0])
    w = np.array(av["world_positions"])
    idx = [av["joints"].index(n) for n in names]
    height = float(np.ptp(w[0][:, 1]))
    return names, w[:, idx], height


def _assert_blender_agrees(probe: dict, names, want: np.ndarray, height: float, frames: int):
    assert probe["frame_end"] - probe["frame_start"] + 1 == frames
    for f in CHECK_FRAMES:
        got = np.array([probe["positions"][str(f)][n] for n in names])
        err = np.linalg.norm(got - _to_blender(want[f]), axis=1).max()
        assert err < 0.01 * height, (f, err, height)


@pytest.mark.parametrize(
    "rig", [None, ("gltf", "cesium_man_2017_unnamed.glb"), ("vrm", "cryptovoxels.vrm")]
)
def test_blender_imports_the_glb_with_the_frames_export_motion(anim, tmp_path, rig):
    avatar_path = asset(*rig) if rig else None
    frames = _frames_export(anim, tmp_path, avatar_path)
    names, want, height = _extremities(frames)
    posed = posed_avatar(anim, avatar_path)
    out = tmp_path / "jacks.glb"
    write_animated_gltf(out, posed.avatar, posed.motion, anim.settings.fps, "jacks")
    probe = _blender("glb", out, anim.settings.fps, 0, names)
    assert probe["frame_start"] == 0
    _assert_blender_agrees(probe, names, want, height, frames["frame_count"])


@pytest.mark.parametrize("rig", [None, ("gltf", "cesium_man_2017_unnamed.glb")])
def test_blender_imports_the_avatar_bvh(anim, tmp_path, rig):
    avatar_path = asset(*rig) if rig else None
    frames = _frames_export(anim, tmp_path, avatar_path)
    names, want, height = _extremities(frames)
    posed = posed_avatar(anim, avatar_path)
    out = tmp_path / "avatar.bvh"
    write_bvh(out, avatar_bvh(posed.avatar.skeleton, posed.motion, anim.settings.fps))
    probe = _blender("bvh", out, anim.settings.fps, 1, names)
    assert probe["fps"] == anim.settings.fps
    _assert_blender_agrees(probe, names, want, height, frames["frame_count"])


def test_blender_imports_the_stick_figure_bvh(anim, tmp_path):
    frames = _frames_export(anim, tmp_path)
    s3 = np.array(frames["stick3d"])
    # hands and feet are the limbs' last points; the head sits on the neck (torso point 0)
    names = ["LeftHand", "RightHand", "LeftFoot", "RightFoot", "Neck"]
    want = s3[:, [1, 2, 3, 4, 0], [4, 4, 4, 4, 0]]
    height = float(np.ptp(s3[0][..., 1]))
    out = tmp_path / "stick.bvh"
    write_bvh(out, stick_bvh(anim.stick3d(), anim.settings.fps))
    probe = _blender("bvh", out, anim.settings.fps, 1, names)
    _assert_blender_agrees(probe, names, want, height, frames["frame_count"])


# -- GIF / MP4 ---------------------------------------------------------------------------------
def _painter(anim, size, mode="RGB") -> StickPainter:
    f2 = anim.frames2d()
    return StickPainter(f2.parts, f2.head_center, f2.head_radius, f2.eyes, size, mode)


def _ink(rgb: np.ndarray) -> np.ndarray:
    return rgb.min(axis=2) < 128


def test_gif_has_every_frame_at_the_project_fps_and_shows_the_figure(anim, tmp_path):
    from PIL import Image, ImageSequence

    out = tmp_path / "jacks.gif"
    painter = _painter(anim, (240, 180))
    assert write_gif(out, painter.frames(), painter.frame_count, anim.settings.fps)
    with Image.open(out) as gif:
        frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(gif)]
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
    assert len(frames) == anim.settings.duration_frames
    assert np.mean(durations) == pytest.approx(1000 / anim.settings.fps, abs=0.5)
    for k in (0, 15, 30):
        expected = _ink(np.asarray(painter.draw(k)))
        got = _ink(frames[k])
        assert expected.sum() > 200
        assert (got & expected).sum() / expected.sum() > 0.95
    # the figure moves: the arms go up in a jumping jack
    assert (_ink(frames[0]) ^ _ink(frames[15])).sum() > 100


def test_gif_frames_decode_to_the_pictures_with_holds_kept_and_the_old_file_kept_on_cancel(
    tmp_path,
):
    """Every GIF frame decodes to its picture's colours exactly, a held pose keeps all its
    frames, and a cancelled export leaves the file that was there."""
    from PIL import Image, ImageDraw, ImageSequence

    def picture(x: int) -> Image.Image:
        img = Image.new("RGB", (64, 48), (255, 255, 255))
        ImageDraw.Draw(img).ellipse((x, 10, x + 12, 22), fill=(170, 40, 40), outline=(20, 20, 24))
        return img

    xs = [0, 8, 8, 8, 16, 40, 40]  # frames 1-3 hold, then a jump, then a hold
    pictures = [picture(x) for x in xs]
    out = tmp_path / "moves.gif"
    assert write_gif(out, iter(pictures), len(pictures), 30)
    with Image.open(out) as gif:
        got = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(gif)]
    assert len(got) == len(pictures)
    for want, frame in zip(pictures, got, strict=True):
        assert np.array_equal(np.asarray(want), frame)

    before = out.read_bytes()
    assert not write_gif(out, iter(pictures), len(pictures), 30, progress=lambda f: f < 0.5)
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["moves.gif"]


def test_gif_durations_keep_the_clock():
    d = gif_durations(300, 30)
    assert sum(d) == 10_000 and set(d) <= {30, 40}


@pytest.mark.parametrize("fps", [51, 60, 120, 240])
def test_a_fast_project_gif_has_no_frame_viewers_slow_down(fps, tmp_path):
    """Browsers play a GIF frame of 0 or 10 ms as 100 ms: a 60 fps project's GIF had every
    third frame at 10 ms (a 120 fps one frames of 0 ms) and played in stutters, several times
    too slow. Every frame now lasts 20 ms or more and the clock still holds."""
    from PIL import Image

    count = 3 * fps  # three seconds
    d = gif_durations(count, fps)
    assert len(d) == count and sum(d) == 3000
    assert min(x for x in d if x) >= 20 and d[0] > 0
    pictures = [Image.new("RGB", (32, 24), (255, 255 * (k % 2), 255)) for k in range(count)]
    out = tmp_path / "fast.gif"
    assert write_gif(out, iter(pictures), count, fps)
    with Image.open(out) as gif:
        written = []
        for k in range(gif.n_frames):
            gif.seek(k)
            written.append(gif.info["duration"])
    assert min(written) >= 20 and sum(written) == 3000


def test_mp4_is_h264_with_every_frame_at_the_fps_and_shows_the_figure(anim, tmp_path):
    av = pytest.importorskip("av")
    out = tmp_path / "jacks.mp4"
    painter = _painter(anim, (320, 240), "YCbCr")
    assert write_mp4(out, painter.frames(), painter.frame_count, anim.settings.fps)
    with av.open(str(out)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        assert stream.average_rate == anim.settings.fps
        decoded = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    assert len(decoded) == anim.settings.duration_frames
    rgb = _painter(anim, (320, 240))
    for k in (0, 15, 30):
        expected = _ink(np.asarray(rgb.draw(k)))
        got = _ink(decoded[k])
        assert (got & expected).sum() / expected.sum() > 0.8
        assert (got & ~expected).sum() < 0.2 * expected.sum()


def test_mp4_refuses_odd_sides(anim, tmp_path):
    pytest.importorskip("av")
    painter = _painter(anim, (321, 240))
    with pytest.raises(ValueError, match="even"):
        write_mp4(tmp_path / "x.mp4", painter.frames(), painter.frame_count, 30)
    assert not (tmp_path / "x.mp4").exists()


# -- frames JSON -------------------------------------------------------------------------------
def test_streamed_frames_json_equals_the_plain_document(anim, posed):
    f2, s3 = anim.frames2d(), anim.stick3d()
    doc = frames_document(
        30, f2, s3, slice(5, 25), avatar_section(posed.avatar, posed.motion, posed.mapping)
    )
    loaded = json.loads(dumps_frames(doc))
    assert loaded["frame_count"] == 20 and loaded["first_frame"] == 5
    np.testing.assert_allclose(np.array(loaded["stick3d"]), np.round(s3[5:25], 6))
    np.testing.assert_allclose(np.array(loaded["stick2d"]), np.round(f2.parts[5:25], 6))
    w = np.array(loaded["avatar"]["world_positions"])
    np.testing.assert_allclose(w, np.round(posed.motion.world_positions, 7))


def test_undrawn_parts_are_null_in_the_frames_json(anim):
    f2 = anim.frames2d()
    s3 = anim.stick3d().copy()
    s3[:, 3] = np.nan
    loaded = json.loads(dumps_frames(frames_document(30, f2, s3)))
    assert loaded["stick3d"][0][3][0] == [None, None, None]


def test_a_skeleton_with_two_roots_exports_valid_glb_and_one_rooted_bvh(tmp_path):
    import dataclasses

    from stickanimator.core.retarget import AvatarMotion
    from stickanimator.core.skeleton import Avatar, Skeleton
    from stickanimator.io.avatar import default_avatar, load_humanoid

    base, _ = load_humanoid(default_avatar())
    sk = base.skeleton
    two = Skeleton(
        names=[*sk.names, "Prop"],
        parents=np.append(sk.parents, -1),
        rest_translations=np.vstack([sk.rest_translations, [0.5, 0.0, 0.0]]),
        rest_rotations=np.vstack([sk.rest_rotations, [0.0, 0.0, 0.0, 1.0]]),
        rest_scales=np.vstack([sk.rest_scales, [1.0, 1.0, 1.0]]),
    )
    meshes = [
        dataclasses.replace(m, inverse_bind=np.concatenate([m.inverse_bind, np.eye(4)[None]]))
        for m in base.meshes
    ]
    avatar = Avatar(name="two", source="two", skeleton=two, meshes=meshes)
    q = np.tile(two.rest_rotations, (4, 1, 1))
    root = np.linspace([0, 0, 0], [0.3, 0, 0], 4)
    motion = AvatarMotion(q, root, two.world_matrices(q, root))
    out = tmp_path / "two.glb"
    write_animated_gltf(out, avatar, motion, 30, "two")
    _assert_valid(out)
    bvh_file = tmp_path / "two.bvh"
    write_bvh(bvh_file, avatar_bvh(two, motion, 30))
    back = read_bvh(bvh_file)
    assert back.names[0] == "Root" and list(back.parents).count(-1) == 1
    got = back.world_positions()[:, [back.index(n) for n in two.names]]
    assert np.abs(got - motion.world_positions).max() < 1e-5
