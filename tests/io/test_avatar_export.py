"""The avatar part of the frames export and `stickanimator inspect`, end to end on the
shipped example projects (real strokes, real lifting)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stickanimator.io.avatar import AvatarError, load_humanoid
from stickanimator.resources import resource_path
from tests.conftest import asset
from tests.io.avatar_poses import pose_errors

api = pytest.importorskip("stickanimator.api")
EXAMPLES = ["wave.stick", "jumping-jacks.stick"]


def frames_avatar_section(animation, avatar_path=None, frames=slice(None)) -> dict:
    """The export's avatar part as the CLI builds it: a session of its own, --avatar used
    as given."""
    session = api.Animation(animation.project, animation.path).avatar_session
    if avatar_path is not None:
        session.use_file(avatar_path)
    section = session.frames_section(frames)
    assert section is not None
    return section


@pytest.fixture(scope="module", params=EXAMPLES)
def animation(request):
    path = resource_path("examples", request.param)
    if not path.exists():
        pytest.skip(f"example {request.param} not shipped")
    return api.Animation.load(path)


@pytest.mark.parametrize(
    "avatar_file",
    [None, ("gltf", "kaykit_mannequin", "manny_med_mod.gltf"), ("md5", "bob", "Bob.md5mesh")],
)
def test_lifted_example_frames_are_what_you_see(animation, avatar_file):
    stick3d = animation.stick3d()
    path = None if avatar_file is None else asset(*avatar_file)
    section = frames_avatar_section(animation, path)
    avatar, mapping = (
        load_humanoid(path) if path else load_humanoid(resource_path("avatars", "default.glb"))
    )
    world = np.array(section["world_positions"])
    drawn = np.isfinite(stick3d).all(axis=(1, 2, 3))
    assert drawn.sum() > 10
    rest = avatar.skeleton.rest_world_positions()
    front, bones = [], []
    for f in np.flatnonzero(drawn):
        a, b = pose_errors(rest, mapping, world[f], stick3d[f])
        front += a
        bones += b
    for errors in (front, bones):
        assert np.median(errors) <= 3.0 and np.percentile(errors, 95) <= 10.0


def test_a_frame_range_exports_the_same_poses(animation):
    full = frames_avatar_section(animation)
    part = frames_avatar_section(animation, None, slice(10, 20))
    for key in ("local_rotations", "root_translation", "world_positions"):
        np.testing.assert_allclose(np.array(part[key]), np.array(full[key])[10:20], atol=2e-7)
    assert json.loads(json.dumps(full, allow_nan=False))["source"] == "default"


def test_root_motion_setting_is_honoured(animation):
    animation.set_settings(root_motion=False)
    try:
        still = frames_avatar_section(animation)
    finally:
        animation.set_settings(root_motion=True)
    assert np.all(np.array(still["root_translation"]) == 0)


def test_a_refused_avatar_raises_avatar_error(animation):
    with pytest.raises(AvatarError, match="Fox.glb is not a humanoid"):
        frames_avatar_section(animation, asset("gltf", "Fox.glb"))


def test_cli_inspect(capsys):
    cli = pytest.importorskip("stickanimator.cli")
    assert cli.main(["inspect", str(resource_path("avatars", "default.glb")), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["mapping"]["left_arm"] == ["LeftUpperArm", "LeftLowerArm", "LeftHand"]
    assert cli.main(["inspect", str(asset("gltf", "SimpleSkin.gltf"))]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "SimpleSkin.gltf is not a humanoid" in err
