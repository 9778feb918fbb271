"""Linear blend skinning, vectorised over vertices and influences.

vertex' = sum_k w_k (W[j_k] @ B[j_k]) @ vertex, with W the joints' world matrices and B the
mesh's inverse bind matrices (glTF 2.0 spec, "Skins"). Normals use the blended linear part and
are renormalised, which is exact for rotations with uniform scale.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from .skeleton import SkinnedMesh


def vertex_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(V, 3) unit normals: area-weighted sums of the faces around each vertex (counter-
    clockwise faces point outward); +z where a vertex touches no face with area."""
    positions = np.asarray(positions, dtype=float)
    indices = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    tri = positions[indices]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.zeros_like(positions)
    for k in range(3):  # three scatter-adds, one per triangle corner
        np.add.at(normals, indices[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    fallback = np.tile([0.0, 0.0, 1.0], (len(normals), 1))
    return np.divide(normals, length, out=fallback, where=length > 0)


def skinning_matrices(mesh: SkinnedMesh, joint_world_matrices: np.ndarray) -> np.ndarray:
    """(J, 3, 4) joint world @ inverse bind, top three rows."""
    world = np.asarray(joint_world_matrices, dtype=float)
    if world.shape != mesh.inverse_bind.shape:
        raise ValueError(
            f"joint_world_matrices must have shape {mesh.inverse_bind.shape}, got {world.shape}"
        )
    return (world @ mesh.inverse_bind)[:, :3, :]


def weight_matrix(mesh: SkinnedMesh) -> sparse.csr_matrix:
    """(V, J) sparse matrix of the skin weights (cached on the mesh): row v holds w_vk at
    column j_vk, duplicates summed."""
    cached = mesh._weight_matrix
    if isinstance(cached, sparse.csr_matrix) and cached.shape == (
        len(mesh.positions),
        len(mesh.inverse_bind),
    ):
        return cached
    v, k = mesh.joints.shape
    rows = np.repeat(np.arange(v), k)
    matrix = sparse.csr_matrix(
        (mesh.weights.reshape(-1), (rows, mesh.joints.reshape(-1))),
        shape=(v, mesh.inverse_bind.shape[0]),
    )
    mesh._weight_matrix = matrix
    return matrix


def skin(mesh: SkinnedMesh, joint_world_matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Posed (positions (V, 3), unit normals (V, 3)) for joint world matrices (J, 4, 4).

    The per-vertex blend sum_k w_vk M[j_vk] is one sparse (V, J) x (J, 12) product, which is
    the einsum "vk,vkij->vij" over influences without gathering a (V, K, 3, 4) array."""
    mats = skinning_matrices(mesh, joint_world_matrices)
    blended = (weight_matrix(mesh) @ mats.reshape(len(mats), 12)).reshape(-1, 3, 4)
    linear = blended[:, :, :3]
    positions = np.einsum("vij,vj->vi", linear, mesh.positions) + blended[:, :, 3]
    normals = np.einsum("vij,vj->vi", linear, mesh.normals)
    length = np.sqrt(np.einsum("vi,vi->v", normals, normals))[:, None]
    normals /= np.maximum(length, 1e-300)
    return positions, normals


def skin_dense(
    mesh: SkinnedMesh, joint_world_matrices: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The same blend written as a gather and an einsum over influences (reference)."""
    mats = skinning_matrices(mesh, joint_world_matrices)
    blended = np.einsum("vk,vkij->vij", mesh.weights, mats[mesh.joints])
    positions = np.einsum("vij,vj->vi", blended[:, :, :3], mesh.positions) + blended[:, :, 3]
    normals = np.einsum("vij,vj->vi", blended[:, :, :3], mesh.normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    return positions, normals
