"""Skeletons, skinned meshes and avatars as plain numpy data, and forward kinematics.

Joints are stored parents-before-children (`parents[j] < j`), so forward kinematics is one
loop over joints in order, vectorised over frames. Matrices are row-major 4x4 acting on
column vectors (`world = parent_world @ local`), local transforms are glTF-style TRS.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation


def matrices_from_trs(translations, rotations, scales) -> np.ndarray:
    """(..., 4, 4) matrices T @ R @ S from translations (..., 3), quaternions (..., 4) xyzw
    and scales (..., 3)."""
    t = np.asarray(translations, dtype=float)
    q = np.asarray(rotations, dtype=float)
    s = np.asarray(scales, dtype=float)
    shape = np.broadcast_shapes(t.shape[:-1], q.shape[:-1], s.shape[:-1])
    rot = Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(q.shape[:-1] + (3, 3))
    out = np.zeros(shape + (4, 4))
    out[..., :3, :3] = rot * s[..., None, :]
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out


def trs_from_matrix(matrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decompose one affine (4, 4) matrix into translation (3,), quaternion (4,) xyzw and
    scale (3,). Shear is not representable in TRS and is dropped (glTF forbids it)."""
    m = np.asarray(matrix, dtype=float).reshape(4, 4)
    linear = m[:3, :3]
    scale = np.linalg.norm(linear, axis=0)
    scale[scale == 0] = 1.0
    if np.linalg.det(linear) < 0:
        scale[0] = -scale[0]
    rot = linear / scale
    quat = Rotation.from_matrix(rot).as_quat()
    return m[:3, 3].copy(), quat, scale


def world_matrices_from_local(parents: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World matrices (..., J, 4, 4) from local ones (..., J, 4, 4), parents-before-children.

    One matrix product per joint, each vectorised over the leading (frame) axes.
    """
    parents = np.asarray(parents)
    local = np.asarray(local, dtype=float)
    if local.shape[-3:] != (len(parents), 4, 4):
        raise ValueError(f"local must have shape (..., {len(parents)}, 4, 4), got {local.shape}")
    world = np.empty_like(local)
    for j, p in enumerate(parents):
        world[..., j, :, :] = (
            local[..., j, :, :] if p < 0 else world[..., p, :, :] @ local[..., j, :, :]
        )
    return world


@dataclass(eq=False)
class Skeleton:
    """A joint hierarchy with its rest pose as local TRS.

    names: J joint names.  parents: (J,) int, -1 for a root, always parents[j] < j.
    rest_translations (J, 3), rest_rotations (J, 4) xyzw, rest_scales (J, 3).
    """

    names: list[str]
    parents: np.ndarray
    rest_translations: np.ndarray
    rest_rotations: np.ndarray
    rest_scales: np.ndarray

    def __post_init__(self) -> None:
        self.names = [str(n) for n in self.names]
        n = len(self.names)
        self.parents = np.asarray(self.parents, dtype=np.int64).reshape(-1)
        self.rest_translations = np.asarray(self.rest_translations, dtype=float)
        self.rest_rotations = np.asarray(self.rest_rotations, dtype=float)
        self.rest_scales = np.asarray(self.rest_scales, dtype=float)
        for label, arr, width in (
            ("parents", self.parents, None),
            ("rest_translations", self.rest_translations, 3),
            ("rest_rotations", self.rest_rotations, 4),
            ("rest_scales", self.rest_scales, 3),
        ):
            expected = (n,) if width is None else (n, width)
            if arr.shape != expected:
                raise ValueError(f"{label} must have shape {expected}, got {arr.shape}")
        if np.any(self.parents >= np.arange(n)) or np.any(self.parents < -1):
            raise ValueError("joints must be ordered parents before children (parents[j] < j)")
        norms = np.linalg.norm(self.rest_rotations, axis=1, keepdims=True)
        if np.any(norms == 0):
            raise ValueError("rest_rotations contains a zero quaternion")
        self.rest_rotations = self.rest_rotations / norms

    @property
    def n_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no joint named {name!r}") from None

    def children(self, joint: int) -> list[int]:
        return [int(c) for c in np.flatnonzero(self.parents == joint)]

    def rest_local_matrices(self) -> np.ndarray:
        """(J, 4, 4) local rest transforms."""
        return matrices_from_trs(self.rest_translations, self.rest_rotations, self.rest_scales)

    def rest_world_matrices(self) -> np.ndarray:
        """(J, 4, 4) world rest transforms."""
        return world_matrices_from_local(self.parents, self.rest_local_matrices())

    def rest_world_positions(self) -> np.ndarray:
        """(J, 3) joint positions in the rest pose."""
        return self.rest_world_matrices()[:, :3, 3]

    def world_matrices(self, local_rotations, root_translation=None) -> np.ndarray:
        """(F, J, 4, 4) world transforms for local rotations (F, J, 4) with the rest
        translations and scales; `root_translation` (F, 3) moves the whole skeleton."""
        q = np.asarray(local_rotations, dtype=float)
        if q.ndim != 3 or q.shape[1:] != (self.n_joints, 4):
            raise ValueError(
                f"local_rotations must have shape (F, {self.n_joints}, 4), got {q.shape}"
            )
        local = matrices_from_trs(self.rest_translations[None], q, self.rest_scales[None])
        world = world_matrices_from_local(self.parents, local)
        if root_translation is not None:
            world[..., :3, 3] += np.asarray(root_translation, dtype=float)[:, None, :]
        return world


@dataclass(eq=False)
class SkinnedMesh:
    """A triangle mesh bound to a skeleton.

    positions (V, 3), normals (V, 3), indices (T, 3) uint32, joints (V, K) int indices into
    the skeleton's joints, weights (V, K) summing to 1, inverse_bind (J, 4, 4) aligned with
    the skeleton (identity for joints outside the mesh's skin), base_color (4,) RGBA in 0..1,
    uvs (V, 2) or None, texture (H, W, 4) uint8 or None.
    """

    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    inverse_bind: np.ndarray
    base_color: np.ndarray = field(default_factory=lambda: np.ones(4))
    uvs: np.ndarray | None = None
    texture: np.ndarray | None = None
    name: str = ""
    #: derived data cached by core.skinning (the sparse weight matrix)
    _weight_matrix: object = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, dtype=float).reshape(-1, 3)
        v = len(self.positions)
        self.normals = np.asarray(self.normals, dtype=float)
        self.indices = np.asarray(self.indices, dtype=np.uint32).reshape(-1, 3)
        self.joints = np.asarray(self.joints, dtype=np.int64)
        self.weights = np.asarray(self.weights, dtype=float)
        self.inverse_bind = np.asarray(self.inverse_bind, dtype=float)
        self.base_color = np.asarray(self.base_color, dtype=float).reshape(4)
        if self.normals.shape != (v, 3):
            raise ValueError(f"normals must have shape ({v}, 3), got {self.normals.shape}")
        if self.joints.ndim != 2 or self.joints.shape[0] != v:
            raise ValueError(f"joints must have shape ({v}, K), got {self.joints.shape}")
        if self.weights.shape != self.joints.shape:
            raise ValueError(
                f"weights must have shape {self.joints.shape}, got {self.weights.shape}"
            )
        if self.inverse_bind.ndim != 3 or self.inverse_bind.shape[1:] != (4, 4):
            raise ValueError(
                f"inverse_bind must have shape (J, 4, 4), got {self.inverse_bind.shape}"
            )
        if len(self.indices) and int(self.indices.max()) >= v:
            raise ValueError("indices refer past the last vertex")
        if self.uvs is not None:
            self.uvs = np.asarray(self.uvs, dtype=float)
            if self.uvs.shape != (v, 2):
                raise ValueError(f"uvs must have shape ({v}, 2), got {self.uvs.shape}")


@dataclass(eq=False)
class Avatar:
    """A rigged character: its skeleton, skinned meshes and, for VRM files, the file's own
    humanoid bone map (VRM bone name such as 'leftUpperArm' -> joint index)."""

    name: str
    source: str
    skeleton: Skeleton
    meshes: list[SkinnedMesh] = field(default_factory=list)
    named_mapping: dict[str, int] | None = None
    #: how far the file's rig was turned about +y to face the viewer, and why (core.rig_facing)
    turned_degrees: float = 0.0
    facing_reason: str = ""
    #: joints added as limb end points (core.mapping): they deform nothing but count as the
    #: body's shape
    tip_joints: set[int] = field(default_factory=set)

    @property
    def vertex_count(self) -> int:
        return sum(len(m.positions) for m in self.meshes)

    def deforming_joints(self) -> np.ndarray:
        """(J,) bool: joints that carry some skin weight in any mesh."""
        used = np.zeros(self.skeleton.n_joints, dtype=bool)
        for mesh in self.meshes:
            used[mesh.joints[mesh.weights > 0]] = True
        used[list(self.tip_joints)] = True
        return used


def turned_about_y(avatar: Avatar, degrees: float) -> Avatar:
    """The avatar turned `degrees` about +y (counter-clockwise seen from above).

    The roots' local transforms, the bind-space vertices and normals and the inverse binds are
    turned together, so skinning in any pose gives the turned mesh."""
    turn = Rotation.from_euler("y", degrees, degrees=True)
    m = np.eye(4)
    m[:3, :3] = turn.as_matrix()
    sk = avatar.skeleton
    roots = sk.parents < 0
    t = sk.rest_translations.copy()
    r = sk.rest_rotations.copy()
    t[roots] = turn.apply(t[roots])
    r[roots] = (turn * Rotation.from_quat(r[roots])).as_quat()
    skeleton = Skeleton(sk.names, sk.parents, t, r, sk.rest_scales)
    meshes = [
        SkinnedMesh(
            positions=turn.apply(mesh.positions),
            normals=turn.apply(mesh.normals),
            indices=mesh.indices,
            joints=mesh.joints,
            weights=mesh.weights,
            inverse_bind=mesh.inverse_bind @ m.T,
            base_color=mesh.base_color,
            uvs=mesh.uvs,
            texture=mesh.texture,
            name=mesh.name,
        )
        for mesh in avatar.meshes
    ]
    return Avatar(
        avatar.name,
        avatar.source,
        skeleton,
        meshes,
        avatar.named_mapping,
        avatar.turned_degrees + degrees,
        avatar.facing_reason,
        set(avatar.tip_joints),
    )


def reparented(avatar: Avatar, moves: dict[int, int]) -> tuple[Avatar, np.ndarray]:
    """The avatar with joints hung under new parents ({joint: new parent}), each keeping its
    rest world transform (so the rest mesh is unchanged) and taking its subtree with it.
    Joints are re-sorted parents first; returns the avatar and old -> new joint indices."""
    sk = avatar.skeleton
    world = sk.rest_world_matrices()
    parents = sk.parents.copy()
    for joint, parent in moves.items():
        if joint == parent or joint in _ancestor_set(parents, parent):
            raise ValueError(f"joint {sk.names[joint]} cannot hang below its own descendant")
        parents[joint] = parent
    kids: dict[int, list[int]] = {j: [] for j in range(sk.n_joints)}
    for j, p in enumerate(parents):
        if p >= 0:
            kids[int(p)].append(j)
    order: list[int] = []
    stack = [j for j in range(sk.n_joints) if parents[j] < 0][::-1]
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(kids[j][::-1])
    new_index = np.empty(sk.n_joints, dtype=np.int64)
    new_index[order] = np.arange(len(order))
    local = np.array(
        [
            world[j] if parents[j] < 0 else np.linalg.solve(world[parents[j]], world[j])
            for j in order
        ]
    )
    trs = [trs_from_matrix(m) for m in local]
    skeleton = Skeleton(
        [sk.names[j] for j in order],
        np.array([new_index[parents[j]] if parents[j] >= 0 else -1 for j in order]),
        np.array([t for t, _, _ in trs]),
        np.array([r for _, r, _ in trs]),
        np.array([s for _, _, s in trs]),
    )
    meshes = [
        SkinnedMesh(
            positions=m.positions,
            normals=m.normals,
            indices=m.indices,
            joints=new_index[m.joints],
            weights=m.weights,
            inverse_bind=m.inverse_bind[order],
            base_color=m.base_color,
            uvs=m.uvs,
            texture=m.texture,
            name=m.name,
        )
        for m in avatar.meshes
    ]
    named = (
        {k: int(new_index[v]) for k, v in avatar.named_mapping.items()}
        if avatar.named_mapping
        else avatar.named_mapping
    )
    moved = Avatar(
        avatar.name,
        avatar.source,
        skeleton,
        meshes,
        named,
        avatar.turned_degrees,
        avatar.facing_reason,
        {int(new_index[j]) for j in avatar.tip_joints},
    )
    return moved, new_index


def _ancestor_set(parents: np.ndarray, j: int) -> set[int]:
    out: set[int] = set()
    while j >= 0:
        out.add(int(j))
        j = int(parents[j])
    return out
