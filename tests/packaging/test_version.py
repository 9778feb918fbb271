"""One version, written in stickanimator/__init__.py: `stickanimator --version` prints it
without a display (and without loading Qt), the installed metadata and About show it."""

from __future__ import annotations

import os
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import stickanimator


def _no_display_env() -> dict[str, str]:
    drop = {"DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"}
    return {k: v for k, v in os.environ.items() if k not in drop}


def test_version_prints_the_package_version_without_a_display_or_qt():
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "stickanimator", "--version"],
        env=_no_display_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == f"stickanimator {stickanimator.__version__}\n"
    imported = [line.rsplit("|", 1)[-1].strip() for line in done.stderr.splitlines()]
    assert "stickanimator" in imported  # -X importtime did list the imports
    assert not [m for m in imported if m.startswith(("PySide6", "numpy", "stickanimator.cli"))]


def test_the_console_command_answers_version_and_short_v():
    command = Path(sys.executable).with_name("stickanimator")
    for flag in ("--version", "-V"):
        done = subprocess.run(
            [str(command), flag], env=_no_display_env(), capture_output=True, text=True
        )
        assert (done.returncode, done.stdout) == (0, f"stickanimator {stickanimator.__version__}\n")


def test_installed_metadata_has_the_package_version():
    assert version("stickanimator") == stickanimator.__version__


def test_about_shows_the_package_version():
    from stickanimator.ui.dialogs import about_html
    from stickanimator.ui.main_window import app_version

    assert app_version() == stickanimator.__version__
    assert f"StickAnimator {stickanimator.__version__}</h2>" in about_html(app_version())
