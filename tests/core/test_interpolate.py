import numpy as np
import pytest

from stickanimator.core.animation import Evaluator
from stickanimator.core.interpolate import evaluate
from stickanimator.core.lift import facing_at_keys
from stickanimator.core.pose import PART_INDEX, PART_NAMES

from .figures import figure, random_figure


def random_keys(rng, count=6, spacing=(5, 40)):
    frames = np.cumsum(rng.integers(*spacing, size=count))
    return {int(f): random_figure(rng).with_eyes(rng.uniform(-1, 1, 2)) for f in frames}


def limb_length(parts):  # (F, 5, 2) -> (F,)
    return np.linalg.norm(np.diff(parts, axis=1), axis=2).sum(axis=1)


def figure_height(pose):
    pts = pose.parts.reshape(-1, 2)
    return (pose.head_center[1] + pose.head_radius) - pts[:, 1].min()


@pytest.mark.parametrize("mode", ["spline", "linear"])
def test_every_key_is_reproduced_exactly(mode):
    rng = np.random.default_rng(7)
    keys = random_keys(rng)
    f = evaluate(keys, np.arange(max(keys) + 20), mode)
    for frame, pose in keys.items():
        assert np.allclose(f.parts[frame], pose.parts, atol=1e-9, rtol=0)
        assert np.allclose(f.head_center[frame], pose.head_center, atol=1e-9, rtol=0)
        assert np.allclose(f.eyes[frame], pose.eyes, atol=1e-9, rtol=0)


def swing_keys():
    # the left arm hangs down, then is raised sideways: about 180 degrees of swing
    return {0: figure(left_arm_deg=-85.0), 30: figure(left_arm_deg=80.0)}


def test_spline_keeps_limb_length_through_a_big_swing_and_linear_does_not():
    keys = swing_keys()
    frames = np.arange(31)
    rest = limb_length(keys[0].part("left_arm")[None])[0]
    spline = limb_length(evaluate(keys, frames, "spline").parts[:, 1]) / rest
    linear = limb_length(evaluate(keys, frames, "linear").parts[:, 1]) / rest
    bspline = limb_length(evaluate(keys, frames, "bspline").parts[:, 1]) / rest
    assert np.all(np.abs(spline - 1) <= 0.03)
    # the original's curves shrink the arm badly mid-swing (measured: to about 13 %)
    assert linear.min() < 0.3
    assert bspline.min() < 0.3


def test_bspline_misses_its_keys_and_spline_does_not():
    keys = {0: figure(-85.0), 15: figure(80.0), 30: figure(-85.0), 45: figure(80.0)}
    height = figure_height(keys[0])
    frames = np.arange(46)
    b = evaluate(keys, frames, "bspline")
    s = evaluate(keys, frames, "spline")
    miss_b = max(np.abs(b.parts[f] - k.parts).max() for f, k in keys.items()) / height
    miss_s = max(np.abs(s.parts[f] - k.parts).max() for f, k in keys.items()) / height
    assert miss_b > 0.05  # measured: about 13 % of the figure's height
    assert miss_s < 1e-9


def test_angles_take_the_short_way_round():
    # from pointing up-left (170 deg) to down-left (-170 deg): through 180, not through 0
    keys = {0: figure(left_arm_deg=170.0), 10: figure(left_arm_deg=190.0)}
    arm = evaluate(keys, np.arange(11), "spline").parts[:, 1]
    tip = arm[:, 4] - arm[:, 0]
    assert np.all(tip[:, 0] < 0)  # always on the left of the shoulder


def test_pose_holds_before_the_first_key_and_after_the_last():
    keys = {10: figure(-40.0), 20: figure(20.0)}
    f = evaluate(keys, np.arange(40), "spline")
    assert np.allclose(f.parts[:10], keys[10].parts)
    assert np.allclose(f.parts[21:], keys[20].parts)


def test_one_key_is_a_still_pose_and_no_key_is_the_empty_head():
    key = figure(-30.0)
    f = evaluate({5: key}, np.arange(20))
    assert np.allclose(f.parts, key.parts[None])
    empty = evaluate({}, np.arange(3))
    assert np.isnan(empty.parts).all() and not empty.drawn.any()
    assert np.allclose(empty.head_center, [[0, 120]] * 3)


def test_spline_lengths_never_overshoot_their_keys_and_the_figure_stays_joined():
    rng = np.random.default_rng(5)
    keys = random_keys(rng, count=8)
    frames = np.arange(max(keys) + 1)
    f = evaluate(keys, frames, "spline")
    seg = np.linalg.norm(np.diff(f.parts, axis=2), axis=3)  # (F, 5, 4)
    key_seg = np.stack([np.linalg.norm(np.diff(k.parts, axis=1), axis=2) for k in keys.values()])
    assert np.all(seg >= key_seg.min(axis=0) - 1e-9)
    assert np.all(seg <= key_seg.max(axis=0) + 1e-9)
    # arms hang from the shoulder, legs from the pelvis, the head sits on the neck
    assert np.allclose(f.parts[:, 1, 0], f.parts[:, 0, 1]) and np.allclose(
        f.parts[:, 3, 0], f.parts[:, 0, 4]
    )
    neck_gap = np.linalg.norm(f.head_center - f.parts[:, 0, 0], axis=1) - f.head_radius
    assert np.abs(neck_gap).max() < 0.05 * f.head_radius.mean()


def test_incomplete_keys_interpolate_each_part_over_the_keys_that_have_it():
    full = figure(-60.0)
    torso_only = full.without_part("left_arm").without_part("right_arm")
    keys = {0: full, 20: torso_only, 40: figure(30.0)}
    f = evaluate(keys, np.arange(41), "spline")
    assert f.drawn.all()
    assert np.isfinite(f.parts).all()
    # the left arm's in-between comes from frames 0 and 40 only
    two = evaluate({0: full, 40: figure(30.0)}, np.arange(41), "spline")
    assert np.allclose(f.parts[20, 1] - f.parts[20, 0, 1], two.parts[20, 1] - two.parts[20, 0, 1])


@pytest.mark.parametrize("mode", ["spline", "linear", "bspline"])
def test_incremental_evaluation_agrees_with_evaluating_everything(mode):
    rng = np.random.default_rng(21)
    keys = random_keys(rng, count=20)
    count = max(keys) + 30
    ev = Evaluator(keys, count, mode)
    ev.stick3d  # noqa: B018  (fill the caches)
    frames = sorted(keys)
    for step in range(25):
        k = frames[int(rng.integers(len(frames)))]
        part = PART_NAMES[int(rng.integers(5))]
        pose = ev.keys[k]
        current = dict(ev.keys)
        current[k] = pose.with_point(
            part, int(rng.integers(1, 5)), pose.part(part)[2] + rng.normal(0, 4, 2)
        )
        if step % 6 == 5:
            current[k] = current[k].with_depth(part, int(rng.integers(4)), int(rng.choice([-1, 1])))
        ev.set_keys(current, [k])
        fresh = Evaluator(current, count, mode)
        assert np.allclose(ev.frames2d.parts, fresh.frames2d.parts, atol=1e-9, equal_nan=True)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6, equal_nan=True)
    # adding and deleting keys too
    current = dict(ev.keys)
    del current[frames[3]]
    current[frames[10] + 1] = figure(0.0)
    ev.set_keys(current, [frames[3], frames[10] + 1])
    fresh = Evaluator(current, count, mode)
    assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6, equal_nan=True)


def test_a_limb_edit_that_turns_the_figure_round_updates_like_evaluating_everything():
    """Moving one limb to the other side can turn the figure round (lift.facing_at_keys), which
    reverses every bone's guessed depth: not an edit of that limb alone."""
    rng = np.random.default_rng(5)
    keys = random_keys(rng, count=8)
    k = sorted(keys)[4]
    keys[k] = keys[k].swapped("arms")  # arms crossed: still facing the viewer
    count = max(keys) + 10
    ev = Evaluator(keys, count)
    ev.stick3d  # noqa: B018
    current = ev.keys
    pose = current[k]
    legs = pose.parts[[PART_INDEX["left_leg"], PART_INDEX["right_leg"]]]
    # the left leg moved to beyond the right one, on the screen's left
    current[k] = pose.with_part("left_leg", legs[1, 0] + (legs[1] - legs[1, 0]) * [1.5, 1.0])
    assert facing_at_keys(np.stack([pose.parts, current[k].parts])).tolist() == [1, -1]
    ev.set_keys(current, [k])
    fresh = Evaluator(current, count)
    assert np.allclose(ev.frames2d.parts, fresh.frames2d.parts, atol=1e-9)
    assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6)


@pytest.mark.parametrize("mode", ["spline", "linear", "bspline"])
def test_keys_with_only_a_head_move_the_head(mode):
    from stickanimator.core.pose import Pose

    keys = {0: Pose().with_eyes((-1, 0)), 10: Pose(head_center=(30, 120)).with_eyes((1, 0.5))}
    ev = Evaluator(keys, 20, mode)
    assert np.isnan(ev.stick3d).all()
    assert np.allclose(ev.frames2d.head_center[[0, 10]], [[0, 120], [30, 120]])
    assert -1 < ev.frames2d.eyes[5, 0] < 1


@pytest.mark.parametrize("index", [0, 1, 2, 4])
def test_moving_a_torso_point_updates_like_evaluating_everything(index):
    """The torso fast path (limbs carried along rigidly) against a fresh evaluation, for the
    neck, the shoulder (arms move with it), the chest and the pelvis (legs move with it)."""
    rng = np.random.default_rng(index)
    keys = random_keys(rng, count=10)
    count = max(keys) + 10
    ev = Evaluator(keys, count)
    ev.stick3d  # noqa: B018
    for k in sorted(keys)[2:8]:
        current = ev.keys
        pose = current[k]
        current[k] = pose.with_point(
            "torso", index, pose.part("torso")[index] + rng.normal(0, 6, 2)
        )
        ev.set_keys(current, [k])
        fresh = Evaluator(current, count)
        assert np.allclose(ev.frames2d.parts, fresh.frames2d.parts, atol=1e-9)
        assert np.allclose(ev.frames2d.head_center, fresh.frames2d.head_center, atol=1e-9)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6)


def test_edits_next_to_a_key_missing_a_part_update_like_evaluating_everything():
    """A part erased on one key has its own, sparser sequence of keys: an edit of a
    neighbouring key reaches further for that part (found by review on jumping-jacks)."""
    rng = np.random.default_rng(8)
    keys = random_keys(rng, count=9)
    count = max(keys) + 10
    frames = sorted(keys)
    ev = Evaluator(keys, count)
    ev.stick3d  # noqa: B018
    current = ev.keys
    current[frames[4]] = current[frames[4]].without_part("right_leg")
    ev.set_keys(current, [frames[4]])
    for k, part in ((frames[3], "right_leg"), (frames[5], "torso"), (frames[4], "left_arm")):
        current = ev.keys
        pose = current[k]
        current[k] = pose.with_point(part, 3, pose.part(part)[3] + np.array([9.0, -4.0]))
        ev.set_keys(current, [k])
        fresh = Evaluator(current, count)
        assert np.allclose(ev.frames2d.parts, fresh.frames2d.parts, atol=1e-9, equal_nan=True)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6, equal_nan=True)
    # and the part drawn again: the key is complete, the fast paths come back
    current = ev.keys
    current[frames[4]] = current[frames[4]].with_part(
        "right_leg", keys[frames[4]].part("right_leg")
    )
    ev.set_keys(current, [frames[4]])
    fresh = Evaluator(current, count)
    assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6, equal_nan=True)


def test_a_copied_evaluator_is_independent_and_stays_exact():
    rng = np.random.default_rng(12)
    keys = random_keys(rng, count=8)
    count = max(keys) + 10
    ev = Evaluator(keys, count)
    before = ev.stick3d.copy()
    twin = ev.copy()
    k = sorted(keys)[3]
    edited = twin.keys
    edited[k] = edited[k].with_point("left_arm", 4, edited[k].part("left_arm")[4] + 7)
    twin.set_keys(edited, [k])
    assert np.array_equal(ev.stick3d, before)  # the original is untouched
    assert np.allclose(twin.stick3d, Evaluator(edited, count).stick3d, atol=1e-6)
    assert not np.allclose(twin.stick3d, before, equal_nan=True)


def test_key_arrays_of_an_edit_are_the_stacked_keys_with_the_edited_rows_replaced():
    from stickanimator.core.interpolate import KeyArrays

    rng = np.random.default_rng(7)
    keys = {f: random_figure(rng).with_eyes(rng.uniform(-1, 1, 2)) for f in (0, 15, 30, 45)}
    before = KeyArrays.from_keys(keys)
    edited = dict(keys)
    pose = edited[30]
    edited[30] = pose.with_point("left_leg", 2, pose.part("left_leg")[2] + 9.0).with_facing(90.0)
    got = before.replaced(edited, [30])
    want = KeyArrays.from_keys(edited)
    for name in KeyArrays.__dataclass_fields__:
        assert np.array_equal(getattr(got, name), getattr(want, name), equal_nan=True), name
    assert np.array_equal(before.parts, KeyArrays.from_keys(keys).parts)  # old ones left alone
    # a key added or removed is not an edit of the same keys
    assert before.replaced({**keys, 60: keys[0]}, [60]) is None
    assert before.replaced({f: p for f, p in keys.items() if f != 15}, [15]) is None


def test_removing_every_key_leaves_the_default_figure_like_a_fresh_evaluation():
    """Deleting the last key (or every key at once) after the animation was lifted: the facing
    the keys were lifted with has no key left to compare with (this crashed the edit path)."""
    for frames in ([0], [0, 15]):
        keys = {f: figure() for f in frames}
        ev = Evaluator(keys, 30)
        ev.stick3d  # noqa: B018  (lifted: the facing of its keys is known)
        ev.set_keys({}, frames)
        fresh = Evaluator({}, 30)
        assert np.allclose(ev.frames2d.parts, fresh.frames2d.parts, equal_nan=True)
        assert np.allclose(ev.stick3d, fresh.stick3d, equal_nan=True)
