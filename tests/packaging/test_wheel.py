"""The wheel a user installs: built with `python -m build`, installed into a fresh venv
outside the checkout (versions from packaging/constraints.txt, pip's cache reused; only the
package registry is needed), it carries resources/ and finds them through importlib.resources,
exports the example project and opens and closes the app on the X display.

Slow (a venv with PySide6, numpy and scipy: a minute or more with a warm pip cache); CI runs it
once in the suite. `-m "not slow"` leaves it out while working."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import stickanimator

from .conftest import NOT_SOURCES, ROOT, check_export, open_and_close_app, user_env

pytestmark = pytest.mark.slow


def _run(args: list, **kwargs) -> subprocess.CompletedProcess:
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True, **kwargs)
    assert done.returncode == 0, f"{args}\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, dict]:
    """(the fresh venv's bin folder, the user's environment) after installing the wheel."""
    work = tmp_path_factory.mktemp("wheel")
    src = work / "src"
    shutil.copytree(ROOT, src, ignore=NOT_SOURCES)  # build output never lands in the checkout
    env = user_env(work / "home")
    _run([sys.executable, "-m", "build", "--wheel", "--outdir", work / "dist", src], env=env)
    (wheel,) = (work / "dist").glob("stickanimator-*.whl")
    assert wheel.name.startswith(f"stickanimator-{stickanimator.__version__}-")
    _run([sys.executable, "-m", "venv", work / "venv"], env=env)
    bin_dir = work / "venv" / "bin"
    constraints = ROOT / "packaging" / "constraints.txt"
    _run([bin_dir / "pip", "install", "-q", "-c", constraints, wheel], env=env, timeout=1200)
    return bin_dir, env


def test_the_wheel_finds_its_resources_through_importlib_resources(installed, tmp_path):
    bin_dir, env = installed
    code = (
        "import stickanimator; from stickanimator.resources import resource_path; "
        "print(stickanimator.__file__); "
        "print(*(resource_path(*p) for p in (('avatars', 'default.glb'), "
        "('examples', 'wave.stick'), ('shaders', 'mesh.vert'), ('icons', 'png', "
        "'stickanimator-512.png'))), sep='\\n')"
    )
    lines = _run([bin_dir / "python", "-c", code], env=env, cwd=tmp_path).stdout.split()
    venv = bin_dir.parent.resolve()
    for line in lines:
        path = Path(line).resolve()
        assert path.is_relative_to(venv), f"{path} is not the installed copy"
        assert path.is_file()


def test_the_installed_command_prints_its_version(installed, tmp_path):
    bin_dir, env = installed
    done = _run([bin_dir / "stickanimator", "--version"], env=env, cwd=tmp_path)
    assert done.stdout == f"stickanimator {stickanimator.__version__}\n"


def test_the_installed_app_exports_the_example_and_opens_and_closes(installed, tmp_path):
    bin_dir, env = installed
    example = _run(
        [bin_dir / "python", "-c", "from stickanimator.resources import resource_path as r; "
         "print(r('examples', 'wave.stick'))"],
        env=env,
        cwd=tmp_path,
    ).stdout.strip()  # fmt: skip
    project = tmp_path / "wave.stick"
    shutil.copyfile(example, project)
    check_export([str(bin_dir / "stickanimator")], project, tmp_path / "wave.json", env, tmp_path)
    open_and_close_app([str(bin_dir / "stickanimator")], project, env, tmp_path)
