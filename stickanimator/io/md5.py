"""Read a Doom 3 .md5mesh (the original StickAnimator's avatar format) into an Avatar.

MD5 joints are given in object space (position, unit quaternion with w implied); vertices are
weighted sums of per-joint offsets. MD5 is Z-up with the model facing -y (Blender's front);
`y_up_from_md5` turns that into our Y-up, facing +z frame, once, at this boundary.
Format reference: David Henry, "The MD5 Model Format" (2005).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..core.skeleton import Avatar, Skeleton, SkinnedMesh, trs_from_matrix
from ..core.skinning import vertex_normals
from .limits import (
    MAX_AVATAR_FILE_BYTES,
    MAX_JOINTS,
    ImageRefused,
    UnreadableFile,
    decode_image,
    read_regular_file,
    shown,
)

#: Change of basis MD5 (x right, y back, z up) -> ours (x right, y up, z toward the viewer).
_MD5_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

#: The most weights one vertex may blend (Doom 3's tools write at most a handful).
MAX_WEIGHTS_PER_VERTEX = 32
#: Coordinates beyond this are not a model.
_MAX_COORDINATE = 1e7

#: One token of a line: a quoted string, a comment (the rest of the line), a parenthesis,
#: or a word. Each alternative consumes what it matches or fails at once: linear time.
_TOKEN = re.compile(r'"([^"\n]*)"|(//.*)|[()]|[^\s()"]+')


class Md5FormatError(Exception):
    """The file is not a usable .md5mesh; str is one sentence without the file name."""


@dataclass
class _Mesh:
    shader: str = ""
    verts: list[list[float]] = field(default_factory=list)  # index, u, v, start, count
    tris: list[list[float]] = field(default_factory=list)  # index, a, b, c
    weights: list[list[float]] = field(default_factory=list)  # index, joint, bias, x, y, z


@dataclass
class _Md5:
    names: list[str] = field(default_factory=list)
    joints: list[list[float]] = field(default_factory=list)  # parent, px, py, pz, qx, qy, qz
    meshes: list[_Mesh] = field(default_factory=list)


def _tokens(line: str) -> list[str]:
    """The words of a line, quoted strings as '"text', without parentheses and comments."""
    out = []
    for match in _TOKEN.finditer(line):
        if match.group(2) is not None:
            break
        if match.group(1) is not None:
            out.append('"' + match.group(1))
        elif match.group(0) not in "()":
            out.append(match.group(0))
    return out


def _numbers(words: list[str], lineno: int, what: str) -> list[float]:
    try:
        values = [float(w) for w in words]
    except ValueError:
        raise Md5FormatError(f"has a {what} on line {lineno} that is not made of numbers") from None
    if not all(math.isfinite(v) and abs(v) <= _MAX_COORDINATE for v in values):
        raise Md5FormatError(
            f"has a {what} on line {lineno} with a number that is not finite or beyond ±1e7"
        )
    return values


#: Mesh line keyword -> (number of values after it, name in sentences).
_MESH_ROWS = {"vert": (5, "vertex"), "tri": (4, "triangle"), "weight": (6, "weight")}


def _parse(text: str) -> _Md5:
    """The joints and meshes of an .md5mesh, read line by line (David Henry's layout)."""
    out = _Md5()
    version_seen = False
    section: str | None = None
    pending: str | None = None  # "joints" or "mesh" waiting for its "{"
    mesh = _Mesh()
    for lineno, line in enumerate(text.splitlines(), 1):
        words = _tokens(line)
        if not words:
            continue
        head = words[0].lower()
        if section is None:
            if head == "md5version":
                version_seen = words[1:2] == ["10"]
                if not version_seen:
                    break
                continue
            if not version_seen:
                break
            if head in ("joints", "mesh") or pending:
                name = pending or head
                rest = words if pending else words[1:]
                pending = None
                if rest[:1] == ["{"]:
                    section = name
                    if name == "mesh":
                        mesh = _Mesh()
                        out.meshes.append(mesh)
                elif not rest:
                    pending = name
                else:
                    raise Md5FormatError(f"has a {name} block without its {{ on line {lineno}")
            continue
        if head == "}":
            section = None
            continue
        if section == "joints":
            if not words[0].startswith('"') or len(words) != 8:
                raise Md5FormatError(
                    f'has a joint on line {lineno} that is not "name" parent ( x y z ) ( x y z )'
                )
            values = _numbers(words[1:], lineno, "joint")
            if values[0] != int(values[0]):
                raise Md5FormatError(f"has a joint on line {lineno} whose parent is not a number")
            out.names.append(words[0][1:])
            out.joints.append(values)
            if len(out.joints) > MAX_JOINTS:
                raise Md5FormatError(f"has more than {MAX_JOINTS} joints")
        elif head == "shader" and len(words) > 1:
            mesh.shader = words[1].lstrip('"')
        elif head in _MESH_ROWS:
            count, what = _MESH_ROWS[head]
            if len(words) != count + 1:
                raise Md5FormatError(
                    f"has a {what} on line {lineno} with the wrong number of values"
                )
            values = _numbers(words[1:], lineno, what)
            getattr(mesh, {"vert": "verts", "tri": "tris", "weight": "weights"}[head]).append(
                values
            )
    if not version_seen:
        raise Md5FormatError("is not an MD5 version 10 mesh")
    return out


def _ordered(rows: np.ndarray, k: int, what: str) -> np.ndarray:
    """Rows sorted by their number (column 0), which must be exactly 0..n-1."""
    rows = rows[np.argsort(rows[:, 0], kind="stable")]
    if not np.array_equal(rows[:, 0], np.arange(len(rows))):
        raise Md5FormatError(f"has mesh {k} whose {what} numbers are missing or repeated")
    return rows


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


def _texture(base: Path, shader: str) -> np.ndarray | None:
    """The shader's image beside the file (by its base name only), or None."""
    name = Path(shader.replace("\\", "/")).name
    try:
        folder = base.resolve()
    except OSError:
        return None
    for cand in (name, name + ".png", Path(name).stem + ".png", Path(name).stem + ".tga"):
        if not cand:
            continue
        path = base / cand
        try:
            if not path.is_file() or not path.resolve().is_relative_to(folder):
                continue
            return decode_image(read_regular_file(path, MAX_AVATAR_FILE_BYTES))
        except (OSError, UnreadableFile):
            return None
        except ImageRefused as exc:
            raise Md5FormatError(f"has the texture {shown(cand)}, which {exc}") from None
    return None


def load_md5mesh(path: Path) -> Avatar:
    """Read an .md5mesh (a regular file of at most `limits.MAX_AVATAR_FILE_BYTES`).
    Raises Md5FormatError or limits.UnreadableFile."""
    text = read_regular_file(path, MAX_AVATAR_FILE_BYTES).decode("latin-1")
    parsed = _parse(text)
    del text
    if not parsed.joints:
        raise Md5FormatError("has no skeleton (no joints)")
    rows = np.array(parsed.joints, dtype=float)
    names = parsed.names
    parents = rows[:, 0].astype(np.int64)
    if np.any(parents >= np.arange(len(rows))) or np.any(parents < -1):
        raise Md5FormatError("lists a joint before its parent")
    pos_md5 = rows[:, 1:4]
    quat_md5 = quaternion_from_md5(rows[:, 4:7])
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
    for k, parsed_mesh in enumerate(parsed.meshes):
        if not parsed_mesh.verts or not parsed_mesh.tris or not parsed_mesh.weights:
            continue
        verts = _ordered(np.array(parsed_mesh.verts), k, "vertex")
        tris = np.array(parsed_mesh.tris)
        weights = _ordered(np.array(parsed_mesh.weights), k, "weight")
        v_count, w_count = len(verts), len(weights)
        # counts checked against the lines really there, before anything is allocated
        start = verts[:, 3]
        count = verts[:, 4]
        if (
            np.any(start < 0)
            or np.any(count < 1)
            or np.any(count > MAX_WEIGHTS_PER_VERTEX)
            or np.any(start + count > w_count)
            or np.any(start != np.round(start))
            or np.any(count != np.round(count))
        ):
            raise Md5FormatError(f"mesh {k} refers to a missing vertex or weight")
        if (
            np.any(tris[:, 1:] < 0)
            or np.any(tris[:, 1:] >= v_count)
            or np.any(tris != np.round(tris))
        ):
            raise Md5FormatError(f"mesh {k} refers to a missing vertex or weight")
        joint_of_weight = weights[:, 1]
        if np.any(joint_of_weight < 0) or np.any(joint_of_weight >= len(rows)):
            raise Md5FormatError(f"mesh {k} has a weight on a joint that does not exist")
        tris = tris.astype(np.int64)
        start = start.astype(np.int64)
        count = count.astype(np.int64)
        offsets = np.cumsum(count) - count
        slot = np.arange(count.sum()) - np.repeat(offsets, count)
        owner = np.repeat(np.arange(v_count), count)
        widx = np.repeat(start, count) + slot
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
        shader = parsed_mesh.shader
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
