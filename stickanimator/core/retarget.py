"""Pose an avatar from lifted stick figures: rotation only, vectorised over frames.

For each chain (torso pelvis->head, arms, legs) the chain's joints get target points on the
lifted 3D part at the joints' rest arc-length fractions. Joints are visited parents before
children; each bone-start joint is turned by the smallest rotation taking its current bone
direction (rest local rotation under the already-posed parent) onto the target direction,
which keeps the rest twist about the bone. Bone lengths never change because only rotations
are written. The smallest rotation from unit a to unit b is the quaternion
normalise([a x b, 1 + a . b]) (half-way quaternion; Shoemake/"from two vectors"), built in
numpy for all frames at once (`Rotation.align_vectors` solves one pair per call).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .anatomy import PART_OF_ROLE
from .mapping import Mapping
from .skeleton import Avatar, Skeleton

#: Head turn for eyes at the edge of their box: yaw for eyes x = +-1, pitch for eyes y = +-1.
HEAD_YAW_LIMIT_DEG = 60.0
HEAD_PITCH_LIMIT_DEG = 35.0

#: Stick part feeding each chain, and whether the part runs the other way (torso: neck->pelvis).
_PART_OF_ROLE = PART_OF_ROLE
_EPS = 1e-9


@dataclass(eq=False)
class AvatarMotion:
    """local_rotations (F, J, 4) xyzw; root_translation (F, 3) in avatar units, added to every
    joint's world position; world_matrices (F, J, 4, 4); world_positions (F, J, 3)."""

    local_rotations: np.ndarray
    root_translation: np.ndarray
    world_matrices: np.ndarray

    @property
    def world_positions(self) -> np.ndarray:
        return self.world_matrices[..., :3, 3]

    @property
    def frame_count(self) -> int:
        return len(self.local_rotations)


def smallest_rotation_quats(a: np.ndarray, b: np.ndarray, fallback_axis: np.ndarray) -> np.ndarray:
    """(N, 4) xyzw quaternions of the smallest rotations taking unit vectors a (N, 3) onto
    unit vectors b (N, 3). For opposite vectors, a half turn about `fallback_axis` (N, 3),
    which must be perpendicular to a."""
    cross = np.cross(a, b)
    w = 1.0 + np.einsum("ni,ni->n", a, b)
    q = np.concatenate([cross, w[:, None]], axis=1)
    opposite = w < 1e-8
    if np.any(opposite):
        q[opposite] = np.concatenate(
            [fallback_axis[opposite], np.zeros((int(opposite.sum()), 1))], axis=1
        )
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def points_at_fractions(points: np.ndarray, fractions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points at arc-length `fractions` (K,) along polylines `points` (F, N, 3).

    Returns (F, K, 3) points and (F,) total lengths."""
    seg = np.diff(points, axis=1)  # (F, N-1, 3)
    seg_len = np.linalg.norm(seg, axis=2)
    cum = np.concatenate([np.zeros((len(points), 1)), np.cumsum(seg_len, axis=1)], axis=1)
    total = cum[:, -1]
    along = fractions[None, :] * total[:, None]  # (F, K)
    idx = (cum[:, None, 1:-1] <= along[:, :, None]).sum(axis=2)  # segment index (F, K)
    start = np.take_along_axis(cum, idx, axis=1)
    length = np.take_along_axis(seg_len, idx, axis=1)
    t = np.divide(along - start, length, out=np.zeros_like(along), where=length > _EPS)
    base = np.take_along_axis(points, idx[:, :, None], axis=1)
    step = np.take_along_axis(seg, idx[:, :, None], axis=1)
    return base + t[:, :, None] * step, total


def _perpendicular(v: np.ndarray) -> np.ndarray:
    axis = np.eye(3)[int(np.argmin(np.abs(v)))]
    p = np.cross(v, axis)
    return p / np.linalg.norm(p)


@dataclass(frozen=True)
class _Bone:
    joint: int
    role: str
    k: int  # index of the bone's start joint within the chain
    rest_dir: np.ndarray  # (3,) rest bone direction in the parent's frame
    fallback: np.ndarray  # (3,) axis perpendicular to rest_dir


class Retargeter:
    """Per-avatar data for retargeting, computed once; `solve` is cheap for one frame too."""

    def __init__(self, avatar: Avatar | Skeleton, mapping: Mapping) -> None:
        skeleton = avatar.skeleton if isinstance(avatar, Avatar) else avatar
        self.skeleton = skeleton
        self.mapping = mapping
        J = skeleton.n_joints
        self._rest_q = skeleton.rest_rotations.copy()
        rest_world = skeleton.rest_world_matrices()
        rest_pos = rest_world[:, :3, 3]
        self._rest_world_rot = Rotation.from_matrix(_rotation_part(rest_world[:, :3, :3]))
        self.fractions: dict[str, np.ndarray] = {}
        self._bones: list[_Bone] = []
        bone_of_joint: dict[int, _Bone] = {}
        chain_len: dict[str, float] = {}
        for role, (_part, _rev) in _PART_OF_ROLE.items():
            chain = list(getattr(mapping, role))
            lengths = np.linalg.norm(np.diff(rest_pos[chain], axis=0), axis=1)
            total = float(lengths.sum())
            chain_len[role] = total
            if len(chain) < 2 or total <= _EPS:
                self.fractions[role] = np.zeros(len(chain))
                continue
            self.fractions[role] = np.concatenate([[0.0], np.cumsum(lengths) / total])
            for k, (a, b) in enumerate(zip(chain, chain[1:], strict=False)):
                # the child's position in a's local frame, then as a direction in a's parent frame
                offset = (np.linalg.inv(rest_world[a]) @ np.append(rest_pos[b], 1.0))[:3]
                vec = Rotation.from_quat(self._rest_q[a]).apply(skeleton.rest_scales[a] * offset)
                norm = np.linalg.norm(vec)
                if norm <= _EPS:
                    continue
                d = vec / norm
                bone = _Bone(a, role, k, d, _perpendicular(d))
                bone_of_joint[a] = bone
        self._bones = [bone_of_joint[j] for j in sorted(bone_of_joint)]
        self._bone_at = {b.joint: b for b in self._bones}
        # joints whose world rotation per frame is needed: ancestors of a bone start
        need = np.zeros(J, dtype=bool)
        for b in self._bones:
            p = skeleton.parents[b.joint]
            while p >= 0 and not need[p]:
                need[p] = True
                p = skeleton.parents[p]
        self._need_world = need
        self.head = mapping.head[0] if mapping.head else None
        if self.head is not None:
            self._head_rest = self._rest_world_rot[self.head].as_matrix()
            p = int(skeleton.parents[self.head])
            while p >= 0 and not need[p]:
                need[p] = True
                p = int(skeleton.parents[p])
        torso = list(mapping.torso)
        span = rest_pos[torso[-1]] - rest_pos[torso[0]]
        self._torso_rest_dir = span / max(float(np.linalg.norm(span)), _EPS)
        legs = (chain_len["left_leg"] + chain_len["right_leg"]) / 2
        self.avatar_height = chain_len["torso"] + legs
        self.avatar_torso = chain_len["torso"]
        self.pelvis_joint = mapping.torso[0]
        self._rest_local = skeleton.rest_local_matrices()
        self._rest_rot = Rotation.from_quat(self._rest_q).as_matrix()
        self._after_rest = np.stack([_right_product_matrix(q) for q in self._rest_q])

    # -- the figure's scale and where it stands ------------------------------------------------
    @staticmethod
    def figure_height(stick3d: np.ndarray) -> np.ndarray:
        """(F,) drawn height: torso arc length plus the mean leg arc length, canvas units."""
        seg = np.linalg.norm(np.diff(stick3d, axis=2), axis=3).sum(axis=2)  # (F, 5)
        return seg[:, 0] + 0.5 * (seg[:, 3] + seg[:, 4])

    def height_scale(self, stick3d: np.ndarray) -> float:
        """Avatar units per canvas unit: the ratio of the figures' heights (median over the
        frames); the torsos' ratio when no frame has both legs drawn; 0 without a torso."""
        s3 = np.asarray(stick3d, dtype=float).reshape(-1, 5, 5, 3)
        h = self.figure_height(s3)
        h = h[np.isfinite(h) & (h > _EPS)]
        if len(h):
            return float(self.avatar_height / np.median(h))
        torso = np.linalg.norm(np.diff(s3[:, 0], axis=1), axis=2).sum(axis=1)
        torso = torso[np.isfinite(torso) & (torso > _EPS)]
        return float(self.avatar_torso / np.median(torso)) if len(torso) else 0.0

    # -- solving -------------------------------------------------------------------------------
    def solve(
        self,
        stick3d,
        eyes=None,
        root_motion: bool = True,
        reference_pelvis=None,
        height_scale: float | None = None,
        facing=None,
    ) -> AvatarMotion:
        """Pose the avatar for F lifted stick figures.

        stick3d: (F, 5, 5, 3) or (5, 5, 3) canvas units, +y up, +z toward the viewer (NaN for
        an undrawn part: that chain keeps its rest pose; a figure with a part undrawn is taken
        flat, z = 0, as its depth cannot be judged yet). eyes: (F, 2) in [-1, 1] or None.
        root_motion: move the avatar with the drawn pelvis, relative to `reference_pelvis`
        (3,) canvas point (default: frame 0's pelvis) times `height_scale` (default: the
        ratio of the figures' heights). Pass both when solving one frame at a time so that
        every frame uses the same reference. facing: (F,) yaw in degrees about +y (0 faces
        the viewer, 90 the screen's right, 180 away; core.facing) or None for 0: the whole
        avatar turns about its root's vertical axis, and the drawn directions are met in the
        turned frame, so a figure drawn in profile walks along its facing.
        """
        s3 = np.asarray(stick3d, dtype=float)
        if s3.shape == (5, 5, 3):
            s3 = s3[None]
        if s3.ndim != 4 or s3.shape[1:] != (5, 5, 3):
            raise ValueError(f"stick3d must have shape (F, 5, 5, 3), got {s3.shape}")
        F = len(s3)
        # no 3D pose from half a figure: until every part is drawn, its depth is a guess from
        # too little (a torso alone lifts to a 45 degree hunch), so the avatar takes the
        # drawing flat and stands as drawn
        partial = ~np.isfinite(s3).all(axis=(1, 2, 3)) & np.isfinite(s3[:, 0]).all(axis=(1, 2))
        if partial.any():
            s3 = s3.copy()
            s3[partial, ..., 2] = np.where(np.isfinite(s3[partial, ..., 2]), 0.0, np.nan)
        eyes_arr = (
            np.zeros((F, 2))
            if eyes is None
            else np.nan_to_num(np.asarray(eyes, dtype=float).reshape(F, 2))
        )
        root = np.zeros((F, 3))
        if root_motion:
            pelvis = s3[:, 0, 4]
            ref = (
                pelvis[0] if reference_pelvis is None else np.asarray(reference_pelvis, dtype=float)
            )
            scale = self.height_scale(s3) if height_scale is None else float(height_scale)
            root = np.nan_to_num((pelvis - ref) * scale)
        turn = None
        if facing is not None:
            yaw = np.nan_to_num(np.broadcast_to(np.asarray(facing, dtype=float), (F,)))
            turn = Rotation.from_euler("y", yaw[:, None], degrees=True)
            turn_m = turn.as_matrix()  # (F, 3, 3): the roots' parent frame
        sk = self.skeleton
        J = sk.n_joints
        local_q = np.broadcast_to(self._rest_q, (F, J, 4)).copy()
        targets = self._target_directions(s3)
        rot: dict[int, np.ndarray] = {}  # world rotation matrices (F, 3, 3) where needed
        world = np.empty((J, F, 4, 4))  # joint-major: each joint's frames are contiguous
        moved = np.zeros(J, dtype=bool)
        for j in range(J):
            p = int(sk.parents[j])
            bone = self._bone_at.get(j)
            if bone is not None:
                directions, valid = targets[bone.role]
                v = directions[:, bone.k]
                if p >= 0:
                    v = np.einsum("fji,fj->fi", rot[p], v)  # into the parent's frame: R_p^T v
                elif turn is not None:
                    v = np.einsum("fji,fj->fi", turn_m, v)
                a = np.broadcast_to(bone.rest_dir, v.shape)
                delta = smallest_rotation_quats(a, v, np.broadcast_to(bone.fallback, v.shape))
                delta[~valid] = (0.0, 0.0, 0.0, 1.0)
                local_q[:, j] = delta @ self._after_rest[j]  # delta * rest, as a quaternion product
                moved[j] = True
            if j == self.head:
                local_q[:, j] = self._head_local(s3, eyes_arr, rot, turn)
                moved[j] = True
            if p < 0 and turn is not None:
                local_q[:, j] = (turn * Rotation.from_quat(local_q[:, j])).as_quat()
                moved[j] = True
            if moved[j]:
                r_local = Rotation.from_quat(local_q[:, j]).as_matrix()
                m = np.zeros((F, 4, 4))
                m[:, :3, :3] = r_local * sk.rest_scales[j]
                m[:, :3, 3] = sk.rest_translations[j]
                m[:, 3, 3] = 1.0
                world[j] = world[p] @ m if p >= 0 else m
            else:
                r_local = self._rest_rot[j]
                if p >= 0:
                    # a constant local transform: one (4F, 4) x (4, 4) product
                    np.matmul(
                        world[p].reshape(-1, 4), self._rest_local[j], out=world[j].reshape(-1, 4)
                    )
                else:
                    world[j] = self._rest_local[j]
            if p < 0:
                world[j, :, :3, 3] += root
            if self._need_world[j]:
                rot[j] = rot[p] @ r_local if p >= 0 else np.broadcast_to(r_local, (F, 3, 3))
        local_q[:, moved] = keep_hemisphere(local_q[:, moved], self._rest_q[moved])
        return AvatarMotion(
            local_rotations=local_q, root_translation=root, world_matrices=np.moveaxis(world, 0, 1)
        )

    def world_matrices(self, local_q: np.ndarray, root_translation: np.ndarray) -> np.ndarray:
        """(F, J, 4, 4) from local rotations (F, J, 4) and root translation (F, 3)."""
        return self.skeleton.world_matrices(local_q, root_translation)

    def _head_local(
        self,
        s3: np.ndarray,
        eyes: np.ndarray,
        rot: dict[int, np.ndarray],
        turn: Rotation | None = None,
    ) -> np.ndarray:
        """(F, 4) head local rotations: the head keeps its rest orientation relative to the
        whole torso's lean (pelvis->neck, not the neck bone alone, so a rig whose neck
        leans forward at rest does not tip the face up when the torso is drawn straight),
        then turns by the body's facing (`turn`) and the eyes' yaw and pitch."""
        drawn = s3[:, 0, 0] - s3[:, 0, 4]  # pelvis -> neck
        n = np.linalg.norm(drawn, axis=1, keepdims=True)
        ok = np.isfinite(n[:, 0]) & (n[:, 0] > _EPS)
        d = np.where(ok[:, None], drawn / np.where(ok[:, None], n, 1.0), self._torso_rest_dir)
        a = np.broadcast_to(self._torso_rest_dir, d.shape)
        fallback = np.broadcast_to(_perpendicular(self._torso_rest_dir), d.shape)
        lean = Rotation.from_quat(smallest_rotation_quats(a, d, fallback)).as_matrix()
        look = self.look_rotation(eyes) if turn is None else turn * self.look_rotation(eyes)
        world = lean @ look.as_matrix() @ self._head_rest
        p = int(self.skeleton.parents[self.head])
        local = np.swapaxes(rot[p], 1, 2) @ world if p >= 0 else world
        return Rotation.from_matrix(local).as_quat()

    @staticmethod
    def look_rotation(eyes: np.ndarray) -> Rotation:
        """Head turn for eyes (F, 2): yaw about +y toward the screen's right for eyes x > 0,
        pitch up for eyes y > 0, at most HEAD_YAW_LIMIT_DEG / HEAD_PITCH_LIMIT_DEG."""
        e = np.clip(eyes, -1.0, 1.0)
        yaw = np.radians(HEAD_YAW_LIMIT_DEG) * e[:, 0]
        pitch = np.radians(HEAD_PITCH_LIMIT_DEG) * e[:, 1]
        return Rotation.from_rotvec(
            np.column_stack([np.zeros_like(yaw), yaw, np.zeros_like(yaw)])
        ) * Rotation.from_rotvec(
            np.column_stack([-pitch, np.zeros_like(pitch), np.zeros_like(pitch)])
        )

    def _target_directions(self, s3: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Role -> ((F, K-1, 3) unit target directions, (F,) bool drawn)."""
        out = {}
        for role, (part, reverse) in _PART_OF_ROLE.items():
            pts = s3[:, part, ::-1] if reverse else s3[:, part]
            fr = self.fractions[role]
            if len(fr) < 2:
                continue
            drawn = np.isfinite(pts).all(axis=(1, 2))
            safe = np.where(drawn[:, None, None], pts, 0.0)
            at, total = points_at_fractions(safe, fr)
            d = np.diff(at, axis=1)
            n = np.linalg.norm(d, axis=2, keepdims=True)
            ok = (
                drawn
                & (total > _EPS)
                & np.all(n[..., 0] > _EPS * np.maximum(total, 1.0)[:, None], axis=1)
            )
            d = np.divide(d, n, out=np.tile([0.0, 1.0, 0.0], d.shape[:2] + (1,)), where=n > 0)
            out[role] = (d, ok)
        return out


def _right_product_matrix(q: np.ndarray) -> np.ndarray:
    """(4, 4) M with p @ M = p * q (Hamilton product, xyzw) for any quaternion p, so that
    'delta then rest' for all frames is one small matrix product."""
    x, y, z, w = q
    return np.array([[w, -z, y, -x], [z, w, -x, -y], [-y, x, w, -z], [x, y, z, w]])


def _rotation_part(linear: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations from linear parts with (possibly non-uniform) positive scales."""
    u, _, vt = np.linalg.svd(linear)
    r = u @ vt
    flip = np.linalg.det(r) < 0
    if np.any(flip):
        u[flip, :, -1] *= -1
        r = u @ vt
    return r


def keep_hemisphere(quats: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Flip signs of (F, J, 4) quaternions so frame 0 lies in the reference's (J, 4)
    hemisphere and each frame in the previous frame's: nothing interpolates the long way."""
    q = np.array(quats, dtype=float)
    first = np.sign(np.einsum("jk,jk->j", q[0], reference))
    first[first == 0] = 1.0
    step = np.sign(np.einsum("fjk,fjk->fj", q[1:], q[:-1]))
    step[step == 0] = 1.0
    signs = np.cumprod(np.concatenate([first[None], step], axis=0), axis=0)
    return q * signs[..., None]


def retarget(
    avatar: Avatar | Skeleton, mapping: Mapping, stick3d, eyes=None, root_motion: bool = True
) -> AvatarMotion:
    """One-shot convenience: `Retargeter(avatar, mapping).solve(stick3d, eyes, root_motion)`."""
    return Retargeter(avatar, mapping).solve(stick3d, eyes, root_motion)


def root_reference(
    stick3d: np.ndarray, retargeter: Retargeter | None, key_frames
) -> tuple[np.ndarray, float]:
    """(pelvis (3,), height scale) that root motion is measured from: frame 0's lifted
    pelvis, and avatar units per canvas unit from the median figure height over the key
    frames (the drawn figures; over every frame it would cost ~15 ms per edit on a 10-minute
    animation). stick3d (F, 5, 5, 3) is the whole animation. The document, the UI's drag
    preview and the frames export all use this, so the view and the export agree."""
    frames = list(key_frames) or [0]
    scale = retargeter.height_scale(stick3d[frames]) if retargeter is not None else 1.0
    pelvis = np.array(stick3d[0, 0, 4], dtype=float)
    return (pelvis if np.isfinite(pelvis).all() else np.zeros(3)), scale  # no torso drawn yet
