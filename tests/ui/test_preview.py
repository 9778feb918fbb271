"""The avatar follows a drag before the document changes; on release the document's own
answer must be what the preview showed, or the avatar would jump."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.resources import resource_path
from stickanimator.ui.preview import DragPreview

from .conftest import make_document


@pytest.mark.parametrize("frame", [0, 44])
def test_the_drag_preview_agrees_with_the_document_after_release(qtbot, tmp_path, frame):
    from stickanimator.io.stickfile import read_project

    doc = make_document(tmp_path / "autosave")
    project = read_project(resource_path("examples", "wave.stick"))
    doc.paste_keys(project.keys)
    assert doc.is_key(frame)
    pose = doc.key(frame)
    hand = pose.part("left_arm")[4] + np.array([12.0, 25.0])
    preview = DragPreview(doc).motion(frame, pose.with_point("left_arm", 4, hand))
    assert preview is not None
    doc.move_point(frame, "left_arm", 4, tuple(hand))
    after = doc.avatar_motion_at(frame)
    np.testing.assert_allclose(preview.world_positions, after.world_positions, atol=1e-6)
    np.testing.assert_allclose(preview.local_rotations, after.local_rotations, atol=1e-6)


def test_a_drag_preview_starts_from_the_documents_evaluation(qtbot, tmp_path, monkeypatch):
    """Starting a drag must not evaluate the whole animation again: the preview works on a
    copy of the document's up-to-date evaluator."""
    from stickanimator.core import animation
    from stickanimator.io.stickfile import read_project

    doc = make_document(tmp_path / "autosave")
    doc.paste_keys(read_project(resource_path("examples", "wave.stick")).keys)
    assert doc.stick3d.shape[0] == doc.frame_count  # the document's evaluator is up to date
    monkeypatch.setattr(
        animation.Evaluator,
        "__init__",
        lambda *_a, **_k: pytest.fail("the preview built a fresh evaluator"),
    )
    frame = 44
    pose = doc.key(frame)
    hand = pose.part("left_arm")[4] + np.array([12.0, 25.0])
    assert DragPreview(doc).motion(frame, pose.with_point("left_arm", 4, hand)) is not None
