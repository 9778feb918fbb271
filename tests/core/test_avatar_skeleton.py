"""Skeleton data and forward kinematics, cross-checked against a per-joint recursion."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stickanimator.core.skeleton import (
    Skeleton,
    SkinnedMesh,
    matrices_from_trs,
    trs_from_matrix,
    world_matrices_from_local,
)


def random_skeleton(n=12, seed=0) -> Skeleton:
    rng = np.random.default_rng(seed)
    parents = np.array([-1] + [int(rng.integers(0, j)) for j in range(1, n)])
    return Skeleton(
        names=[f"j{i}" for i in range(n)],
        parents=parents,
        rest_translations=rng.normal(size=(n, 3)),
        rest_rotations=Rotation.random(n, random_state=seed).as_quat(),
        rest_scales=rng.uniform(0.5, 2.0, size=(n, 3)),
    )


def test_world_matrices_match_a_recursive_product():
    sk = random_skeleton()
    local = sk.rest_local_matrices()

    def world(j):
        return local[j] if sk.parents[j] < 0 else world(sk.parents[j]) @ local[j]

    expected = np.stack([world(j) for j in range(sk.n_joints)])
    np.testing.assert_allclose(sk.rest_world_matrices(), expected, atol=1e-12)


def test_world_matrices_vectorised_over_frames():
    sk = random_skeleton(8, seed=2)
    q = Rotation.random(5 * 8, random_state=3).as_quat().reshape(5, 8, 4)
    batch = sk.world_matrices(q, np.arange(15.0).reshape(5, 3))
    for f in range(5):
        local = matrices_from_trs(sk.rest_translations, q[f], sk.rest_scales)
        one = world_matrices_from_local(sk.parents, local)
        one[:, :3, 3] += np.arange(15.0).reshape(5, 3)[f]
        np.testing.assert_allclose(batch[f], one, atol=1e-12)


def test_trs_round_trip():
    rng = np.random.default_rng(4)
    for _ in range(20):
        t, q, s = (
            rng.normal(size=3),
            Rotation.random(random_state=int(rng.integers(1000))).as_quat(),
            rng.uniform(0.2, 3, 3),
        )
        m = matrices_from_trs(t, q, s)
        t2, q2, s2 = trs_from_matrix(m)
        np.testing.assert_allclose(matrices_from_trs(t2, q2, s2), m, atol=1e-10)


def test_shapes_are_checked_with_the_bad_shape_named():
    with pytest.raises(ValueError, match=r"rest_rotations must have shape \(2, 4\)"):
        Skeleton(["a", "b"], [-1, 0], np.zeros((2, 3)), np.zeros((2, 3)), np.ones((2, 3)))
    with pytest.raises(ValueError, match="parents before children"):
        Skeleton(
            ["a", "b"], [1, -1], np.zeros((2, 3)), np.tile([0, 0, 0, 1.0], (2, 1)), np.ones((2, 3))
        )
    with pytest.raises(ValueError, match=r"weights must have shape"):
        SkinnedMesh(
            np.zeros((3, 3)),
            np.zeros((3, 3)),
            [[0, 1, 2]],
            np.zeros((3, 2)),
            np.zeros((3, 1)),
            np.tile(np.eye(4), (1, 1, 1)),
        )
    sk = random_skeleton(3)
    with pytest.raises(ValueError, match=r"local_rotations must have shape \(F, 3, 4\)"):
        sk.world_matrices(np.zeros((2, 4, 4)))
