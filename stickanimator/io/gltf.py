"""Read a rigged glTF 2.0 (.gltf with external or embedded data, .glb, .vrm) into an Avatar.

The skeleton is every skin joint plus its ancestors (their transforms move the joints),
reordered parents-before-children. glTF ignores a skinned mesh node's own transform, so the
meshes' vertices stay in bind space and are placed by joint matrices and inverse binds only.
"""

from __future__ import annotations

import base64
import io as _io
import logging
from collections.abc import Iterable
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from ..core.skeleton import (
    Avatar,
    Skeleton,
    SkinnedMesh,
    matrices_from_trs,
    trs_from_matrix,
    world_matrices_from_local,
)
from ..core.skinning import vertex_normals

_COMPONENT = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_TRIANGLES = 4
_log = logging.getLogger(__name__)
#: Largest value of each integer component type: normalised integers divide by it.
_NORMALISED_MAX = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0, 5125: 4294967295.0}


class GltfFormatError(Exception):
    """The file is not usable glTF; str is one sentence without the file name."""


class _Reader:
    """Buffer and accessor access for one loaded pygltflib document."""

    def __init__(self, gltf, base_dir: Path) -> None:
        self.gltf = gltf
        self.base_dir = base_dir
        self._buffers: dict[int, bytes] = {}

    def buffer(self, index: int) -> bytes:
        if index not in self._buffers:
            buf = self.gltf.buffers[index]
            if buf.uri is None:
                data = self.gltf.binary_blob()
                if data is None:
                    raise GltfFormatError(f"buffer {index} has no data")
            elif buf.uri.startswith("data:"):
                data = base64.b64decode(buf.uri.split(",", 1)[1])
            else:
                path = self.base_dir / unquote(buf.uri)
                if not path.is_file():
                    raise GltfFormatError(f"its buffer file {buf.uri} is missing")
                data = path.read_bytes()
            self._buffers[index] = data
        return self._buffers[index]

    def view_bytes(self, view_index: int) -> tuple[bytes, int, int | None, int]:
        view = self.gltf.bufferViews[view_index]
        return self.buffer(view.buffer), view.byteOffset or 0, view.byteStride, view.byteLength

    def accessor(self, index: int) -> np.ndarray:
        """(count, width) array (float for normalised integers), sparse accessors applied."""
        acc = self.gltf.accessors[index]
        dtype = np.dtype(_COMPONENT[acc.componentType])
        width = _WIDTH[acc.type]
        if acc.bufferView is None:
            out = np.zeros((acc.count, width), dtype=dtype)
        else:
            data, view_offset, stride, _ = self.view_bytes(acc.bufferView)
            offset = view_offset + (acc.byteOffset or 0)
            row = dtype.itemsize * width
            if stride and stride != row:
                raw = np.frombuffer(
                    data, np.uint8, count=stride * (acc.count - 1) + row, offset=offset
                )
                raw = np.lib.stride_tricks.as_strided(raw, (acc.count, row), (stride, 1))
                out = np.ascontiguousarray(raw).view(dtype).reshape(acc.count, width)
            else:
                out = np.frombuffer(data, dtype, count=acc.count * width, offset=offset)
                out = out.reshape(acc.count, width).copy()
        if acc.sparse is not None:
            sp = acc.sparse
            idata, ioff, _, _ = self.view_bytes(sp.indices.bufferView)
            idx = np.frombuffer(
                idata,
                _COMPONENT[sp.indices.componentType],
                count=sp.count,
                offset=ioff + (sp.indices.byteOffset or 0),
            )
            vdata, voff, _, _ = self.view_bytes(sp.values.bufferView)
            vals = np.frombuffer(
                vdata, dtype, count=sp.count * width, offset=voff + (sp.values.byteOffset or 0)
            )
            out = out.copy()
            out[idx.astype(np.int64)] = vals.reshape(sp.count, width)
        if acc.normalized and acc.componentType in _NORMALISED_MAX:
            return np.maximum(out.astype(float) / _NORMALISED_MAX[acc.componentType], -1.0)
        return out

    def image(self, image_index: int) -> np.ndarray | None:
        """(H, W, 4) uint8 or None when the image cannot be found or decoded."""
        from PIL import Image

        img = self.gltf.images[image_index]
        try:
            if img.bufferView is not None:
                data, off, _, length = self.view_bytes(img.bufferView)
                raw = data[off : off + length]
            elif img.uri and img.uri.startswith("data:"):
                raw = base64.b64decode(img.uri.split(",", 1)[1])
            elif img.uri:
                path = self.base_dir / unquote(img.uri)
                if not path.is_file():
                    return None
                raw = path.read_bytes()
            else:
                return None
            with Image.open(_io.BytesIO(raw)) as pic:
                return np.asarray(pic.convert("RGBA"), dtype=np.uint8)
        except (OSError, ValueError):
            return None


def load_document(path: Path):
    """The pygltflib document for a .gltf, .glb or .vrm (a GLB) file."""
    import pygltflib

    head = path.read_bytes()[:4]
    try:
        if head == b"glTF":
            gltf = pygltflib.GLTF2().load_binary(str(path))
        else:
            gltf = pygltflib.GLTF2().load_json(str(path))
    except (ValueError, KeyError, TypeError, UnicodeDecodeError) as exc:
        raise GltfFormatError(f"is not a readable glTF file ({type(exc).__name__})") from None
    if gltf is None or not str(getattr(gltf.asset, "version", "2.0")).startswith("2"):
        raise GltfFormatError("is not a glTF 2.0 file")
    return gltf


def _node_parents(gltf) -> np.ndarray:
    parents = np.full(len(gltf.nodes), -1, dtype=np.int64)
    for i, node in enumerate(gltf.nodes):
        for c in node.children or []:
            parents[c] = i
    return parents


#: Scales this close to uniform (or to 1) are float noise of the exporter and are made exact,
#: so rotating a joint never changes a bone's length.
_SCALE_NOISE = 1e-5


def _clean_scale(s: np.ndarray, noise: float = _SCALE_NOISE) -> np.ndarray:
    s = np.asarray(s, dtype=float).copy()
    mean = float(np.abs(s).mean())
    if mean > 0 and np.abs(np.abs(s) - mean).max() <= noise * mean:
        s = np.sign(s) * mean
    if np.abs(s - 1.0).max() <= noise:
        s = np.ones(3)
    return s


def _node_trs(node) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if node.matrix is not None and len(node.matrix) == 16:
        # glTF stores matrices column-major
        t, r, s = trs_from_matrix(np.asarray(node.matrix, dtype=float).reshape(4, 4).T)
        return t, r, _clean_scale(s)
    t = np.asarray(node.translation if node.translation is not None else (0, 0, 0), dtype=float)
    r = np.asarray(node.rotation if node.rotation is not None else (0, 0, 0, 1), dtype=float)
    s = np.asarray(node.scale if node.scale is not None else (1, 1, 1), dtype=float)
    return t, r, _clean_scale(s)


def skeleton_from_nodes(gltf, joint_nodes: set[int]) -> tuple[Skeleton, dict[int, int]]:
    """The skeleton made of `joint_nodes` and their ancestors, and node -> joint index."""
    parents = _node_parents(gltf)
    keep: set[int] = set()
    for n in joint_nodes:
        while n >= 0 and n not in keep:
            keep.add(n)
            n = int(parents[n])
    order: list[int] = []

    def visit(n: int) -> None:
        order.append(n)
        for c in gltf.nodes[n].children or []:
            if c in keep:
                visit(c)

    for n in sorted(keep):
        if parents[n] < 0:
            visit(n)
    index = {node: j for j, node in enumerate(order)}
    trs = [_node_trs(gltf.nodes[n]) for n in order]
    names = []
    for n in order:
        name = gltf.nodes[n].name or f"node_{n}"
        names.append(name if name not in names else f"{name}_{n}")
    skeleton = Skeleton(
        names=names,
        parents=np.array(
            [index[int(parents[n])] if parents[n] >= 0 else -1 for n in order], dtype=np.int64
        ),
        rest_translations=np.array([t for t, _, _ in trs]).reshape(-1, 3),
        rest_rotations=np.array([r for _, r, _ in trs]).reshape(-1, 4),
        rest_scales=np.array([s for _, _, s in trs]).reshape(-1, 3),
    )
    return skeleton, index


def _primitive_mesh(
    reader: _Reader, prim, skin, node_to_joint, n_joints, ibm, name
) -> SkinnedMesh | None:
    gltf = reader.gltf
    attrs = prim.attributes
    if (prim.mode if prim.mode is not None else _TRIANGLES) != _TRIANGLES or attrs.POSITION is None:
        return None
    positions = reader.accessor(attrs.POSITION).astype(float)
    v = len(positions)
    flat = (
        reader.accessor(prim.indices).reshape(-1).astype(np.uint32)
        if prim.indices is not None
        else np.arange(v, dtype=np.uint32)
    )
    indices = flat[: len(flat) // 3 * 3].reshape(-1, 3)
    normals = (
        reader.accessor(attrs.NORMAL).astype(float)
        if attrs.NORMAL is not None
        else vertex_normals(positions, indices)
    )
    joint_sets, weight_sets = [], []
    for k in range(4):
        j_acc = getattr(attrs, f"JOINTS_{k}", None)
        w_acc = getattr(attrs, f"WEIGHTS_{k}", None)
        if j_acc is None or w_acc is None:
            break
        joint_sets.append(reader.accessor(j_acc).astype(np.int64))
        weight_sets.append(reader.accessor(w_acc).astype(float))
    if not joint_sets:
        return None
    skin_joints = np.array([node_to_joint[n] for n in skin.joints], dtype=np.int64)
    local = np.concatenate(joint_sets, axis=1)
    weights = np.concatenate(weight_sets, axis=1)
    local = np.clip(
        local, 0, len(skin_joints) - 1
    )  # out-of-range indices (invalid glTF) stay in the skin
    joints = skin_joints[local]
    total = weights.sum(axis=1, keepdims=True)
    weights = np.divide(weights, total, out=np.zeros_like(weights), where=total > 0)
    inverse_bind = np.tile(np.eye(4), (n_joints, 1, 1))
    inverse_bind[skin_joints] = ibm
    base_color = np.ones(4)
    uvs = texture = None
    if prim.material is not None and gltf.materials:
        pbr = gltf.materials[prim.material].pbrMetallicRoughness
        if pbr is not None:
            if pbr.baseColorFactor is not None:
                base_color = np.asarray(pbr.baseColorFactor, dtype=float)
            tex_info = pbr.baseColorTexture
            if tex_info is not None and gltf.textures:
                uv_acc = getattr(attrs, f"TEXCOORD_{tex_info.texCoord or 0}", None)
                source = gltf.textures[tex_info.index].source
                if uv_acc is not None and source is not None:
                    uvs = reader.accessor(uv_acc).astype(float)
                    texture = reader.image(source)
                    if texture is None:
                        uvs = None
    return SkinnedMesh(
        positions=positions,
        normals=normals,
        indices=indices,
        joints=joints,
        weights=weights,
        inverse_bind=inverse_bind,
        base_color=base_color,
        uvs=uvs,
        texture=texture,
        name=name,
    )


def avatar_from_document(
    gltf, path: Path, extra_joint_nodes: Iterable[int] = ()
) -> tuple[Avatar, dict[int, int]]:
    """The Avatar (skeleton from the skins plus `extra_joint_nodes`, e.g. VRM bones) and the
    node index -> joint index map."""
    reader = _Reader(gltf, path.parent)
    joint_nodes = {int(n) for skin in gltf.skins for n in skin.joints} | set(extra_joint_nodes)
    if not joint_nodes:
        raise GltfFormatError("has no skeleton (no skin and no humanoid bones)")
    skeleton, node_to_joint = skeleton_from_nodes(gltf, joint_nodes)
    ibms = []
    for skin in gltf.skins:
        if skin.inverseBindMatrices is not None:
            m = reader.accessor(skin.inverseBindMatrices).astype(float).reshape(-1, 4, 4)
            ibms.append(np.transpose(m, (0, 2, 1)))  # column-major in the file
        else:
            ibms.append(np.tile(np.eye(4), (len(skin.joints), 1, 1)))
    meshes: list[SkinnedMesh] = []
    mesh_skins: list[int] = []
    for node in gltf.nodes:
        if node.mesh is None or node.skin is None:
            continue
        skin = gltf.skins[node.skin]
        mesh = gltf.meshes[node.mesh]
        for k, prim in enumerate(mesh.primitives):
            built = _primitive_mesh(
                reader,
                prim,
                skin,
                node_to_joint,
                skeleton.n_joints,
                ibms[node.skin],
                f"{mesh.name or node.name or 'mesh'}:{k}",
            )
            if built is not None:
                meshes.append(built)
                mesh_skins.append(node.skin)
    skins = [[node_to_joint[int(n)] for n in skin.joints] for skin in gltf.skins]
    skeleton = _node_bind_pose(skeleton, skins, ibms, meshes, mesh_skins)
    return Avatar(name=path.stem, source=str(path), skeleton=skeleton, meshes=meshes), node_to_joint


#: Largest relative difference between the skin's joint matrices in the node pose for which
#: the node pose is taken as the bind pose (up to one transform of the whole mesh).
_BIND_TOLERANCE = 1e-3


def _node_bind_pose(
    skeleton: Skeleton,
    skins: list[list[int]],
    ibms: list[np.ndarray],
    meshes: list[SkinnedMesh],
    mesh_skins: list[int],
) -> Skeleton:
    """The skeleton in the pose its skins were bound in.

    In the rest pose every deforming joint's `world @ inverse_bind` must be one and the same
    transform (the mesh placed as a whole). When the nodes hold another pose (an animation
    frame, as Sketchfab exports do), the bind pose is rebuilt from the inverse bind matrices the
    way Blender's importer does: joint j's world transform is `anchor @ inverse(IBM_j)`, where
    the anchor is the world transform of the nodes above the skin (scale, Z-up matrices), so
    the mesh keeps the size and orientation the file gives it. Other nodes keep their local
    transforms relative to their (possibly moved) parents."""
    if not skins:
        return skeleton
    world = skeleton.rest_world_matrices()
    used = np.zeros(skeleton.n_joints, dtype=bool)
    vertices = np.zeros(len(skins))
    for mesh, s in zip(meshes, mesh_skins, strict=True):
        used[mesh.joints[mesh.weights > 0]] = True
        vertices[s] += len(mesh.positions)
    size = max(float(np.ptp(world[:, :3, 3], axis=0).max()), 1e-9)
    bind: dict[int, np.ndarray] = {}
    posed = False
    depth = np.zeros(skeleton.n_joints, dtype=np.int64)
    for j, p in enumerate(skeleton.parents):
        depth[j] = 0 if p < 0 else depth[p] + 1
    for s in np.argsort(-vertices, kind="stable"):
        joints = np.asarray(skins[s], dtype=np.int64)
        if len(joints) == 0 or len(ibms[s]) != len(joints):
            continue
        inv = np.linalg.inv(ibms[s])
        deform = used[joints]
        if deform.any():
            d = world[joints[deform]] @ ibms[s][deform]
            ref = np.median(d, axis=0)
            scale = max(float(np.abs(ref[:3, :3]).max()), 1e-12)
            linear = np.abs(d[:, :3, :3] - ref[:3, :3]).max() / scale
            shift = np.abs(d[:, :3, 3] - ref[:3, 3]).max() / (scale * size)
            posed = posed or max(linear, shift) > _BIND_TOLERANCE
        top = int(joints[np.argmin(depth[joints])])
        parent = int(skeleton.parents[top])
        anchor = world[parent] if parent >= 0 else np.eye(4)
        for k, j in enumerate(joints):
            bind.setdefault(int(j), anchor @ inv[k])
    if not posed:
        return skeleton
    _log.debug("node pose is not the bind pose; rest pose rebuilt from the inverse binds")
    local = skeleton.rest_local_matrices()
    new_world = np.empty_like(world)
    for j, p in enumerate(skeleton.parents):
        if j in bind:
            new_world[j] = bind[j]
        else:
            new_world[j] = local[j] if p < 0 else new_world[p] @ local[j]
    trs = [
        trs_from_matrix(new_world[j] if p < 0 else np.linalg.solve(new_world[p], new_world[j]))
        for j, p in enumerate(skeleton.parents)
    ]
    # float32 inverse binds leave scales a hair off uniform; a uniform scale keeps bone
    # lengths exact under rotation (and 1 stays 1)
    scales = np.array([_clean_scale(sc, _BIND_TOLERANCE) for _, _, sc in trs])
    rebuilt = Skeleton(
        skeleton.names,
        skeleton.parents,
        np.array([t for t, _, _ in trs]),
        np.array([r for _, r, _ in trs]),
        scales,
    )
    check = world_matrices_from_local(
        rebuilt.parents,
        matrices_from_trs(rebuilt.rest_translations, rebuilt.rest_rotations, rebuilt.rest_scales),
    )
    if not np.isfinite(check).all():
        return skeleton
    return rebuilt
