"""Fixtures for the document tests: a Qt application, a private autosave folder, figures."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.pose import Pose
from stickanimator.core.strokes import build_pose
from stickanimator.document.autosave import ENV_AUTOSAVE_DIR

TORSO = np.c_[np.zeros(8), np.linspace(95.0, 0.0, 8)]


def limb_strokes(dx: float = 0.0) -> list[np.ndarray]:
    """Four limb strokes for the standard torso; `dx` swings them a little."""
    t = np.linspace(0, 1, 6)[:, None]
    shoulder, pelvis = np.array([0.0, 71.25]), np.array([0.0, 0.0])
    return [
        shoulder + t * np.array([45.0 + dx, -50.0]),
        shoulder + t * np.array([-45.0 + dx, -50.0]),
        pelvis + t * np.array([25.0 + dx, -95.0]),
        pelvis + t * np.array([-25.0 + dx, -95.0]),
    ]


def figure(dx: float = 0.0) -> Pose:
    """A complete figure drawn with the engine's stroke rules."""
    pose, results = build_pose([TORSO, *limb_strokes(dx)])
    assert all(r.accepted for r in results), [r.reason for r in results]
    return pose


@pytest.fixture(autouse=True)
def autosave_dir(tmp_path_factory, monkeypatch):
    """Every document in these tests autosaves into a private folder, never the user's."""
    folder = tmp_path_factory.mktemp("autosave")
    monkeypatch.setenv(ENV_AUTOSAVE_DIR, str(folder))
    return folder


@pytest.fixture
def doc(qapp):
    from stickanimator.document import ProjectDocument

    document = ProjectDocument()
    yield document
    document.autosave.discard()
    document.deleteLater()
