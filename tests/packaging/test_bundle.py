"""The one-folder PyInstaller bundle (packaging/build-bundle.sh): it prints its version, exports
the example project it carries and opens and closes on the X display, run from a copy outside
the checkout with no Python environment around it.

Runs when STICKANIMATOR_BUNDLE names a built bundle folder (packaging/check-bundle.sh sets it
after building; CI runs that once), so the suite never tests a stale bundle left in dist/."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

import stickanimator

from .conftest import check_export, open_and_close_app, user_env

BUNDLE = os.environ.get("STICKANIMATOR_BUNDLE")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not BUNDLE, reason="STICKANIMATOR_BUNDLE is not set (check-bundle.sh)"),
]


@pytest.fixture(scope="module")
def bundle(tmp_path_factory) -> Path:
    """A copy of the bundle folder elsewhere: the bundle must not depend on where it was built."""
    source = Path(BUNDLE or "")
    assert (source / "stickanimator").is_file(), f"no bundle at {source}"
    copy = tmp_path_factory.mktemp("bundle") / "StickAnimator"
    shutil.copytree(source, copy, symlinks=True)
    return copy


def test_the_bundle_prints_its_version(bundle, tmp_path):
    done = subprocess.run(
        [str(bundle / "stickanimator"), "--version"],
        env=user_env(tmp_path),
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert (done.returncode, done.stdout) == (0, f"stickanimator {stickanimator.__version__}\n")


def test_the_bundle_exports_its_example_and_opens_and_closes(bundle, tmp_path):
    (example,) = bundle.glob("_internal/stickanimator/resources/examples/wave.stick")
    project = tmp_path / "wave.stick"
    shutil.copyfile(example, project)
    env = user_env(tmp_path)
    check_export([str(bundle / "stickanimator")], project, tmp_path / "wave.json", env, tmp_path)
    open_and_close_app([str(bundle / "stickanimator")], project, env, tmp_path)


def test_the_bundle_installs_its_desktop_entry(bundle, tmp_path):
    env = user_env(tmp_path)
    done = subprocess.run(
        ["sh", str(bundle / "share" / "install-desktop-entry.sh")],
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    entry = (tmp_path / "data/applications/org.stickanimator.StickAnimator.desktop").read_text()
    assert f"Exec={bundle / 'stickanimator'} %f" in entry
