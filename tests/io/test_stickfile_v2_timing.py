"""Version 2 fields of issue 12: per-key easing and the playback range, and the migration
of version-1 files (easing null, playback defaults)."""

from __future__ import annotations

import json

import pytest

from stickanimator.core.pose import EASINGS, Pose
from stickanimator.core.project import Playback, Project, Settings
from stickanimator.io.stickfile import StickFileError, dumps_project, loads_project


def project_with(easings: dict[int, str | None], playback: Playback) -> Project:
    keys = {f: Pose().with_easing(e) for f, e in easings.items()}
    return Project(settings=Settings(playback=playback), keys=keys)


def test_easing_and_playback_round_trip_byte_identical():
    playback = Playback(start=3, end=40, loop=False, speed=0.5)
    project = project_with(
        {0: None, 10: "hold", 20: "smooth", 30: "linear", 40: "spline"}, playback
    )
    text = dumps_project(project)
    back = loads_project(text)
    assert {f: p.easing for f, p in back.keys.items()} == {
        0: None, 10: "hold", 20: "smooth", 30: "linear", 40: "spline"
    }  # fmt: skip
    assert back.settings.playback == playback
    assert dumps_project(back) == text
    raw = json.loads(text)
    assert raw["version"] == 2
    assert raw["settings"]["playback"] == {"start": 3, "end": 40, "loop": False, "speed": 0.5}
    assert [k["easing"] for k in raw["keyframes"]] == [None, "hold", "smooth", "linear", "spline"]


def test_a_version_1_file_migrates_to_no_easing_and_default_playback():
    v2 = json.loads(dumps_project(project_with({0: None, 12: None}, Playback())))
    v1 = dict(v2, version=1)
    v1["settings"] = {k: v for k, v in v2["settings"].items() if k != "playback"}
    v1["keyframes"] = [{k: v for k, v in key.items() if k != "easing"} for key in v2["keyframes"]]
    project = loads_project(json.dumps(v1))
    assert all(p.easing is None for p in project.keys.values())
    assert project.settings.playback == Playback(start=0, end=None, loop=False, speed=1.0)
    # written back as version 2, identical to a project made new
    assert dumps_project(project) == dumps_project(project_with({0: None, 12: None}, Playback()))


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda raw: raw["keyframes"][0].update(easing="bouncy"), "keyframes[0].easing"),
        (lambda raw: raw["settings"]["playback"].update(speed=4), "settings.playback.speed"),
        (lambda raw: raw["settings"]["playback"].update(loop="yes"), "settings.playback.loop"),
        (lambda raw: raw["settings"]["playback"].update(start=-1), "settings.playback.start"),
        (lambda raw: raw["settings"].pop("playback"), "playback"),
    ],
)
def test_bad_timing_fields_are_one_sentence(change, expected):
    raw = json.loads(dumps_project(project_with({0: None}, Playback())))
    change(raw)
    with pytest.raises(StickFileError) as info:
        loads_project(json.dumps(raw))
    assert expected in str(info.value)
    assert "\n" not in str(info.value)


def test_every_easing_is_a_schema_choice():
    from stickanimator.io.stickfile import schema

    choices = schema()["$defs"]["keyframe"]["properties"]["easing"]["enum"]
    assert set(choices) == {*EASINGS, None}


def test_playback_frames_follow_the_last_key_and_clamp():
    assert Playback().frames(180, [0, 30, 60]) == (0, 60)
    assert Playback().frames(180, []) == (0, 179)
    assert Playback(start=100).frames(180, [0, 30, 60]) == (100, 179)
    assert Playback(start=5, end=500).frames(180, [0]) == (5, 179)
    assert Playback().cycle(180, [0, 60]) is None
    assert Playback(loop=True).cycle(180, [0, 60]) == (0, 60)
    assert Playback(loop=True, start=60).cycle(180, [0, 60]) == (60, 179)
