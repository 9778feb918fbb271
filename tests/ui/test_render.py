"""`stickanimator render`: a frame of the avatar as a PNG, through the viewport's renderer in
an offscreen GL context; bad input and a missing display exit 2 with one line."""

from __future__ import annotations

import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from stickanimator.cli import main
from stickanimator.resources import resource_path

pytestmark = pytest.mark.gui

ROOT = Path(__file__).resolve().parents[2]
WAVE = resource_path("examples", "wave.stick")  # 90 frames, the left arm waves


def run(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "stickanimator", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=int)


def assert_a_picture_of_the_avatar(image: np.ndarray) -> None:
    """Not blank: many colours, and above the horizon (where only the sky and the avatar
    are) a good share of strongly coloured pixels that the grey sky does not have."""
    h, _w, _ = image.shape
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200
    sky = image[2, 2]
    assert np.all(np.abs(image[2, :] - sky).sum(axis=1) < 6)  # the top row is sky
    top = image[: h // 2]
    saturation = top.max(axis=2) - top.min(axis=2)
    avatar = (saturation > 60) & (np.abs(top - sky).sum(axis=2) > 90)
    # the camera frames the whole animation (a raised hand included), so the avatar takes a
    # little less of the picture than the rest pose alone would
    assert avatar.mean() > 0.02, avatar.mean()


def changed_share(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).sum(axis=2) > 30).mean())


@pytest.fixture
def rendered(qapp, tmp_path):
    """Render frames of wave.stick in this process, as the CLI does: frame -> image."""

    def render(frame: int, *extra: str, project: Path = WAVE) -> np.ndarray:
        out = tmp_path / f"frame{frame}.png"
        assert main(["render", str(project), "--frame", str(frame), "-o", str(out), *extra]) == 0
        return pixels(out)

    return render


def test_render_writes_the_avatar_at_the_requested_size(rendered):
    image = rendered(20, "--size", "320x240")
    assert image.shape == (240, 320, 3)
    assert_a_picture_of_the_avatar(image)


def test_two_frames_of_the_wave_differ(rendered):
    rest, waving = rendered(0, "--size", "320x400"), rendered(20, "--size", "320x400")
    assert rest.shape == waving.shape == (400, 320, 3)
    assert changed_share(rest, waving) > 0.01
    # the wave raises the figure's left arm: the avatar's LeftArm, on the picture's right
    # (+x); in the top third, where the raised hand is, most of the change is right of the
    # body's centre (the camera frames the whole animation, so the body stands left of the
    # picture's centre to leave room for the raised hand)
    sky = rest[2, 2]
    body = np.abs(rest - sky)[: 400 // 2].sum(axis=2) > 90
    centre = np.nonzero(body)[1].mean()
    _rows, columns = np.nonzero(np.abs(rest - waving)[: 400 // 3].sum(axis=2) > 30)
    assert (columns > centre).sum() > 2 * (columns < centre).sum()


def test_the_command_in_a_process_of_its_own(rendered, tmp_path):
    out = tmp_path / "wave.png"
    result = run("render", WAVE, "--frame", 44, "-o", out)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # not a terminal: no progress
    image = pixels(out)
    assert image.shape == (720, 960, 3)  # the default size
    assert_a_picture_of_the_avatar(image)
    # the same frame drawn in this process gives the same picture
    assert np.abs(rendered(44) - image).max() <= 2


def write_project(folder: Path, avatar: dict | None) -> Path:
    data = json.loads(WAVE.read_text(encoding="utf-8"))
    data["avatar"] = avatar
    path = folder / "hero.stick"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_the_projects_avatar_is_found_next_to_the_project_with_its_mapping(rendered, tmp_path):
    (tmp_path / "avatars").mkdir()
    shutil.copy(resource_path("avatars", "default.glb"), tmp_path / "avatars" / "hero.glb")
    project = write_project(tmp_path, {"path": "avatars/hero.glb", "mapping": {}})
    default = rendered(20)
    assert np.abs(rendered(20, project=project) - default).max() <= 2  # the same avatar
    arms = {
        "left_arm": ["RightUpperArm", "RightLowerArm", "RightHand"],
        "right_arm": ["LeftUpperArm", "LeftLowerArm", "LeftHand"],
    }
    swapped = write_project(tmp_path, {"path": "avatars/hero.glb", "mapping": arms})
    assert changed_share(rendered(20, project=swapped), default) > 0.01  # overrides applied


def test_a_missing_project_avatar_renders_on_the_default_with_a_warning(rendered, tmp_path):
    """As the app shows it and as `export` writes it: the default avatar, and the reason."""
    lost = write_project(tmp_path, {"path": "gone.glb", "mapping": {}})
    out = tmp_path / "lost.png"
    result = run("render", lost, "--frame", 20, "-o", out)
    assert result.returncode == 0, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "warning" in lines[0], result.stderr
    assert "gone.glb" in lines[0] and "default avatar" in lines[0], lines[0]
    assert np.abs(pixels(out) - rendered(20)).max() <= 2  # the default avatar, as the app shows
    frames = run("render", lost, "--frames", "3:5", "-o", tmp_path / "r_%04d.png")
    assert frames.returncode == 0 and "default avatar" in frames.stderr, frames.stderr
    assert sorted(p.name for p in tmp_path.glob("r_*.png")) == ["r_0003.png", "r_0004.png"]


@pytest.mark.parametrize(
    "args, words",
    [
        (["--frame", "90"], "outside the animation's frames 0..89"),
        (["--frame", "-1"], "outside"),
        (["--frame", "ten"], "whole number"),
        (["--frame", "3", "--size", "0x0"], "--size"),
        (["--frame", "3", "--size", "big"], "WxH"),
        (["--frame", "3", "--size", "90000x100"], "--size"),
        (["--frame", "3", "-o", "{tmp}/x.jpg"], ".png"),
        (["--frame", "3", "-o", "{tmp}/no/such/folder/x.png"], "does not exist"),
        (["--frame", "3", "--project", "{tmp}/missing.stick"], "missing.stick"),
        (["--frame", "3", "--project", "{tmp}/broken.stick"], "JSON"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, args, words):
    (tmp_path / "broken.stick").write_text("{not json")
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    project = WAVE
    if "--project" in args:
        at = args.index("--project")
        project = args.pop(at + 1)
        args.pop(at)
    out = [] if "-o" in args else ["-o", str(tmp_path / "x.png")]
    result = run("render", project, *args, *out)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert lines[0].startswith("stickanimator: ") and words in lines[0], lines[0]
    assert not list(tmp_path.rglob("x.*"))


@pytest.mark.parametrize("platform", [None, "offscreen"], ids=["no-display", "offscreen"])
def test_without_a_display_it_says_how_to_run_it(tmp_path, platform):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.pop("QT_QPA_PLATFORM", None)
    if platform is not None:
        env["QT_QPA_PLATFORM"] = platform  # Qt's offscreen platform has no OpenGL here
    out = tmp_path / "x.png"
    result = run("render", WAVE, "--frame", 3, "-o", out, env=env)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert "display with OpenGL" in lines[0]
    assert f"xvfb-run -a stickanimator render {WAVE} --frame 3 -o {out}" in lines[0]
    assert not out.exists()


def test_without_a_display_a_range_is_told_the_range_command(tmp_path):
    """`render --frames 0:3` on a machine without a screen: the command it suggests renders
    the same range, not one frame to a file named after the pattern."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    out = tmp_path / "r_%04d.png"
    result = run("render", WAVE, "--frames", "0:3", "-o", out, env=env)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert f"xvfb-run -a stickanimator render {WAVE} --frames 0:3 -o {out}" in lines[0], lines[0]
    assert not list(tmp_path.glob("r_*.png"))


def test_without_a_display_an_export_suggests_a_command_a_shell_takes(tmp_path):
    """A project or output with a space in its name: the suggested command quotes it
    (`xvfb-run -a stickanimator export my walk.stick ...` ran `export my`)."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    project = tmp_path / "my walk.stick"
    project.write_bytes(WAVE.read_bytes())
    out = tmp_path / "my walk.gif"
    args = ["export", project, "-o", out, "--view", "avatar", "--frames", "0:2"]
    result = run(*args, env=env)
    assert result.returncode == 2, result.stderr
    command = shlex.join(["stickanimator", *map(str, args)])
    assert f"xvfb-run -a {command}" in result.stderr, result.stderr
    assert not out.exists()


BLOCK_GUI = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if (name.split('.')[0] in ('OpenGL', 'pyqtgraph') or name.startswith('stickanimator.ui')
                or name in ('PySide6.QtWidgets', 'PySide6.QtOpenGL')):
            raise ImportError('blocked: ' + name)
sys.meta_path.insert(0, Block())
from stickanimator.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_export_and_inspect_load_no_widgets_or_opengl(tmp_path):
    out = tmp_path / "frames.json"
    for args in (
        ["export", str(WAVE), "-o", str(out)],
        ["inspect", str(resource_path("avatars", "default.glb"))],
    ):
        result = subprocess.run(
            [sys.executable, "-c", BLOCK_GUI, *args],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert result.returncode == 0, result.stderr
    assert json.loads(out.read_text())["frame_count"] == 90
