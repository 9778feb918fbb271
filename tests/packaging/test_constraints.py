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
RELOCK = "run packaging/lock-constraints.sh and commit packaging/constraints.txt"


def _name(text: str) -> str:
    return re.sub(r"[-_.]+", "-", text).lower()


def _pins() -> dict[str, str]:
    pins = {}
    for line in CONSTRAINTS.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not an exact pin"
            pins[_name(name)] = version
    return pins


def test_every_dependency_is_pinned_within_its_range():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    wanted = list(project["dependencies"])
    for extra in project["optional-dependencies"].values():
        wanted += extra
    pins = _pins()
    for text in wanted:
        req = Requirement(text)
        assert _name(req.name) in pins, f"{req.name} is not in constraints.txt: {RELOCK}"
        version = pins[_name(req.name)]
        assert req.specifier.contains(version, prereleases=True), (
            f"constraints.txt has {req.name}=={version}, outside pyproject's {req}: {RELOCK}"
        )


def test_readme_install_and_test_commands_use_the_constraints():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    installs = re.findall(r"pip install ([^&\n]*-e [^&\n]*)", readme)
    assert len(installs) >= 2, installs  # the install command and the test command
    for args in installs:
        assert "-c packaging/constraints.txt" in args, args
