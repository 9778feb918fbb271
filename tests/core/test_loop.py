"""A looped playback range: its in-betweens are cyclic, so the loop plays with no pop."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.animation import Evaluator
from stickanimator.core.pose import PART_NAMES

from .figures import figure, random_figure


def steps(parts: np.ndarray) -> np.ndarray:
    """(F-1,) the largest point move from each frame to the next."""
    return np.abs(np.diff(parts, axis=0)).reshape(len(parts) - 1, -1).max(axis=1)


def wave_keys():
    return {0: figure(-60.0), 10: figure(40.0), 20: figure(-20.0), 30: figure(60.0)}


def test_a_looped_range_flows_from_its_last_frame_into_its_first():
    keys = wave_keys()
    ev = Evaluator(keys, 60)
    ev.set_cycle((0, 39))
    parts = ev.frames2d.parts[:40]
    inside = steps(parts).max()
    seam = np.abs(parts[0] - parts[39]).max()
    assert seam <= inside + 1e-9
    # keys are still met
    for f, pose in keys.items():
        assert np.allclose(parts[f], pose.parts, atol=1e-9)
    # without the loop, the range holds its last key and pops back at the seam
    plain = Evaluator(keys, 60).frames2d.parts[:40]
    assert np.abs(plain[0] - plain[39]).max() > 3 * inside


def test_lengths_stay_within_the_keys_across_the_seam():
    ev = Evaluator(wave_keys(), 40)
    ev.set_cycle((0, 39))
    arm = ev.frames2d.parts[:, PART_NAMES.index("left_arm")]
    lengths = np.linalg.norm(np.diff(arm, axis=1), axis=2)
    key = np.linalg.norm(np.diff(figure(0.0).part("left_arm"), axis=0), axis=1)
    assert np.allclose(lengths, key, atol=1e-9)


def test_edits_in_a_loop_update_like_evaluating_everything():
    rng = np.random.default_rng(12)
    frames = np.cumsum(rng.integers(4, 20, size=10))
    keys = {int(f): random_figure(rng) for f in frames}
    count = int(frames[-1]) + 30
    cycle = (int(frames[2]) - 3, int(frames[7]) + 5)
    ev = Evaluator(keys, count)
    ev.set_cycle(cycle)
    ev.stick3d  # noqa: B018  (fill the caches)
    current = dict(keys)
    for step in range(10):
        k = int(frames[int(rng.integers(len(frames)))])
        part = PART_NAMES[int(rng.integers(5))]
        pose = current[k]
        current[k] = pose.with_point(part, 3, pose.part(part)[3] + rng.normal(0, 5, 2))
        ev.set_keys(current, [k])
        fresh = Evaluator(current, count)
        fresh.set_cycle(cycle)
        assert np.allclose(ev.frames2d.parts, fresh.frames2d.parts, atol=1e-9, equal_nan=True)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-5, equal_nan=True), step


def test_a_loop_needs_a_range():
    ev = Evaluator(wave_keys(), 40)
    with pytest.raises(ValueError):
        ev.set_cycle((10, 10))
    ev.set_cycle(None)
    assert ev.cycle is None
