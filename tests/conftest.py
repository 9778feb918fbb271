"""Shared fixtures: the third-party assets folder (skipped cleanly where absent)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ASSETS = Path(os.environ.get("STICKANIMATOR_ASSETS", Path(__file__).resolve().parents[1].parent / "shared" / "assets"))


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
