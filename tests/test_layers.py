"""The architecture, checked: core/ and io/ never import Qt or OpenGL, the import-linter
contracts in pyproject.toml hold, and the code passes ruff."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

BLOCK_QT = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('PySide6', 'OpenGL', 'pyqtgraph', 'shiboken6'):
            raise ImportError('blocked: ' + name)
sys.meta_path.insert(0, Block())
import pkgutil, importlib, stickanimator.core, stickanimator.io
for pkg in (stickanimator.core, stickanimator.io):
    for m in pkgutil.iter_modules(pkg.__path__):
        importlib.import_module(pkg.__name__ + '.' + m.name)
import stickanimator.api, stickanimator.cli
print('ok')
"""


def test_core_io_and_the_scripting_api_work_without_qt_or_opengl():
    run = subprocess.run([sys.executable, "-c", BLOCK_QT], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr


def _tool(name: str) -> str:
    path = Path(sys.executable).with_name(name)
    found = str(path) if path.exists() else shutil.which(name)
    if not found:
        pytest.fail(f"{name} is not installed: pip install -e '.[test]'")
    return found


def test_import_contracts_hold():
    run = subprocess.run([_tool("lint-imports")], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_ruff_finds_nothing():
    run = subprocess.run(
        [_tool("ruff"), "check", "stickanimator", "tests", "benchmarks"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stdout + run.stderr


def test_the_document_uses_only_qtcore_and_qtgui():
    import ast

    allowed = {"PySide6", "PySide6.QtCore", "PySide6.QtGui"}
    bad = []
    for path in (ROOT / "stickanimator" / "document").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            bad += [
                f"{path.name}: {n}" for n in names if n.startswith("PySide6") and n not in allowed
            ]
    assert not bad, bad


def test_mypy_finds_nothing():
    """The seams (document, change events, avatar session, motion, mapping, views) are
    typed, and the checker follows them (configuration in pyproject.toml)."""
    run = subprocess.run([_tool("mypy")], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_no_class_is_over_400_lines():
    """One concern per class (the review found a 688-line document and an 832-line window)."""
    import ast

    long = []
    for path in (ROOT / "stickanimator").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef):
                length = (node.end_lineno or node.lineno) - node.lineno + 1
                if length > 400:
                    long.append(f"{path.relative_to(ROOT)}: {node.name} has {length} lines")
    assert not long, long


def test_tests_that_read_the_assets_carry_the_assets_marker():
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-m", "assets", "-p",
         "no:cacheprovider", "tests/io/test_avatar_loading.py", "tests/core/test_avatar_retarget.py"],
        cwd=ROOT, capture_output=True, text=True,
    )  # fmt: skip
    selected = [line for line in run.stdout.splitlines() if "::" in line]
    assert any("kaykit" in line or "rigged_figure" in line for line in selected), run.stdout
    assert not any("test_inspect_report_text_and_json" in line for line in selected), selected
