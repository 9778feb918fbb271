"""The reference under the sketch in the document: load, place, remove and trace, each one
undo command; placement merges only within one live gesture; the path is absolute in memory
and relative when written; a missing file opens with a warning and is written back."""

from __future__ import annotations

import json

import pytest

from stickanimator.core.project import ReferenceRef
from stickanimator.document.reference_edits import REFERENCE_FIT_HEIGHT
from stickanimator.io.stickfile import dumps_project, loads_project
from tests.document.conftest import figure
from tests.reference_media import make_picture, make_video


def saved(doc, path):
    doc.save(path)
    return path.read_bytes()


def test_load_is_one_undo_step_fitted_and_centred(doc, tmp_path):
    picture = make_picture(tmp_path / "ref.png", (80, 120))
    result = doc.set_reference(picture)
    assert result.accepted
    ref = doc.reference
    assert ref.path == str(picture.absolute())
    assert ref.scale == pytest.approx(REFERENCE_FIT_HEIGHT / 120)
    assert (ref.opacity, ref.offset) == (0.5, (0.0, 0.0))
    assert doc.undo_stack.count() == 1 and doc.undo_stack.undoText() == "Load Reference"
    doc.undo_stack.undo()
    assert doc.reference is None
    doc.undo_stack.redo()
    assert doc.reference == ref


def test_a_file_that_cannot_be_shown_is_refused_and_the_old_one_stays(doc, tmp_path):
    doc.set_reference(make_picture(tmp_path / "ref.png"))
    before = doc.reference
    junk = tmp_path / "notes.mp4"
    junk.write_text("hello")
    result = doc.set_reference(junk)
    assert not result.accepted and result.reason.endswith(".")
    assert "notes.mp4" in result.reason and "\n" not in result.reason
    missing = doc.set_reference(tmp_path / "gone.jpg")
    assert not missing.accepted and "missing" in missing.reason
    assert doc.reference == before and doc.undo_stack.count() == 1


def test_placement_edits_are_one_step_each_and_merge_only_within_a_gesture(doc, tmp_path):
    doc.set_reference(make_picture(tmp_path / "ref.png"))
    assert doc.set_reference_placement(opacity=0.3).accepted
    assert doc.set_reference_placement(opacity=0.4).accepted
    assert doc.undo_stack.count() == 3  # outside a gesture nothing merges
    with doc.gesture():
        for x in range(1, 30):
            doc.set_reference_placement(offset=(x, -x))
    assert doc.undo_stack.count() == 4 and doc.undo_stack.undoText() == "Move Reference"
    assert doc.reference.offset == (29.0, -29.0)
    doc.undo_stack.undo()
    assert doc.reference.offset == (0.0, 0.0) and doc.reference.opacity == 0.4
    with doc.gesture():  # a gesture that ends where it started leaves no step
        doc.set_reference_placement(scale=2.0)
        doc.set_reference_placement(scale=doc.undo_stack.command(0).after.scale)
    assert doc.undo_stack.count() == 3


def test_bad_placement_values_are_refused_with_a_sentence(doc, tmp_path):
    assert "load one first" in doc.set_reference_placement(opacity=0.5).reason
    doc.set_reference(make_picture(tmp_path / "ref.png"))
    for change in ({"opacity": 1.5}, {"scale": 0.0}, {"offset": (float("nan"), 0.0)}):
        result = doc.set_reference_placement(**change)
        assert not result.accepted and result.reason.endswith("."), change
    assert doc.set_reference_placement(opacity=0.5).unchanged  # already 0.5


def test_remove_and_undo_back_to_byte_identical_files(doc, tmp_path):
    doc.paste_keys({0: figure()})
    doc.set_reference(make_picture(tmp_path / "ref.png"))
    doc.set_reference_placement(scale=1.5)
    before = saved(doc, tmp_path / "p.stick")
    assert doc.remove_reference().accepted
    removed = saved(doc, tmp_path / "p.stick")
    assert json.loads(removed)["reference"] is None
    doc.undo_stack.undo()
    assert saved(doc, tmp_path / "p.stick") == before
    doc.undo_stack.redo()
    assert saved(doc, tmp_path / "p.stick") == removed
    assert not doc.remove_reference().accepted


def test_path_is_relative_when_written_and_absolute_when_read(doc, tmp_path):
    folder = tmp_path / "project"
    (folder / "refs").mkdir(parents=True)
    picture = make_picture(folder / "refs" / "walk.png")
    doc.set_reference(picture)
    data = json.loads(saved(doc, folder / "p.stick"))
    assert data["version"] == 2
    assert data["reference"] == {
        "path": "refs/walk.png",
        "opacity": 0.5,
        "scale": doc.reference.scale,
        "offset": [0.0, 0.0],
    }
    moved = tmp_path / "moved"
    doc.close_file()  # the user closes the project, moves its folder and opens it again
    (folder).rename(moved)
    doc.open(moved / "p.stick")
    assert doc.reference.path == str((moved / "refs" / "walk.png").absolute())
    assert doc.warnings == []


def test_a_missing_reference_opens_with_a_warning_and_is_written_back(doc, tmp_path):
    doc.set_reference(make_picture(tmp_path / "ref.png"))
    original = saved(doc, tmp_path / "p.stick")
    (tmp_path / "ref.png").unlink()
    warnings = []
    doc.warning.connect(warnings.append)
    doc.open(tmp_path / "p.stick")
    assert len(warnings) == 1 and "ref.png" in warnings[0] and "missing" in warnings[0]
    assert doc.reference is not None  # kept
    doc.save()
    assert (tmp_path / "p.stick").read_bytes() == original


def test_version_1_files_migrate_to_no_reference():
    v1 = dumps_project(loads_project(_v1_text()))
    assert json.loads(v1)["version"] == 2 and json.loads(v1)["reference"] is None
    assert loads_project(_v1_text()).reference is None


def test_reference_round_trips_through_the_file():
    project = loads_project(_v1_text())
    project.reference = ReferenceRef("clips/run.mp4", 0.25, 0.75, (12.5, -40.0))
    text = dumps_project(project)
    assert loads_project(text).reference == project.reference
    assert dumps_project(loads_project(text)) == text


@pytest.mark.parametrize(
    ("reference", "words"),
    [
        ({"path": "a.png", "opacity": 2, "scale": 1, "offset": [0, 0]}, "opacity"),
        ({"path": "a.png", "opacity": 0.5, "scale": 0, "offset": [0, 0]}, "scale"),
        ({"path": "", "opacity": 0.5, "scale": 1, "offset": [0, 0]}, "path"),
        ({"path": "a.png", "opacity": 0.5, "scale": 1}, "offset"),
        ({"path": "a.png", "opacity": 0.5, "scale": 1, "offset": [0, 0], "x": 1}, "x"),
    ],
)
def test_bad_references_in_a_file_are_refused_with_a_sentence(reference, words):
    from stickanimator.io.stickfile import StickFileError, dumps_project

    data = json.loads(dumps_project(loads_project(_v1_text())))  # a valid version 2 file
    data.update(reference=reference)
    with pytest.raises(StickFileError) as caught:
        loads_project(json.dumps(data))
    assert "reference" in str(caught.value) and words in str(caught.value)


def test_trace_keys_is_one_command_replacing_keys_undo_restores_them(doc, tmp_path):
    doc.paste_keys({10: figure(5.0)})
    before = saved(doc, tmp_path / "p.stick")
    result = doc.trace_keys({0: figure(), 10: figure(-5.0), 20: figure(2.0)})
    assert result.accepted and doc.undo_stack.undoText() == "Trace 3 Keys"
    assert doc.key_frames() == [0, 10, 20] and doc.key(10) == figure(-5.0)
    after = saved(doc, tmp_path / "p.stick")
    doc.undo_stack.undo()
    assert saved(doc, tmp_path / "p.stick") == before
    doc.undo_stack.redo()
    assert saved(doc, tmp_path / "p.stick") == after
    assert doc.trace_keys({0: figure()}).unchanged  # the same pose is there already
    assert not doc.trace_keys({doc.frame_count: figure()}).accepted


def test_a_video_reference_loads_at_its_size(doc, tmp_path):
    doc.set_reference(make_video(tmp_path / "clip.mp4"))
    assert doc.reference.scale == pytest.approx(REFERENCE_FIT_HEIGHT / 48)


def _v1_text() -> str:
    return json.dumps(
        {
            "format": "stickanimator",
            "version": 1,
            "settings": {
                "fps": 30,
                "duration_frames": 60,
                "interpolation": "spline",
                "proportions": "adult",
                "root_motion": True,
            },
            "avatar": None,
            "keyframes": [],
        }
    )
