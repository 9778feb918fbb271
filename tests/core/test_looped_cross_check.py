"""Two methods, one answer: the vectorised engine and the same work done frame by frame and
point by point in plain Python (benchmarks/looped_engine.py, the benchmark's baseline)."""

import numpy as np

from benchmarks.looped_engine import looped_frames
from stickanimator.core.animation import Evaluator

from .test_interpolate import random_keys


def assert_engines_agree(ours: np.ndarray, looped: np.ndarray) -> None:
    """The vectorised and looped engines' 3D frames: x and y to rounding; depth to 1e-5,
    since sqrt(L² - l²) turns rounding of 1e-14 in a bone lying flat into ~1e-6."""
    assert np.allclose(ours[..., :2], looped[..., :2], atol=1e-9)
    assert np.allclose(ours[..., 2], looped[..., 2], atol=1e-5)


def test_vectorised_and_looped_engines_agree():
    rng = np.random.default_rng(17)
    keys = random_keys(rng, count=12)
    count = max(keys) + 15
    assert_engines_agree(Evaluator(keys, count).stick3d, looped_frames(keys, count))


def test_the_engines_agree_on_keys_drawn_by_a_shaky_hand():
    """The same with every limb point after the first jittered (the strokes' noise > 0: limbs
    read straight within a tolerance set by it, and bent ones take their mean depth)."""
    from stickanimator.core.lift import drawing_noise

    rng = np.random.default_rng(18)
    keys = random_keys(rng, count=12)
    for f, pose in keys.items():
        for part in ("left_arm", "right_arm", "left_leg", "right_leg"):
            for k in range(1, 5):
                pose = pose.with_point(part, k, pose.part(part)[k] + rng.normal(0, 1.0, 2))
        keys[f] = pose
    assert drawing_noise(np.stack([p.parts for p in keys.values()])) > 0
    count = max(keys) + 15
    assert_engines_agree(Evaluator(keys, count).stick3d, looped_frames(keys, count))


def test_the_engines_agree_on_a_figure_drawn_flat_by_a_shaky_hand():
    """Limbs drawn the same in several keys by a shaky hand lie flat where drawn at their
    length (lift.depth_noise), bent or straight, while the limbs drawn otherwise keep the mean
    depth over the lengths their noisy drawing allows: the reference engine alike."""
    from stickanimator.core.lift import drawing_noise

    from .figures import figure
    from .test_lift_sparse import _jittered, _traced_arm

    keys = {12 * i: _traced_arm(figure(), 40.0, 50.0, 60.0) for i in range(3)}
    keys[36] = _traced_arm(figure(-20.0, -160.0, left_leg=(60.0, -70.0)), 40.0, 50.0, 75.0)
    keys = _jittered(keys, 1.0, seed=2)
    count = 50
    ev = Evaluator(keys, count)
    assert drawing_noise(ev.key_arrays.parts) > 0
    assert (ev.depth_noise[2:] == 0).any() and (ev.depth_noise[2:] > 0).any()
    assert_engines_agree(ev.stick3d, looped_frames(keys, count))
