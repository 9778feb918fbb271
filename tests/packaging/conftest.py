"""Helpers for the packaging tests that run StickAnimator as a user installs it: from the
built wheel in a fresh venv, or from the PyInstaller bundle."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
APP_ID = "org.stickanimator.StickAnimator"
#: what a copy of the sources leaves out: local environments and build output
NOT_SOURCES = shutil.ignore_patterns(
    ".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".hypothesis",
    "artifacts",
)  # fmt: skip


def user_env(home: Path) -> dict[str, str]:
    """A user whose home, settings, data and autosave are under `home`, outside the checkout:
    no PYTHONPATH, no venv of the tests, the display of the tests (pytest-xvfb)."""
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("XDG_", "PYTHON", "VIRTUAL_ENV", "STICKANIMATOR_"))
    }
    env.update(
        HOME=str(home),
        XDG_CONFIG_HOME=str(home / "config"),
        XDG_DATA_HOME=str(home / "data"),
        XDG_STATE_HOME=str(home / "state"),
        # pip's cache is reused between runs (the app's own cache stays under home)
        PIP_CACHE_DIR=os.environ.get("PIP_CACHE_DIR", str(Path.home() / ".cache" / "pip")),
        STICKANIMATOR_AUTOSAVE_DIR=str(home / "autosave"),
    )
    return env


def check_export(command: list[str], project: Path, out: Path, env: dict, cwd: Path) -> dict:
    """`stickanimator export project -o out` succeeds and writes the whole animation."""
    done = subprocess.run(
        [*command, "export", str(project), "-o", str(out)],
        env=env,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["format"] == "stickanimator-frames"
    assert data["frame_count"] > 1 and len(data["stick2d"]) == data["frame_count"]
    assert data["avatar"], "the export has the avatar section (the default avatar)"
    return data


def open_and_close_app(command: list[str], project: Path, env: dict, cwd: Path) -> None:
    """Start the app on `project` on the tests' X display, wait for its window with the
    project's name in the title, and close it the way Ctrl+C does; it exits cleanly."""
    xdotool = shutil.which("xdotool")
    if xdotool is None or not env.get("DISPLAY"):
        pytest.skip("needs an X display and xdotool")
    child = subprocess.Popen(
        [*command, str(project)],
        env=env,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        found = ""
        while time.monotonic() < deadline and child.poll() is None:
            search = subprocess.run(
                [
                    xdotool,
                    "search",
                    "--onlyvisible",
                    "--pid",
                    str(child.pid),
                    "--name",
                    project.stem,
                ],
                env=env,
                capture_output=True,
                text=True,
            )
            found = search.stdout.strip()
            if found:
                break
            time.sleep(0.5)
        assert found, f"no window titled {project.stem} appeared"
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    assert child.returncode == 0, out + err
    assert "Traceback" not in err, err
