"""Random sequences of edits, undos and redos (hypothesis).

The saved bytes (dumps_project) are the document's truth: undoing everything gives the
starting bytes back, redoing everything the final ones, and at any point of undo/redo the
document equals the one reached by the edits that led to that point of the stack. The
evaluation caches must agree with a fresh evaluation of the same keys.
"""

from __future__ import annotations

import os

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stickanimator.core.animation import Evaluator
from stickanimator.core.pose import PART_NAMES
from stickanimator.document import ProjectDocument
from stickanimator.io.stickfile import dumps_project, loads_project

from .conftest import TORSO, figure, limb_strokes

DURATION = 40
EXAMPLES = int(os.environ.get("STICK_UNDO_EXAMPLES", "150"))
POSES = [figure(dx) for dx in (-20.0, 0.0, 15.0, 30.0)] + [
    figure(5.0).without_part("left_leg"),
    figure(-5.0).cleared(),
]
STROKES = [TORSO, *limb_strokes(), *limb_strokes(12.0)]

frames = st.integers(0, DURATION - 1)
parts = st.sampled_from(PART_NAMES)
coords = st.floats(-150, 150, allow_nan=False).map(lambda v: round(v, 2))

edits = st.one_of(
    st.tuples(st.just("add_stroke"), frames, st.integers(0, len(STROKES) - 1)),
    st.tuples(st.just("move_point"), frames, parts, st.integers(0, 4), coords, coords),
    # rounded: subnormal eyes make scipy's PCHIP warn (reported to core)
    st.tuples(st.just("set_eyes"), frames, *[st.floats(-1, 1).map(lambda v: round(v, 3))] * 2),
    st.tuples(st.just("erase_part"), frames, parts),
    st.tuples(st.just("clear_pose"), frames),
    st.tuples(st.just("add_key"), frames),
    st.tuples(st.just("delete_keys"), st.lists(frames, max_size=3)),
    st.tuples(st.just("move_key"), frames, frames),
    st.tuples(st.just("move_keys"), st.lists(frames, min_size=1, max_size=3), st.integers(-5, 5)),
    st.tuples(st.just("duplicate_key"), frames, frames),
    st.tuples(
        st.just("paste_keys"),
        st.dictionaries(st.integers(0, DURATION + 5), st.integers(0, len(POSES) - 1), max_size=3),
    ),
    st.tuples(st.just("swap_sides"), frames, st.sampled_from(["arms", "legs"])),
    st.tuples(st.just("set_depth"), frames, parts, st.integers(0, 3), st.integers(-1, 1)),
    st.tuples(st.just("fps"), st.sampled_from([10, 12, 24, 30, 60])),
    st.tuples(st.just("duration"), st.integers(20, DURATION)),
    st.tuples(st.just("interpolation"), st.sampled_from(["spline", "linear", "bspline"])),
    st.tuples(st.just("root_motion"), st.booleans()),
)
steps = st.lists(
    st.one_of(edits, edits, edits, st.just(("undo",)), st.just(("redo",))),
    min_size=1,
    max_size=40,
)


def apply(doc: ProjectDocument, step: tuple) -> None:
    name, *args = step
    if name == "undo":
        doc.undo_stack.undo()
    elif name == "redo":
        doc.undo_stack.redo()
    elif name == "add_stroke":
        doc.add_stroke(args[0], STROKES[args[1]])
    elif name == "move_point":
        doc.move_point(args[0], args[1], args[2], (args[3], args[4]))
    elif name == "set_eyes":
        doc.set_eyes(args[0], (args[1], args[2]))
    elif name == "paste_keys":
        doc.paste_keys({f: POSES[i] for f, i in args[0].items()})
    elif name in ("fps", "duration", "interpolation", "root_motion"):
        field = {"fps": "fps", "duration": "duration_frames"}.get(name, name)
        doc.set_settings(**{field: args[0]})
    else:
        getattr(doc, name)(*args)


def start(initial: int) -> ProjectDocument:
    doc = ProjectDocument()
    doc.set_settings(duration_frames=DURATION)
    if initial:
        doc.paste_keys({0: POSES[0], 20: POSES[initial % len(POSES)]})
    doc.undo_stack.clear()
    return doc


def text(doc: ProjectDocument) -> str:
    return dumps_project(doc.project)


def check_cache(doc: ProjectDocument) -> None:
    s = doc.settings
    fresh = Evaluator(doc.project.keys, s.duration_frames, s.interpolation, s.proportions)
    for frame in sorted({0, doc.frame_count // 3, doc.frame_count - 1}):
        # keys come back exactly; in-betweens to rounding (the engine's torso fast path
        # carries limbs along by adding the joint's move, 1e-14 off a fresh evaluation)
        a, b = doc.pose_at(frame), fresh.pose_at(frame)
        if doc.is_key(frame):
            assert a == b, frame
        for field in ("head_center", "head_radius", "eyes", "parts", "depth"):
            np.testing.assert_allclose(
                getattr(a, field),
                getattr(b, field),
                rtol=0,
                atol=1e-9,
                equal_nan=True,
                err_msg=f"frame {frame}: {field}",
            )
        np.testing.assert_allclose(
            doc.stick3d_at(frame), fresh.stick3d_at(frame), rtol=1e-9, atol=1e-9, equal_nan=True
        )


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(initial=st.integers(0, 3), steps=steps, warm=st.booleans())
def test_undo_redo_agrees_with_the_edits(qapp, initial, steps, warm):
    doc = start(initial)
    stack = doc.undo_stack
    states = [text(doc)]  # states[i]: the document with i commands done
    if warm:
        doc.stick3d_at(0)  # evaluate everything, so edits take the in-place update path
    for step in steps:
        index_before, count_before = stack.index(), stack.count()
        apply(doc, step)
        index, now = stack.index(), text(doc)
        if step[0] in ("undo", "redo"):
            assert now == states[index], step
        elif index == index_before and stack.count() == count_before and now == states[index]:
            pass  # refused: nothing pushed, nothing changed
        elif index < index_before:
            # merged back to where the previous command started: Qt dropped it
            assert now == states[index], step
            states = states[: index + 1]
        else:  # a new command (the redo tail is gone), or one merged into the top
            assert stack.count() == index
            states = states[:index] + [now]
    final_index = stack.index()
    assert text(doc) == states[final_index]
    # undo everything: the starting bytes; redo everything: the newest state
    stack.setIndex(0)
    assert text(doc) == states[0]
    check_cache(doc)
    stack.setIndex(stack.count())
    assert text(doc) == states[stack.count()]
    # jump around: every index shows the state recorded there
    for i in (stack.count() // 2, 1, stack.count(), 0):
        i = min(i, stack.count())
        stack.setIndex(i)
        assert text(doc) == states[i]
    stack.setIndex(final_index)
    check_cache(doc)
    # what is saved reads back to the same bytes
    assert dumps_project(loads_project(text(doc))) == text(doc)
    doc.deleteLater()


@settings(max_examples=max(EXAMPLES // 3, 10), deadline=None)
@given(initial=st.integers(0, 3), steps=st.lists(edits, min_size=1, max_size=20))
def test_replaying_a_prefix_gives_the_state_at_that_index(qapp, initial, steps):
    doc = start(initial)
    after_step = []
    for step in steps:
        apply(doc, step)
        after_step.append((doc.undo_stack.index(), text(doc)))
    for k in (len(steps) // 2, len(steps)):
        replay = start(initial)
        for step in steps[:k]:
            apply(replay, step)
        expected = after_step[k - 1][1] if k else text(start(initial))
        assert text(replay) == expected
        replay.deleteLater()
    # the stack at its final index is the full replay; undo to any earlier index and redo
    # back gives it again
    final_index, final = after_step[-1]
    assert doc.undo_stack.index() == final_index
    doc.undo_stack.setIndex(0)
    doc.undo_stack.setIndex(final_index)
    assert text(doc) == final
    doc.deleteLater()


avatar_steps = st.lists(
    st.one_of(
        st.tuples(st.just("avatar"), st.booleans()),
        st.tuples(st.just("mapping"), st.sampled_from(["short_arm", "reset", "bad"])),
        st.tuples(st.just("paste_keys"), st.dictionaries(frames, st.integers(0, 3), max_size=2)),
        st.just(("undo",)),
        st.just(("redo",)),
    ),
    min_size=1,
    max_size=12,
)


@settings(
    max_examples=max(EXAMPLES // 6, 10),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(steps=avatar_steps)
def test_avatar_and_mapping_edits_undo_to_the_same_bytes(qapp, steps):
    from stickanimator.resources import resource_path

    hero = str(resource_path("avatars", "default.glb"))
    doc = start(1)
    states = [text(doc)]
    for step in steps:
        name = step[0]
        if name == "avatar":
            doc.set_avatar(hero if step[1] else None)
        elif name == "mapping":
            chain = {"short_arm": ["LeftLowerArm", "LeftHand"], "reset": None, "bad": ["Nope"]}
            doc.set_mapping({"left_arm": chain[step[1]]})
        else:
            apply(doc, step)
        index = doc.undo_stack.index()
        # a pushed command drops the redo tail: keep one state per command on the stack
        states = states[: doc.undo_stack.count() + 1]
        if name in ("undo", "redo") or text(doc) == states[min(index, len(states) - 1)]:
            assert text(doc) == states[index]
        else:
            states = states[:index] + [text(doc)]
    doc.undo_stack.setIndex(0)
    assert text(doc) == states[0] and doc.avatar_ref is None
    doc.undo_stack.setIndex(doc.undo_stack.count())
    assert text(doc) == states[-1]
    doc.deleteLater()
