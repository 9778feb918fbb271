"""Reproducible installs: packaging/constraints.txt pins every dependency of pyproject.toml
(runtime, test and bundle extras) within its range, and README's install and test commands,
which CI runs, install with it."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[2]
CONSTRAINTS = ROOT / "packaging" / "constraints.txt"
#: the video extra needs numpy < 2, so it has an environment, and a lock, of its own
VIDEO_CONSTRAINTS = ROOT / "packaging" / "constraints-video.txt"
RELOCK = "run packaging/lock-constraints.sh and commit packaging/constraints.txt"
RELOCK_VIDEO = "run packaging/lock-constraints.sh video and commit packaging/constraints-video.txt"


def _name(text: str) -> str:
    return re.sub(r"[-_.]+", "-", text).lower()


def _pins(path: Path = CONSTRAINTS) -> dict[str, str]:
    pins = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not an exact pin"
            pins[_name(name)] = version
    return pins


def _check_pinned(wanted: list[str], pins: dict[str, str], lock: str, relock: str) -> None:
    for text in wanted:
        req = Requirement(text)
        assert _name(req.name) in pins, f"{req.name} is not in {lock}: {relock}"
        version = pins[_name(req.name)]
        assert req.specifier.contains(version, prereleases=True), (
            f"{lock} has {req.name}=={version}, outside pyproject's {req}: {relock}"
        )


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def test_every_dependency_is_pinned_within_its_range():
    project = _project()
    wanted = list(project["dependencies"])
    for name, extra in project["optional-dependencies"].items():
        if name != "video":
            wanted += extra
    _check_pinned(wanted, _pins(), "constraints.txt", RELOCK)


def test_the_video_environment_is_pinned_within_its_ranges():
    project = _project()
    wanted = [*project["dependencies"], *project["optional-dependencies"]["video"]]
    _check_pinned(wanted, _pins(VIDEO_CONSTRAINTS), "constraints-video.txt", RELOCK_VIDEO)


def test_readme_install_and_test_commands_use_the_constraints():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    installs = re.findall(r"pip install ([^&\n]*-e [^&\n]*)", readme)
    assert len(installs) >= 2, installs  # the install command and the test command
    for args in installs:
        lock = (
            "constraints-video.txt" if "[video]" in args or "video]" in args else "constraints.txt"
        )
        assert f"-c packaging/{lock}" in args, args
