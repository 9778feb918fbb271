"""Read a Doom 3 .md5mesh (the original StickAnimator's avatar format) into an Avatar.

MD5 joints are given in object space (position, unit quaternion with w implied); vertices are
weighted sums of per-joint offsets. MD5 is Z-up with the model facing -y (Blender's front);
`y_up_from_md5` turns that into our Y-up, facing +z frame, once, at this boundary.
Format reference: David Henry, "The MD5 Model Format" (2005).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..core.skeleton import Avatar, Skeleton, SkinnedMesh, trs_from_matrix
from ..core.skinning import vertex_normals

#: Change of basis MD5 (x right, y back, z up) -> ours (x right, y up, z toward the viewer).
_MD5_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

_NUM = r"(-?[\d.]+(?:e[-+]?\d+)?)"
_JOINT = re.compile(
    rf'"([^"]*)"\s+(-?\d+)\s*\(\s*{_NUM}\s+{_NUM}\s+{_NUM}\s*\)\s*\(\s*{_NUM}\s+{_NUM}\s+{_NUM}\s*\)',
    re.I,
)
_VERT = re.compile(rf"vert\s+(\d+)\s*\(\s*{_NUM}\s+{_NUM}\s*\)\s*(\d+)\s+(\d+)", re.I)
_TRI = re.compile(r"tri\s+(\d+)\s+(\d+)\s+(\d+)\s+(\d+)")
_WEIGHT = re.compile(rf"weight\s+(\d+)\s+(\d+)\s+{_NUM}\s*\(\s*{_NUM}\s+{_NUM}\s+{_NUM}\s*\)", re.I)
_SHADER = re.compile(r'shader\s+"([^"]*)"')


class Md5FormatError(Exception):
    """The file is not a usable .md5mesh; str is one sentence without the file name."""


def y_up_from_md5(points: np.ndarray, quats: np.ndarray | None = None):
    """Convert MD5 points (..., 3) and optionally quaternions (..., 4) xyzw to Y-up, +z front."""
    p = np.asarray(points, dtype=float) @ _MD5_TO_Y_UP.T
    if quats is None:
        return p
    basis = Rotation.from_matrix(_MD5_TO_Y_UP)
    q = (
        basis * Rotation.from_quat(np.asarray(quats, dtype=float).reshape(-1, 4)) * basis.inv()
    ).as_quat()
    return p, q.reshape(np.shape(quats))


def quaternion_from_md5(xyz: np.ndarray) -> np.ndarray:
    """(N, 4) xyzw from MD5's (N, 3): w = -sqrt(1 - x² - y² - z²) (0 when negative), the
    sign Doom 3 uses; either sign is the same rotation."""
    xyz = np.asarray(xyz, dtype=float)
    w = -np.sqrt(np.clip(1.0 - (xyz**2).sum(axis=1), 0.0, None))
    q = np.column_stack([xyz, w])
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _block(text: str, keyword: str) -> list[str]:
    return re.findall(keyword + r"\s*\{(.*?)\}", text, flags=re.S)


def _texture(base: Path, shader: str) -> np.ndarray | None:
    from PIL import Image

    name = Path(shader.replace("\\", "/")).name
    for cand in (name, name + ".png", Path(name).stem + ".png", Path(name).stem + ".tga"):
        path = base / cand
        if cand and path.is_file():
            try:
                with Image.open(path) as pic:
                    return np.asarray(pic.convert("RGBA"), dtype=np.uint8)
            except OSError:
                return None
    return None


def load_md5mesh(path: Path) -> Avatar:
    text = path.read_text(encoding="latin-1")
    if not re.search(r"MD5Version\s+10", text):
        raise Md5FormatError("is not an MD5 version 10 mesh")
    joint_blocks = _block(text, r"\njoints")
    rows = _JOINT.findall(joint_blocks[0]) if joint_blocks else []
    if not rows:
        raise Md5FormatError("has no skeleton (no joints)")
    names = [r[0] for r in rows]
    parents = np.array([int(r[1]) for r in rows], dtype=np.int64)
    if np.any(parents >= np.arange(len(rows))):
        raise Md5FormatError("lists a joint before its parent")
    pos_md5 = np.array([[float(v) for v in r[2:5]] for r in rows])
    quat_md5 = quaternion_from_md5(np.array([[float(v) for v in r[5:8]] for r in rows]))
    pos, quat = y_up_from_md5(pos_md5, quat_md5)
    world = np.tile(np.eye(4), (len(rows), 1, 1))
    world[:, :3, :3] = Rotation.from_quat(quat).as_matrix()
    world[:, :3, 3] = pos
    inverse_world = np.linalg.inv(world)
    local = world.copy()
    has_parent = parents >= 0
    local[has_parent] = inverse_world[parents[has_parent]] @ world[has_parent]
    trs = [trs_from_matrix(m) for m in local]
    skeleton = Skeleton(
        names=names,
        parents=parents,
        rest_translations=np.array([t for t, _, _ in trs]),
        rest_rotations=np.array([r for _, r, _ in trs]),
        rest_scales=np.ones((len(rows), 3)),
    )
    meshes = []
    md5_rot = Rotation.from_quat(quat_md5)
    for k, block in enumerate(re.findall(r"\nmesh\s*\{(.*?)\n\}", text, flags=re.S)):
        verts = np.array(_VERT.findall(block), dtype=float).reshape(-1, 5)
        tris = np.array(_TRI.findall(block), dtype=np.int64).reshape(-1, 4)
        weights = np.array(_WEIGHT.findall(block), dtype=float).reshape(-1, 6)
        if not len(verts) or not len(tris) or not len(weights):
            continue
        verts = verts[np.argsort(verts[:, 0])]
        weights = weights[np.argsort(weights[:, 0])]
        start = verts[:, 3].astype(np.int64)
        count = verts[:, 4].astype(np.int64)
        v_count = len(verts)
        offsets = np.cumsum(count) - count
        slot = np.arange(count.sum()) - np.repeat(offsets, count)
        owner = np.repeat(np.arange(v_count), count)
        widx = np.repeat(start, count) + slot
        if widx.max() >= len(weights) or tris[:, 1:].max() >= v_count:
            raise Md5FormatError(f"mesh {k} refers to a missing vertex or weight")
        w_joint = weights[widx, 1].astype(np.int64)
        w_bias = weights[widx, 2]
        w_pos = weights[widx, 3:6]
        # vertex = sum bias * (joint position + joint rotation applied to the offset), MD5 space
        contrib = w_bias[:, None] * (pos_md5[w_joint] + md5_rot[w_joint].apply(w_pos))
        positions_md5 = np.zeros((v_count, 3))
        np.add.at(positions_md5, owner, contrib)
        positions = y_up_from_md5(positions_md5)
        kmax = int(count.max())
        joints = np.zeros((v_count, kmax), dtype=np.int64)
        wts = np.zeros((v_count, kmax))
        joints[owner, slot] = w_joint
        wts[owner, slot] = w_bias
        wts /= np.maximum(wts.sum(axis=1, keepdims=True), 1e-12)
        # MD5 triangles wind clockwise; glTF (and our normals) expect counter-clockwise
        indices = tris[:, [1, 3, 2]].astype(np.uint32)
        shader = (_SHADER.findall(block) or [""])[0]
        texture = _texture(path.parent, shader) if shader else None
        meshes.append(
            SkinnedMesh(
                positions=positions,
                normals=vertex_normals(positions, indices),
                indices=indices,
                joints=joints,
                weights=wts,
                inverse_bind=inverse_world,
                uvs=verts[:, 1:3] if texture is not None else None,
                texture=texture,
                name=shader or f"mesh{k}",
            )
        )
    return Avatar(name=path.stem, source=str(path), skeleton=skeleton, meshes=meshes)
