"""Two methods, one answer: the vectorised engine and the same work done frame by frame and
point by point in plain Python (benchmarks/looped_engine.py, the benchmark's baseline)."""

import numpy as np

from benchmarks.looped_engine import looped_frames
from stickanimator.core.animation import Evaluator

from .test_interpolate import random_keys


def test_vectorised_and_looped_engines_agree():
    rng = np.random.default_rng(17)
    keys = random_keys(rng, count=12)
    count = max(keys) + 15
    looped = looped_frames(keys, count)
    ours = Evaluator(keys, count).stick3d
    assert np.allclose(ours[..., :2], looped[..., :2], atol=1e-9)
    # depth: sqrt(L² - l²) turns rounding of 1e-14 in a bone lying flat into ~1e-6
    assert np.allclose(ours[..., 2], looped[..., 2], atol=1e-5)
