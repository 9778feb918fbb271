"""The avatar session: the one place the avatar is loaded, falls back, is solved per frame
and previewed during a drag, used alike by the document and the scripting API."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.api import Animation
from stickanimator.core.project import AvatarRef
from stickanimator.document.document import ProjectDocument
from stickanimator.io.avatar import AvatarError
from stickanimator.io.stickfile import read_project
from stickanimator.resources import resource_path

from .conftest import figure


def _wave_doc(tmp_path) -> ProjectDocument:
    doc = ProjectDocument(autosave_dir=tmp_path / "autosave")
    doc.paste_keys(read_project(resource_path("examples", "wave.stick")).keys)
    return doc


@pytest.mark.parametrize("frame", [0, 44])
def test_the_drag_preview_agrees_with_the_document_after_release(qtbot, tmp_path, frame):
    """On release the document's own answer must be what the preview showed, or the avatar
    would jump."""
    doc = _wave_doc(tmp_path)
    assert doc.is_key(frame)
    pose = doc.key(frame)
    hand = pose.part("left_arm")[4] + np.array([12.0, 25.0])
    preview = doc.avatar_session.preview()
    assert preview is not None
    shown = preview.motion(frame, pose.with_point("left_arm", 4, hand))
    doc.move_point(frame, "left_arm", 4, tuple(hand))
    after = doc.avatar_session.motion_at(frame)
    np.testing.assert_allclose(shown.world_positions, after.world_positions, atol=1e-6)
    np.testing.assert_allclose(shown.local_rotations, after.local_rotations, atol=1e-6)


def test_a_drag_preview_of_the_first_key_is_its_own_reference(qtbot, tmp_path):
    doc = ProjectDocument(autosave_dir=tmp_path / "autosave")
    preview = doc.avatar_session.preview()
    assert preview is not None
    shown = preview.motion(0, figure())
    doc.paste_keys({0: figure()})
    after = doc.avatar_session.motion_at(0)
    np.testing.assert_allclose(shown.world_positions, after.world_positions, atol=1e-6)


def test_a_drag_preview_starts_from_the_documents_evaluation(qtbot, tmp_path, monkeypatch):
    """Starting a drag must not evaluate the whole animation again: the preview works on a
    copy of the document's up-to-date evaluator."""
    from stickanimator.core import animation

    doc = _wave_doc(tmp_path)
    assert doc.stick3d.shape[0] == doc.frame_count  # the document's evaluator is up to date
    monkeypatch.setattr(
        animation.Evaluator,
        "__init__",
        lambda *_a, **_k: pytest.fail("the preview built a fresh evaluator"),
    )
    frame = 44
    pose = doc.key(frame)
    hand = pose.part("left_arm")[4] + np.array([12.0, 25.0])
    preview = doc.avatar_session.preview()
    assert preview is not None and preview.motion(frame, pose.with_point("left_arm", 4, hand))


def test_the_api_and_the_document_pose_the_avatar_alike(qtbot, tmp_path):
    path = resource_path("examples", "wave.stick")
    doc = ProjectDocument(autosave_dir=tmp_path / "autosave")
    doc.open(path)
    anim = Animation.load(path)
    whole = anim.avatar_session.motion()
    assert whole is not None and whole.frame_count == anim.settings.duration_frames
    for frame in (0, 31, 44):
        one = doc.avatar_session.motion_at(frame)
        np.testing.assert_allclose(one.world_positions[0], whole.world_positions[frame], atol=1e-9)
    part = anim.avatar_session.motion(slice(10, 20))
    np.testing.assert_allclose(part.world_positions, whole.world_positions[10:20], atol=1e-9)


def test_a_missing_avatar_falls_back_to_the_default_and_says_why(tmp_path):
    anim = Animation.new()
    anim.project.avatar = AvatarRef(str(tmp_path / "gone.glb"), {})
    session = anim.avatar_session
    assert session.avatar is not None and session.avatar.source == "default"
    assert session.error is not None and "gone.glb" in session.error
    anim.project.avatar = None
    assert session.error is None


def test_use_file_refuses_an_unusable_avatar_and_keeps_the_one_shown(tmp_path):
    anim = Animation.new()
    bad = tmp_path / "broken.obj"
    bad.write_text("o cube\n")
    session = anim.avatar_session
    before = session.avatar
    with pytest.raises(AvatarError, match="broken.obj"):
        session.use_file(bad)
    assert session.avatar is before and session.reference is None


def test_the_motion_cache_follows_the_keys(tmp_path):
    anim = Animation.new()
    anim.set_key(0, figure())
    first = anim.avatar_session.motion_at(0)
    assert anim.avatar_session.motion_at(0) is first
    anim.set_key(0, figure(30))
    assert anim.avatar_session.motion_at(0) is not first
