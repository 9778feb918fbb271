"""Linear blend skinning, vectorised over vertices and influences.

vertex' = sum_k w_k (W[j_k] @ B[j_k]) @ vertex, with W the joints' world matrices and B the
mesh's inverse bind matrices (glTF 2.0 spec, "Skins"). Normals use the blended linear part and
are renormalised, which is exact for rotations with uniform scale.
"""

from __future__ import annotations

import numpy as np

from .skeleton import SkinnedMesh


def skinning_matrices(mesh: SkinnedMesh, joint_world_matrices: np.ndarray) -> np.ndarray:
    """(J, 3, 4) joint world @ inverse bind, top three rows."""
    world = np.asarray(joint_world_matrices, dtype=float)
    if world.shape != mesh.inverse_bind.shape:
        raise ValueError(
            f"joint_world_matrices must have shape {mesh.inverse_bind.shape}, got {world.shape}"
        )
    return (world @ mesh.inverse_bind)[:, :3, :]


def skin(mesh: SkinnedMesh, joint_world_matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Posed (positions (V, 3), unit normals (V, 3)) for joint world matrices (J, 4, 4)."""
    mats = skinning_matrices(mesh, joint_world_matrices)
    # blend the matrices first (V, 3, 4): one gather and one contraction over influences
    blended = np.einsum("vk,vkij->vij", mesh.weights, mats[mesh.joints], optimize=False)
    positions = np.einsum("vij,vj->vi", blended[:, :, :3], mesh.positions) + blended[:, :, 3]
    normals = np.einsum("vij,vj->vi", blended[:, :, :3], mesh.normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    return positions, normals
