"""Easing per key: linear, smooth, hold and spline for the motion leaving a key."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.animation import Evaluator
from stickanimator.core.interpolate import evaluate, rig_from_points
from stickanimator.core.pose import EASINGS, PART_NAMES, Pose

from .figures import figure, random_figure


def arm_keys(easing=None):
    """Three keys of a waving arm, at frames 0, 20, 40; the middle key has `easing`."""
    return {
        0: figure(-60.0),
        20: figure(60.0).with_easing(easing),
        40: figure(-30.0),
    }


def arm_angle(frames2d) -> np.ndarray:
    """(F,) the left arm's first segment angle, degrees."""
    ang, _ = rig_from_points(frames2d.parts[:, PART_NAMES.index("left_arm")])
    return np.degrees(np.unwrap(ang[:, 0]))


def test_hold_keeps_the_pose_until_the_next_key():
    keys = arm_keys("hold")
    f = evaluate(keys, np.arange(41))
    assert np.allclose(f.parts[20:40], keys[20].parts, atol=1e-9)
    assert np.allclose(f.parts[40], keys[40].parts, atol=1e-9)
    # the motion into the held key is untouched
    plain = evaluate(arm_keys(None), np.arange(41))
    assert np.allclose(f.parts[:21], plain.parts[:21], atol=1e-9)


def test_linear_moves_at_constant_speed_and_smooth_rests_at_both_keys():
    lin = arm_angle(evaluate(arm_keys("linear"), np.arange(41)))[20:41]
    steps = np.diff(lin)
    assert np.allclose(steps, steps[0], atol=1e-9)
    smooth = arm_angle(evaluate(arm_keys("smooth"), np.arange(41)))[20:41]
    s = np.abs(np.diff(smooth))
    assert s[0] < 0.2 * s[10] and s[-1] < 0.2 * s[10]  # slow out, slow in
    assert smooth[0] == pytest.approx(lin[0]) and smooth[-1] == pytest.approx(lin[-1])
    assert smooth[10] == pytest.approx(lin[10])  # half-way in time is half-way


@pytest.mark.parametrize("easing", EASINGS)
def test_every_easing_meets_every_key_and_keeps_lengths_within_the_keys(easing):
    rng = np.random.default_rng(4)
    frames = np.cumsum(rng.integers(5, 30, size=8))
    keys = {int(f): random_figure(rng).with_easing(easing if i % 2 else None)
            for i, f in enumerate(frames)}  # fmt: skip
    f = evaluate(keys, np.arange(frames[-1] + 1))
    for k, pose in keys.items():
        assert np.allclose(f.parts[k], pose.parts, atol=1e-9)
    _, lengths = rig_from_points(f.parts)
    key_lengths = np.stack([rig_from_points(p.parts)[1] for p in keys.values()])
    assert np.all(lengths <= key_lengths.max(axis=0) + 1e-9)
    assert np.all(lengths >= key_lengths.min(axis=0) - 1e-9)


def test_an_easing_edit_updates_like_evaluating_everything():
    rng = np.random.default_rng(8)
    frames = np.cumsum(rng.integers(5, 30, size=12))
    keys = {int(f): random_figure(rng) for f in frames}
    count = int(frames[-1]) + 20
    ev = Evaluator(keys, count, "spline")
    ev.stick3d  # noqa: B018  (fill the caches)
    current = dict(keys)
    for step in range(8):
        k = int(frames[int(rng.integers(len(frames)))])
        current[k] = current[k].with_easing(EASINGS[step % 4])
        ev.set_keys(current, [k])
        fresh = Evaluator(current, count, "spline")
        assert np.allclose(ev.frames2d.parts, fresh.frames2d.parts, atol=1e-9, equal_nan=True)
        # depth is sqrt(L^2 - l^2): where a bone is drawn at full length, rounding of 1e-14 in l
        # shows as 1e-6 in depth, whichever path computed it
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-5, equal_nan=True)


def test_a_pose_refuses_an_unknown_easing():
    with pytest.raises(ValueError, match="easing"):
        Pose(easing="bounce")
