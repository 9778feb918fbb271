"""The command line as a user runs it: exit codes, one-line errors, the frames export."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stickanimator.api import Animation
from stickanimator.cli import main

from .core.figures import figure

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def project(tmp_path) -> Path:
    anim = Animation.new(duration_frames=40)
    anim.set_key(0, figure(-60))
    anim.set_key(20, figure(30, arm_length=50))
    anim.set_key(39, figure(-60))
    return anim.save(tmp_path / "wave.stick")


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "stickanimator", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_export_frames_json_matches_the_engine(project, tmp_path, capsys):
    out = tmp_path / "frames.json"
    assert main(["export", str(project), "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["format"] == "stickanimator-frames" and doc["version"] == 1
    assert doc["fps"] == 30 and doc["frame_count"] == 40
    anim = Animation.load(project)
    assert np.allclose(np.array(doc["stick2d"]), anim.frames2d().parts, atol=1e-6)
    assert np.allclose(np.array(doc["stick3d"]), anim.stick3d(), atol=1e-6)
    assert np.array(doc["head_center"]).shape == (40, 2) and np.array(doc["eyes"]).shape == (40, 2)
    avatar = doc["avatar"]
    assert avatar["source"] == "default"
    rot = np.array(avatar["local_rotations"])
    assert rot.shape == (40, len(avatar["joints"]), 4)
    assert np.allclose(np.linalg.norm(rot, axis=-1), 1.0, atol=1e-6)
    assert set(avatar["mapping"]) >= {
        "torso",
        "left_arm",
        "right_arm",
        "left_leg",
        "right_leg",
        "head",
    }


def test_export_a_frame_range(project, tmp_path):
    out = tmp_path / "part.json"
    assert main(["export", str(project), "-o", str(out), "--frames", "10:20"]) == 0
    doc = json.loads(out.read_text())
    assert doc["frame_count"] == 10
    full = Animation.load(project).frames2d().parts
    assert np.allclose(np.array(doc["stick2d"]), full[10:20], atol=1e-6)
    assert len(doc["avatar"]["world_positions"]) == 10


@pytest.mark.parametrize(
    "make, args, words",
    [
        (lambda p: p.write_text("{not json"), [], "JSON"),
        (lambda p: p.write_bytes(b"\x00\xff" * 20), [], ""),
        (lambda p: p.write_text('{"format": "stickanimator", "version": 99}'), [], "newer"),
        (None, ["--frames", "30:10"], "holds no frame"),
        (None, ["--frames", "5:5"], "holds no frame"),
        (None, ["--frames", "0:9999"], "outside the animation"),
        (None, ["--frames", "a:b"], "frames"),
        (None, ["--avatar", "{assets}/gltf/Fox.glb"], "not a humanoid"),
    ],
)
def test_bad_input_exits_2_with_one_line(project, tmp_path, make, args, words, request):
    if make is not None:
        make(project)
    args = [a.replace("{assets}", str(ROOT.parent / "shared" / "assets")) for a in args]
    if any("Fox.glb" in a for a in args) and not Path(args[-1]).exists():
        pytest.skip("assets not present")
    result = run("export", str(project), "-o", str(tmp_path / "x.json"), *args)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    assert words.lower() in lines[0].lower()
    assert not (tmp_path / "x.json").exists()


def test_missing_project_and_unknown_format(tmp_path, project):
    r = run("export", str(tmp_path / "nope.stick"), "-o", str(tmp_path / "x.json"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    r = run("export", str(project), "-o", str(tmp_path / "x.docx"))
    assert r.returncode == 2 and ".docx" in r.stderr


def test_inspect_prints_the_mapping_and_json(tmp_path):
    from stickanimator.resources import resource_path

    r = run("inspect", str(resource_path("avatars", "default.glb")), "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["mapping"]["left_arm"][0].lower().startswith("left")
    r = run("inspect", str(tmp_path / "missing.glb"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_a_saved_project_survives_a_failed_export(project, tmp_path):
    before = project.read_bytes()
    (tmp_path / "ro").mkdir()
    out = tmp_path / "ro" / "sub" / "frames.json"  # a folder that does not exist
    assert run("export", str(project), "-o", str(out)).returncode == 2
    assert project.read_bytes() == before


def test_a_refused_project_is_named_in_the_message(tmp_path):
    broken = tmp_path / "walk.stick"
    broken.write_text('{"format": "stickanimator", "version": 1}')
    r = run("export", str(broken), "-o", str(tmp_path / "x.json"))
    assert r.returncode == 2
    assert "walk.stick" in r.stderr and "missing" in r.stderr


def test_a_missing_project_avatar_exports_on_the_default_with_a_warning(project, tmp_path):
    from stickanimator.core.project import AvatarRef

    anim = Animation.load(project)
    anim.project.avatar = AvatarRef("gone.glb", {})
    anim.save(project)
    out = tmp_path / "frames.json"
    r = run("export", str(project), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "warning" in r.stderr and "gone.glb" in r.stderr and "default" in r.stderr
    assert json.loads(out.read_text())["avatar"]["source"] == "default"


def test_the_exported_avatar_motion_is_what_the_app_shows(project, tmp_path, qapp):
    from stickanimator.document.document import ProjectDocument

    out = tmp_path / "frames.json"
    assert main(["export", str(project), "-o", str(out)]) == 0
    exported = np.array(json.loads(out.read_text())["avatar"]["world_positions"])
    doc = ProjectDocument()
    doc.open(project)
    for frame in (0, 13, 27, 39):
        shown = doc.avatar_session.motion_at(frame).world_positions[0]
        assert np.allclose(exported[frame], shown, atol=1e-5)
