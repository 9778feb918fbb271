"""Linear blend skinning: vectorised result against a per-vertex, per-influence loop."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stickanimator.core.skeleton import SkinnedMesh
from stickanimator.core.skinning import skin, skin_dense
from tests.core.test_avatar_skeleton import random_skeleton


def random_mesh(sk, v=60, k=4, seed=0) -> SkinnedMesh:
    rng = np.random.default_rng(seed)
    joints = np.stack([rng.choice(sk.n_joints, k, replace=False) for _ in range(v)])
    weights = rng.random((v, k))
    weights /= weights.sum(axis=1, keepdims=True)
    normals = rng.normal(size=(v, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return SkinnedMesh(
        positions=rng.normal(size=(v, 3)),
        normals=normals,
        indices=np.arange(v - v % 3).reshape(-1, 3),
        joints=joints,
        weights=weights,
        inverse_bind=np.linalg.inv(sk.rest_world_matrices()),
    )


def test_skin_matches_a_loop_over_vertices_and_influences():
    sk = random_skeleton(10, seed=5)
    mesh = random_mesh(sk)
    q = Rotation.random(sk.n_joints, random_state=9).as_quat()
    world = sk.world_matrices(q[None])[0]
    pos, nrm = skin(mesh, world)
    dense_pos, dense_nrm = skin_dense(mesh, world)
    np.testing.assert_allclose(dense_pos, pos, atol=1e-12)
    np.testing.assert_allclose(dense_nrm, nrm, atol=1e-12)
    for v in range(len(mesh.positions)):
        m = sum(
            mesh.weights[v, k] * (world[mesh.joints[v, k]] @ mesh.inverse_bind[mesh.joints[v, k]])
            for k in range(4)
        )
        np.testing.assert_allclose(pos[v], (m @ np.append(mesh.positions[v], 1.0))[:3], atol=1e-10)
        n = m[:3, :3] @ mesh.normals[v]
        np.testing.assert_allclose(nrm[v], n / np.linalg.norm(n), atol=1e-10)


def test_rest_pose_gives_back_the_bind_vertices():
    sk = random_skeleton(6, seed=1)
    mesh = random_mesh(sk, seed=2)
    pos, nrm = skin(mesh, sk.rest_world_matrices())
    np.testing.assert_allclose(pos, mesh.positions, atol=1e-10)
    np.testing.assert_allclose(nrm, mesh.normals, atol=1e-10)


def test_wrong_matrix_count_is_named():
    sk = random_skeleton(6)
    with pytest.raises(ValueError, match=r"shape \(6, 4, 4\)"):
        skin(random_mesh(sk), np.tile(np.eye(4), (5, 1, 1)))
