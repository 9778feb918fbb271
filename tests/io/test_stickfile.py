"""The .stick v1 reader and writer: round trips, refusals with one sentence, atomic saves."""

from __future__ import annotations

import json
import os
import types
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from stickanimator.core.pose import PART_NAMES, Pose
from stickanimator.core.project import AvatarRef, Project, Settings
from stickanimator.io import stickfile
from stickanimator.io.stickfile import (
    StickFileError,
    backup_path,
    dumps_project,
    loads_project,
    read_project,
    resolve_avatar_path,
    write_project,
)


def full_pose(seed: int = 0) -> Pose:
    rng = np.random.default_rng(seed)
    pose = Pose(
        head_center=rng.normal(0, 50, 2),
        head_radius=float(rng.uniform(5, 40)),
        eyes=rng.uniform(-1, 1, 2),
    )
    for name in PART_NAMES:
        pose = pose.with_part(name, rng.normal(0, 100, (5, 2)))
    depth = rng.integers(-1, 2, (5, 4))
    return pose.replace(depth=depth)


def sample_project() -> Project:
    keys = {
        0: full_pose(0),
        17: full_pose(1),
        5: Pose().with_part("torso", np.c_[np.zeros(5), np.linspace(95, 0, 5)]),
    }
    return Project(
        settings=Settings(
            fps=24,
            duration_frames=90,
            interpolation="linear",
            proportions="child",
            root_motion=False,
        ),
        avatar=AvatarRef("avatars/hero.glb", {"left_arm": ["UpperArm.L", "LowerArm.L", "Hand.L"]}),
        keys=keys,
        extra={"notes": {"by": "someone", "list": [1, 2.5, None, "ü"]}, "a_later_feature": True},
    )


def assert_same(a: Project, b: Project) -> None:
    assert a.settings == b.settings
    assert a.avatar == b.avatar
    assert sorted(a.keys) == sorted(b.keys)
    for frame in a.keys:
        assert a.keys[frame] == b.keys[frame], frame
    assert a.extra == b.extra


def sentence(error: StickFileError) -> str:
    text = str(error)
    assert text and "\n" not in text and "Traceback" not in text
    assert text.count(". ") == 0, text  # one sentence
    return text


# -- round trips ------------------------------------------------------------------------------
def test_round_trip_exact():
    project = sample_project()
    text = dumps_project(project)
    again = loads_project(text)
    assert_same(project, again)
    assert dumps_project(again) == text


def test_round_trip_file(tmp_path):
    project = sample_project()
    path = tmp_path / "walk.stick"
    write_project(project, path)
    assert_same(project, read_project(path))
    assert path.read_text(encoding="utf-8") == dumps_project(project)


def test_empty_project_round_trip():
    text = dumps_project(Project())
    assert_same(Project(), loads_project(text))
    assert json.loads(text)["keyframes"] == []


def test_output_is_deterministic_and_sorted():
    a = sample_project()
    b = Project(a.settings, a.avatar, dict(reversed(list(a.keys.items()))), dict(a.extra))
    assert dumps_project(a) == dumps_project(b)
    frames = [k["frame"] for k in json.loads(dumps_project(a))["keyframes"]]
    assert frames == sorted(frames)


def test_output_validates_against_the_shipped_schema():
    raw = json.loads(dumps_project(sample_project()))
    jsonschema.Draft202012Validator.check_schema(stickfile.schema())
    jsonschema.validate(raw, stickfile.schema())


def test_undrawn_parts_are_omitted_and_read_back_as_undrawn():
    pose = Pose().with_part("left_leg", np.ones((5, 2)))
    raw = json.loads(dumps_project(Project(keys={3: pose})))
    assert list(raw["keyframes"][0]["parts"]) == ["left_leg"]
    back = loads_project(json.dumps(raw)).keys[3]
    assert back.drawn.tolist() == [False, False, False, True, False]


def test_conventions_example_reads():
    points = [[0.0, 95.0], [0.0, 75.0], [0.0, 55.0], [0.0, 35.0], [0.0, 15.0]]
    raw = {
        "format": "stickanimator",
        "version": 1,
        "settings": {
            "fps": 30,
            "duration_frames": 180,
            "interpolation": "spline",
            "proportions": "adult",
            "root_motion": True,
        },
        "avatar": {"path": "avatars/hero.glb", "mapping": {}},
        "keyframes": [
            {
                "frame": 0,
                "head": {"center": [0.0, 120.0], "radius": 25.0, "eyes": [0.0, 0.0]},
                "parts": {name: points for name in PART_NAMES},
                "depth": {name: [0, 0, 0, 0] for name in PART_NAMES},
            }
        ],
    }
    project = loads_project(json.dumps(raw).encode())
    assert project.keys[0].is_complete
    assert project.avatar == AvatarRef("avatars/hero.glb", {})


def test_optional_fields_default():
    raw = json.loads(dumps_project(sample_project()))
    del raw["keyframes"][0]["depth"]
    del raw["keyframes"][0]["head"]["eyes"]
    del raw["avatar"]["mapping"]
    project = loads_project(json.dumps(raw))
    assert not project.keys[0].depth.any()
    assert project.keys[0].eyes.tolist() == [0.0, 0.0]
    assert project.avatar.mapping == {}


def test_bom_and_integral_numbers_accepted():
    raw = json.loads(dumps_project(sample_project()))
    raw["settings"]["fps"] = 24.0
    raw["keyframes"][0]["frame"] = 0.0
    project = loads_project(b"\xef\xbb\xbf" + json.dumps(raw).encode())
    assert project.settings.fps == 24 and isinstance(project.settings.fps, int)
    assert 0 in project.keys


def test_unknown_top_level_keys_are_kept_in_order():
    raw = json.loads(dumps_project(Project()))
    raw["zebra"] = [1, {"x": 2}]
    raw["apple"] = "kept"
    project = loads_project(json.dumps(raw))
    assert list(project.extra) == ["zebra", "apple"]
    again = json.loads(dumps_project(project))
    assert again["zebra"] == [1, {"x": 2}] and again["apple"] == "kept"


def test_resolve_avatar_path(tmp_path):
    assert resolve_avatar_path(None, tmp_path / "a.stick") is None
    assert (
        resolve_avatar_path(AvatarRef("x/hero.glb"), tmp_path / "a.stick")
        == tmp_path / "x/hero.glb"
    )
    absolute = str(tmp_path / "abs.glb")
    assert resolve_avatar_path(AvatarRef(absolute), tmp_path / "a.stick") == Path(absolute)


# -- refusals ---------------------------------------------------------------------------------
def good_raw() -> dict:
    return json.loads(dumps_project(sample_project()))


def refuse(data) -> StickFileError:
    if isinstance(data, dict):
        data = json.dumps(data)
    with pytest.raises(StickFileError) as info:
        loads_project(data)
    sentence(info.value)
    return info.value


@pytest.mark.parametrize(
    "data, expected",
    [
        (b"", "the file is empty"),
        ("   \n", "the file is empty"),
        ("hello", "is not valid JSON"),
        (b"\x00\xff\x13\x99garbage", "not UTF-8"),
        (b"PK\x03\x04\x14\x00\x00\x00", "is not valid JSON"),
        ("[1, 2]", "must hold one JSON object, found a list"),
        ("42", "found the number 42"),
        ('{"version": 1}', '"format" is missing'),
        ('{"format": "blender", "version": 1}', 'format must be "stickanimator", found "blender"'),
        ('{"format": "stickanimator"}', "version is missing"),
        (
            '{"format": "stickanimator", "version": "1"}',
            'version must be a whole number, found "1"',
        ),
        ('{"format": "stickanimator", "version": 0}', "version must be from 1 to 2, found 0"),
        ('{"format": "stickanimator", "version": 1.5}', "version must be a whole number"),
        ('{"format": "stickanimator", "version": 1, "version": 1}', '"version" appears twice'),
        ("[" * 100000, "nested too deeply"),
    ],
)
def test_not_a_project(data, expected):
    assert expected in str(refuse(data))


def test_newer_version_refused_before_anything_else():
    raw = {"format": "stickanimator", "version": 3, "settings": "a new layout"}
    error = refuse(raw)
    assert (
        str(error)
        == "the file was written by a newer StickAnimator (version 3); this one reads version 2"
    )
    assert error.field == "version"


def test_truncated_file_at_every_length():
    text = dumps_project(sample_project())
    for end in range(0, len(text) - 1, 37):
        refuse(text[:end])


def edit(fn) -> str:
    raw = good_raw()
    fn(raw)
    return str(refuse(raw))


def test_wrong_point_count_names_the_part():
    def drop(raw):
        raw["keyframes"][2]["parts"]["left_arm"].pop()

    assert edit(drop) == "keyframes[2].parts.left_arm must have 5 points, found 4"


def test_wrong_types_name_the_field():
    def fps(raw):
        raw["settings"]["fps"] = "thirty"

    def radius(raw):
        raw["keyframes"][0]["head"]["radius"] = [1]

    def point(raw):
        raw["keyframes"][0]["parts"]["torso"][1] = [1.0, "2"]

    def keyframes(raw):
        raw["keyframes"] = {"0": {}}

    def root_motion(raw):
        raw["settings"]["root_motion"] = 1

    assert edit(fps) == 'settings.fps must be a whole number, found the text "thirty"'
    assert edit(radius) == "keyframes[0].head.radius must be a number, found a list of 1"
    assert edit(point) == 'keyframes[0].parts.torso[1][1] must be a number, found the text "2"'
    assert edit(keyframes) == "keyframes must be a list, found an object"
    assert edit(root_motion) == "settings.root_motion must be true or false, found the number 1"


def test_values_out_of_range():
    def fps(raw):
        raw["settings"]["fps"] = 0

    def interp(raw):
        raw["settings"]["interpolation"] = "cubic"

    def eyes(raw):
        raw["keyframes"][1]["head"]["eyes"] = [0.0, 1.5]

    def depth(raw):
        raw["keyframes"][0]["depth"]["torso"][2] = 2

    def radius(raw):
        raw["keyframes"][0]["head"]["radius"] = 0

    def frame(raw):
        raw["keyframes"][0]["frame"] = -1

    assert edit(fps) == "settings.fps must be at least 1, found 0"
    assert (
        edit(interp)
        == 'settings.interpolation must be one of "spline", "linear", "bspline", found "cubic"'
    )
    assert edit(eyes) == "keyframes[1].head.eyes[1] must be at most 1, found 1.5"
    assert edit(depth) == "keyframes[0].depth.torso[2] must be one of -1, 0, 1, found the number 2"
    assert edit(radius) == "keyframes[0].head.radius must be more than 0, found 0"
    assert edit(frame) == "keyframes[0].frame must be at least 0, found -1"


def test_missing_fields():
    def settings(raw):
        del raw["settings"]

    def head(raw):
        del raw["keyframes"][1]["head"]

    def fps(raw):
        del raw["settings"]["fps"]

    assert edit(settings) == 'the project is missing "settings"'
    assert edit(head) == 'keyframes[1] is missing "head"'
    assert edit(fps) == 'settings is missing "fps"'


def test_nested_unknown_keys_are_refused_not_dropped():
    def key(raw):
        raw["keyframes"][0]["tempo"] = 3

    def setting(raw):
        raw["settings"]["loop"] = True

    def part(raw):
        raw["keyframes"][0]["parts"]["tail"] = raw["keyframes"][0]["parts"]["torso"]

    assert edit(key) == 'keyframes[0] has an unknown field "tempo"'
    assert edit(setting) == 'settings has an unknown setting "loop"'
    assert edit(part) == 'keyframes[0].parts has an unknown part "tail"'


def test_non_finite_numbers_refused():
    text = dumps_project(sample_project())
    for bad in ("NaN", "Infinity", "-Infinity", "1e999", "-1e400"):
        message = str(refuse(text.replace("25.0", bad, 1)))
        assert "NaN" in message or "Infinity" in message or "too large" in message


def test_duplicate_and_out_of_range_frames():
    def dup(raw):
        raw["keyframes"][2]["frame"] = 0

    def late(raw):
        raw["keyframes"][1]["frame"] = 90

    assert edit(dup) == "keyframes[2].frame is 0, a frame keyframes[0] already uses"
    assert (
        edit(late) == "keyframes[1].frame must be less than settings.duration_frames (90), found 90"
    )


def test_huge_integer_and_deep_extra():
    assert "cannot be read" in str(
        refuse('{"format": "stickanimator", "version": ' + "9" * 5000 + "}")
    )
    raw = good_raw()
    raw["deep"] = json.loads("[" * 100 + "]" * 100)
    assert str(refuse(raw)) == "deep is nested more than 64 levels deep"


def test_oversized_input_refused(monkeypatch):
    monkeypatch.setattr(stickfile, "MAX_FILE_BYTES", 100)
    assert "too large" in str(refuse(b" " * 101))


def test_read_project_unreadable(tmp_path):
    with pytest.raises(StickFileError) as info:
        read_project(tmp_path / "missing.stick")
    assert sentence(info.value) == "the file does not exist"
    assert info.value.path == tmp_path / "missing.stick"


def test_read_project_sets_path_on_errors(tmp_path):
    path = tmp_path / "bad.stick"
    path.write_text("{", encoding="utf-8")
    with pytest.raises(StickFileError) as info:
        read_project(path)
    assert info.value.path == path


def test_stickfile_error_is_value_error():
    assert issubclass(StickFileError, ValueError)


def test_writer_refuses_unwritable_extra():
    project = Project(extra={"bad": float("nan")})
    with pytest.raises(ValueError):
        dumps_project(project)
    with pytest.raises(ValueError):
        dumps_project(Project(extra={"version": 3}))


# -- atomic saves -----------------------------------------------------------------------------
def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_save_keeps_backup(tmp_path):
    path = tmp_path / "p.stick"
    first, second = sample_project(), Project()
    write_project(first, path)
    assert not backup_path(path).exists()
    write_project(second, path)
    assert backup_path(path).name == "p.stick.bak"
    assert_same(read_project(backup_path(path)), first)
    assert_same(read_project(path), second)
    write_project(first, path, backup=False)
    assert_same(read_project(backup_path(path)), first)  # untouched without backup
    assert leftovers(tmp_path) == []


def test_save_keeps_permissions(tmp_path):
    path = tmp_path / "p.stick"
    write_project(Project(), path)
    os.chmod(path, 0o640)
    write_project(sample_project(), path)
    assert os.stat(path).st_mode & 0o777 == 0o640


def test_save_through_symlink_replaces_target(tmp_path):
    target = tmp_path / "real.stick"
    link = tmp_path / "link.stick"
    write_project(Project(), target)
    link.symlink_to(target)
    write_project(sample_project(), link)
    assert link.is_symlink()
    assert_same(read_project(target), sample_project())


class FailingOs(types.SimpleNamespace):
    """`os` as stickfile sees it, with one call made to fail on its n-th use."""

    def __init__(self, name: str, fail_at: int):
        super().__init__()
        self._name, self._fail_at, self.calls = name, fail_at, 0

    def __getattr__(self, attr):
        real = getattr(os, attr)
        if attr != self._name:
            return real

        def call(*args, **kwargs):
            self.calls += 1
            if self.calls == self._fail_at:
                if attr == "write":  # a partial write first, then the disk gives up
                    os.write(args[0], bytes(args[1])[: len(args[1]) // 2])
                raise OSError(28, "No space left on device")
            return real(*args, **kwargs)

        return call


def count_calls(monkeypatch, tmp_path, name: str) -> int:
    """How many times one save over an existing (different) file calls `os.<name>`."""
    write_project(Project(), tmp_path / "probe.stick")
    probe = FailingOs(name, fail_at=-1)
    monkeypatch.setattr(stickfile, "os", probe)
    write_project(sample_project(), tmp_path / "probe.stick")
    monkeypatch.setattr(stickfile, "os", os)
    (tmp_path / "probe.stick").unlink()
    backup_path(tmp_path / "probe.stick").unlink()
    return probe.calls


@pytest.mark.parametrize("name", ["write", "fsync", "replace", "link", "open", "close"])
def test_interrupted_save_leaves_previous_file(monkeypatch, tmp_path, name):
    monkeypatch.setattr(stickfile, "_CHUNK_SIZE", 512)  # many writes per save
    calls = count_calls(monkeypatch, tmp_path, name)
    assert calls >= 1
    path = tmp_path / "p.stick"
    old = Project(keys={4: full_pose(9)})
    for fail_at in range(1, calls + 1):
        write_project(old, path)
        before = path.read_bytes()
        monkeypatch.setattr(stickfile, "os", FailingOs(name, fail_at))
        try:
            write_project(sample_project(), path)
        except OSError:
            failed = True
        else:  # a failure after the rename (syncing the folder) must not report one
            failed = False
        monkeypatch.setattr(stickfile, "os", os)
        if failed:
            assert path.read_bytes() == before, (name, fail_at)
            assert_same(read_project(path), old)
        else:
            assert_same(read_project(path), sample_project())
        assert leftovers(tmp_path) == [], (name, fail_at)


def test_backup_falls_back_to_copy_without_hard_links(monkeypatch, tmp_path):
    def no_link(*args):
        raise OSError(1, "Operation not permitted")

    path = tmp_path / "p.stick"
    write_project(Project(), path)
    monkeypatch.setattr(stickfile.os, "link", no_link)
    write_project(sample_project(), path)
    assert_same(read_project(backup_path(path)), Project())


def test_failed_copy_leaves_old_backup(monkeypatch, tmp_path):
    path = tmp_path / "p.stick"
    write_project(Project(keys={1: Pose()}), path)
    write_project(Project(), path)  # backup now holds the one-key project

    def no_link(*args):
        raise OSError(1, "Operation not permitted")

    def broken_copy(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(stickfile.os, "link", no_link)
    monkeypatch.setattr(stickfile.shutil, "copy2", broken_copy)
    with pytest.raises(OSError):
        write_project(sample_project(), path)
    assert_same(read_project(path), Project())
    assert list(read_project(backup_path(path)).keys) == [1]
    assert leftovers(tmp_path) == []
