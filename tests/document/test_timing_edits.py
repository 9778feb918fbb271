"""The document's timing edits: set_easing (one command for the selected keys) and
set_playback (range, loop, speed), their refusals, undo to the same bytes, and the looped
range that makes the document's evaluator cyclic."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.animation import Evaluator
from stickanimator.io.stickfile import dumps_project

from .conftest import figure


@pytest.fixture
def doc(qapp):
    from stickanimator.document import ProjectDocument

    document = ProjectDocument()
    document.paste_keys({0: figure(-40), 10: figure(30), 20: figure(-10), 30: figure(50)})
    document.undo_stack.clear()
    yield document
    document.autosave.discard()
    document.deleteLater()


def test_set_easing_is_one_command_and_changes_the_in_betweens(doc):
    before = dumps_project(doc.project)
    plain = np.array(doc.frames2d.parts[10:20])
    result = doc.set_easing([10, 20], "hold")
    assert result.accepted and doc.undo_stack.count() == 1
    assert doc.undo_stack.text(0) == "Set Easing of 2 Keys to Hold"
    held = np.array(doc.frames2d.parts[10:20])
    assert np.allclose(held, held[0], equal_nan=True)  # the pose holds until frame 20
    assert not np.allclose(plain, held, equal_nan=True)
    doc.undo_stack.undo()
    assert dumps_project(doc.project) == before
    assert np.allclose(doc.frames2d.parts[10:20], plain, equal_nan=True)


@pytest.mark.parametrize(
    ("frames", "easing", "reason"),
    [
        ([10], "bouncy", '"bouncy" is not an easing'),
        ([5], "hold", "Frame 5 is not a key."),
        ([], "hold", "Select a key"),
    ],
)
def test_set_easing_refuses_with_a_sentence(doc, frames, easing, reason):
    result = doc.set_easing(frames, easing)
    assert not result.accepted and reason in result.reason
    assert doc.undo_stack.count() == 0


def test_setting_the_same_easing_again_is_unchanged(doc):
    assert doc.set_easing([0], None).unchanged


def test_set_playback_undo_texts_and_refusals(doc):
    before = dumps_project(doc.project)
    assert doc.set_playback(end=39)
    assert doc.set_playback(loop=True)
    assert doc.set_playback(speed=0.25)
    texts = [doc.undo_stack.text(i) for i in range(doc.undo_stack.count())]
    assert texts == ["Set Playback End", "Turn Loop On", "Change Playback Speed"]
    assert "outside the animation" in doc.set_playback(start=500).reason
    assert "end after it starts" in doc.set_playback(start=39).reason
    assert "speed" in doc.set_playback(speed=3).reason
    assert "not a playback setting" in doc.set_playback(rate=2).reason
    while doc.undo_stack.canUndo():
        doc.undo_stack.undo()
    assert dumps_project(doc.project) == before


def test_a_looped_range_is_cyclic_in_the_document_and_flows_across_its_seam(doc):
    doc.set_playback(end=39, loop=True)
    assert doc.evaluator.cycle == (0, 39)
    parts = np.nan_to_num(np.array(doc.frames2d.parts[:40]))
    inside = np.abs(np.diff(parts, axis=0)).max()
    seam = np.abs(parts[0] - parts[39]).max()
    assert seam <= inside + 1e-9
    fresh = Evaluator(doc.project.keys, doc.frame_count)
    fresh.set_cycle((0, 39))
    assert np.allclose(doc.frames2d.parts, fresh.frames2d.parts, equal_nan=True)
    # an edit while looped updates like a fresh evaluation
    doc.move_point(20, "left_arm", 4, (90.0, 10.0))
    fresh.set_keys(doc.project.keys)
    assert np.allclose(doc.frames2d.parts, fresh.frames2d.parts, equal_nan=True)


def test_a_new_frame_rate_keeps_the_range_in_seconds(doc):
    doc.set_playback(start=6, end=24)
    doc.set_settings(fps=60)
    playback = doc.settings.playback
    assert (playback.start, playback.end) == (12, 48)
