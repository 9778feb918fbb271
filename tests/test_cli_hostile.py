"""The command line on hostile files (issue 15): one escaped line on stderr and exit 2 for bad
input, exit 1 for a reader bug, no library warnings on the terminal, no NaN in JSON."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from stickanimator.api import Animation
from stickanimator.cli import main
from tests.io.hostile import skinned_triangle, with_texture, write_gltf

ROOT = Path(__file__).resolve().parents[1]


def run(*args, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "stickanimator", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def one_line(result) -> str:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert "\x1b" not in result.stderr and "\x07" not in result.stderr
    return lines[0]


@pytest.fixture
def project(tmp_path) -> Path:
    return Animation.new(duration_frames=20).save(tmp_path / "walk.stick")


def test_escape_sequences_from_a_project_do_not_reach_the_terminal(tmp_path, project):
    raw = json.loads(project.read_text())
    raw["format"] = "\x1b]8;;http://x\x07click\x1b]8;;\x07\x1b[2J"
    project.write_text(json.dumps(raw, ensure_ascii=False))
    line = one_line(run("export", project, "-o", tmp_path / "x.json"))
    assert "\\x1b]8;;http://x\\x07click" in line


def test_an_avatar_with_escapes_in_its_joint_names_is_inspected_safely(tmp_path):
    doc, blob = skinned_triangle()
    doc["nodes"][1]["name"] = "Spine\x1b[2J"
    path = write_gltf(tmp_path, doc, blob)
    line = one_line(run("inspect", path))  # not a humanoid: refused, but quoted safely
    assert "hero.gltf" in line


@pytest.mark.parametrize("command", ["export", "inspect"])
def test_an_avatar_path_that_stat_refuses_gives_one_line(tmp_path, project, command):
    long_name = tmp_path / ("a" * 300 + ".glb")
    if command == "export":
        result = run("export", project, "-o", tmp_path / "x.json", "--avatar", long_name)
    else:
        result = run("inspect", long_name)
    assert "could not be read" in one_line(result)


def test_inspect_json_never_prints_nan(tmp_path):
    doc, blob = skinned_triangle()
    doc["nodes"][1]["translation"] = [float("nan"), 0.0, 0.0]
    result = run("inspect", write_gltf(tmp_path, doc, blob), "--json")
    assert 'node 1 ("Spine")' in one_line(result) and "NaN" not in result.stdout


def test_library_warnings_stay_off_the_terminal(tmp_path):
    doc, blob = skinned_triangle()
    out = io.BytesIO()
    Image.new("1", (10_000, 10_000)).save(out, "PNG")  # Pillow warns on opening it
    (tmp_path / "bomb.png").write_bytes(out.getvalue())
    result = run("inspect", write_gltf(tmp_path, with_texture(doc, "bomb.png"), blob))
    assert "pixels" in one_line(result) and "Warning" not in result.stderr


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_project_does_not_hang_the_export(tmp_path):
    os.mkfifo(tmp_path / "walk.stick")
    line = one_line(run("export", tmp_path / "walk.stick", "-o", tmp_path / "x.json", timeout=60))
    assert "FIFO" in line


def test_a_million_frames_are_refused_with_a_sentence(tmp_path, project):
    raw = json.loads(project.read_text())
    raw["settings"]["duration_frames"] = 1_000_000
    project.write_text(json.dumps(raw))
    line = one_line(run("export", project, "-o", tmp_path / "x.json"))
    assert "duration_frames must be at most" in line


def test_a_reader_bug_exits_1_not_2(tmp_path, monkeypatch, capsys):
    from stickanimator.io import gltf as gltf_io

    doc, blob = skinned_triangle()
    path = write_gltf(tmp_path, doc, blob)

    def broken(*_args, **_kwargs):
        raise IndexError("a bug in the reader")

    monkeypatch.setattr(gltf_io, "skeleton_from_nodes", broken)
    assert main(["inspect", str(path)]) == 1
    assert "this is a bug" in capsys.readouterr().err


def test_the_default_avatar_still_inspects_to_finite_json():
    from stickanimator.resources import resource_path

    result = run("inspect", resource_path("avatars", "default.glb"), "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout, parse_constant=lambda c: pytest.fail(c))
    assert np.isfinite(data["skeleton_height"])
