"""Hostile and broken .stick files and saves (issue 15), each built in a temporary folder:
FIFOs, huge or deep unknown values, long durations, lone surrogates, stale temporaries and
the backup kept across an unchanged save."""

from __future__ import annotations

import json
import os
import tracemalloc

import pytest

from stickanimator.core.project import MAX_DURATION_FRAMES, Project, Settings
from stickanimator.io import stickfile
from stickanimator.io.stickfile import (
    StickFileError,
    backup_path,
    dumps_project,
    loads_project,
    read_project,
    write_project,
)
from tests.io.test_stickfile import full_pose, sample_project, sentence


def raw_project(**extra) -> dict:
    raw = json.loads(dumps_project(sample_project()))
    raw.update(extra)
    return raw


def refused(data) -> str:
    with pytest.raises(StickFileError) as info:
        loads_project(data if isinstance(data, (str, bytes)) else json.dumps(data))
    return sentence(info.value)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
@pytest.mark.timeout(20)
def test_a_fifo_project_is_refused_without_hanging(tmp_path):
    os.mkfifo(tmp_path / "walk.stick")
    with pytest.raises(StickFileError) as info:
        read_project(tmp_path / "walk.stick")
    assert sentence(info.value) == "the file is not a regular file (it is a FIFO)"


def test_a_folder_and_a_too_long_name_are_refused(tmp_path):
    for path, words in (
        (tmp_path, "is not a regular file (it is a folder)"),
        (tmp_path / ("w" * 300 + ".stick"), "could not be read"),
    ):
        with pytest.raises(StickFileError) as info:
            read_project(path)
        assert words in sentence(info.value)


def test_a_file_over_the_size_cap_is_refused_before_reading(tmp_path, monkeypatch):
    path = tmp_path / "big.stick"
    write_project(sample_project(), path)
    monkeypatch.setattr(stickfile, "MAX_FILE_BYTES", 100)
    with pytest.raises(StickFileError) as info:
        read_project(path)
    assert "larger than" in sentence(info.value)


def test_too_many_values_are_refused_before_parsing(monkeypatch):
    monkeypatch.setattr(stickfile, "MAX_JSON_VALUES", 1000)
    message = refused(raw_project(notes=[0] * 2000))
    assert "more than" in message and "values" in message


def test_the_depth_of_unknown_values_is_measured_without_copying_them():
    wide = [[0.5] * 1000 for _ in range(1000)]  # a million numbers, two levels
    flat = {"values": [0.5] * 1_000_000}
    tracemalloc.start()
    try:
        assert not stickfile._deeper_than(wide, 64)
        assert not stickfile._deeper_than(flat, 64)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 64 * 1024  # the old walk made a tuple per value: 60 MB here
    deep: list = []
    for _ in range(70):
        deep = [deep]
    assert stickfile._deeper_than(deep, 64) and not stickfile._deeper_than(deep, 71)
    assert "nested more than 64 levels" in refused(raw_project(notes=deep))
    assert loads_project(json.dumps(raw_project(notes=wide[:10]))).extra["notes"] == wide[:10]


def test_durations_past_the_limit_are_refused_with_a_sentence():
    raw = raw_project()
    raw["settings"]["duration_frames"] = 1_000_000
    assert refused(raw) == (
        f"settings.duration_frames must be at most {MAX_DURATION_FRAMES}, found 1000000"
    )
    raw["settings"]["duration_frames"] = MAX_DURATION_FRAMES
    assert loads_project(json.dumps(raw)).settings.duration_frames == MAX_DURATION_FRAMES
    # the model and the schema agree: whatever the app can make, it can open again
    schema = stickfile.schema()["properties"]["settings"]["properties"]["duration_frames"]
    assert schema["maximum"] == MAX_DURATION_FRAMES
    with pytest.raises(ValueError):
        Settings(duration_frames=MAX_DURATION_FRAMES + 1)


def test_a_key_on_every_frame_of_the_longest_animation_fits_the_size_cap():
    # the longest full-precision key lines, on every frame: still under MAX_FILE_BYTES
    one_key = dumps_project(Project(keys={MAX_DURATION_FRAMES - 1: full_pose(3)}))
    per_key = len(one_key) - len(dumps_project(Project()))
    assert per_key * MAX_DURATION_FRAMES < stickfile.MAX_FILE_BYTES


@pytest.mark.parametrize(
    "text, field",
    [
        ('"avatar": {"path": "a\\ud800.glb", "mapping": {}}', "avatar.path"),
        (
            '"avatar": {"path": "a.glb", "mapping": {"head": ["x\\udfff"]}}',
            "avatar.mapping.head[0]",
        ),
        ('"notes": {"k": "\\udbff tail"}, "avatar": null', "notes.k"),
    ],
)
def test_lone_surrogates_are_refused_naming_the_field(text, field):
    base = dumps_project(Project())
    data = base.replace('"avatar": null', text)
    message = refused(data)
    assert message.startswith(field) and "lone surrogate" in message


def test_a_paired_surrogate_escape_is_a_real_character():
    data = dumps_project(Project()).replace(
        '"avatar": null', '"avatar": {"path": "\\ud83d\\ude00.glb", "mapping": {}}'
    )
    project = loads_project(data)
    assert project.avatar.path == "😀.glb"
    dumps_project(project).encode("utf-8")  # and it can be saved


def test_stale_temporaries_of_the_same_file_are_removed_on_the_next_save(tmp_path):
    path = tmp_path / "walk.stick"
    write_project(sample_project(), path)
    stale = [tmp_path / ".walk.stick.0badc0de.tmp", tmp_path / ".walk.stick.bak.12345678.tmp"]
    fresh = tmp_path / ".walk.stick.aaaaaaaa.tmp"  # another process may be writing it now
    other = tmp_path / ".run.stick.0badc0de.tmp"  # not this file's
    for p in [*stale, fresh, other]:
        p.write_bytes(b"half a save")
    old = os.path.getmtime(path) - 3600
    for p in [*stale, other]:
        os.utime(p, (old, old))
    write_project(Project(), path)
    assert not any(p.exists() for p in stale)
    assert fresh.exists() and other.exists()


def test_the_backup_keeps_the_version_before_the_last_change(tmp_path):
    path = tmp_path / "walk.stick"
    first, second = sample_project(), Project()
    write_project(first, path)
    write_project(second, path)
    assert backup_path(path).read_bytes() == dumps_project(first).encode()
    mtime = os.stat(path).st_mtime_ns
    write_project(second, path)  # no change: neither the file nor its backup is rewritten
    assert backup_path(path).read_bytes() == dumps_project(first).encode()
    assert os.stat(path).st_mtime_ns == mtime
    write_project(first, path)
    assert backup_path(path).read_bytes() == dumps_project(second).encode()


def test_control_characters_in_quoted_values_are_escaped():
    raw = raw_project()
    raw["format"] = "\x1b[31mevil\u202e\x9b"
    message = refused(raw)
    assert "\x1b" not in message and "\u202e" not in message and "\x9b" not in message
    assert "\\x1b[31mevil\\u202e\\x9b" in message
