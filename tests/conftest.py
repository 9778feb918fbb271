"""Shared fixtures: the third-party assets folder (skipped cleanly where absent)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ASSETS = Path(
    os.environ.get(
        "STICKANIMATOR_ASSETS", Path(__file__).resolve().parents[1].parent / "shared" / "assets"
    )
)


@pytest.fixture(scope="session")
def assets() -> Path:
    """../shared/assets, or skip the test when it is not there."""
    if not ASSETS.is_dir():
        pytest.skip(f"third-party assets not found at {ASSETS}")
    return ASSETS


def asset(*parts: str) -> Path:
    """A path inside ../shared/assets for parametrised tests; skips when missing."""
    path = ASSETS.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"asset not found: {path}")
    return path


def _uses_assets(item: pytest.Item) -> bool:
    import inspect

    if "assets" in getattr(item, "fixturenames", ()):
        return True
    function = getattr(item, "function", None)
    try:
        source = inspect.getsource(function) if function is not None else ""
    except (OSError, TypeError):
        return False
    callspec = getattr(item, "callspec", None)
    params = repr(callspec.params) if callspec is not None else ""
    return "asset(" in source or "{assets}" in params or "asset(" in params


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Every test that reads ../shared/assets carries the `assets` marker (so `-m assets`
    runs them and `-m "not assets"` leaves them out), wherever it calls `asset()`."""
    for item in items:
        if _uses_assets(item):
            item.add_marker(pytest.mark.assets)


def pytest_report_header(config: pytest.Config) -> str:
    found = "found" if ASSETS.is_dir() else "NOT found: tests marked 'assets' will skip"
    return f"third-party assets at {ASSETS}: {found}"
