"""Read a rigged glTF 2.0 (.gltf with external or embedded data, .glb, .vrm) into an Avatar.

The skeleton is every skin joint plus its ancestors (their transforms move the joints),
reordered parents-before-children. glTF ignores a skinned mesh node's own transform, so the
meshes' vertices stay in bind space and are placed by joint matrices and inverse binds only.
"""

from __future__ import annotations

import base64
import binascii
import dataclasses
import functools
import json
import logging
import struct
from collections.abc import Iterable
from pathlib import Path, PureWindowsPath
from typing import Any
from urllib.parse import unquote, unquote_to_bytes, urlsplit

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
from .gltf_checks import FLOAT, GltfFormatError, check_document, node_label
from .limits import (
    MAX_ACCESSOR_COMPONENTS,
    MAX_AVATAR_COORDINATE,
    MAX_AVATAR_FILE_BYTES,
    MAX_AVATAR_TOTAL_BYTES,
    MAX_DATA_URI_BYTES,
    ImageRefused,
    UnreadableFile,
    decode_image,
    log,
    read_regular_file,
    shown,
    size_text,
    warnings_to_log,
)

__all__ = ["GltfFormatError", "avatar_from_document", "load_document", "skeleton_from_nodes"]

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


class _Reader:
    """Buffer and accessor access for one checked pygltflib document (`load_document`).

    Every read is bounded by what the file really holds: a bufferView must lie inside its
    buffer's real bytes, an accessor inside its bufferView; external files must be regular
    files inside the avatar's folder; float data must be finite."""

    def __init__(self, gltf: Any, base_dir: Path) -> None:
        self.gltf = gltf
        self.base_dir = base_dir
        self._buffers: dict[int, bytes] = {}
        self._views: dict[int, memoryview] = {}
        self._bytes_read = 0
        self._components = 0
        # indices accessor -> the vertex count of the primitives that use it
        self._index_limit: dict[int, int] = {}
        for mesh in gltf.meshes or []:
            for prim in mesh.primitives:
                pos = prim.attributes.POSITION
                if prim.indices is not None and pos is not None:
                    count = gltf.accessors[pos].count
                    self._index_limit[prim.indices] = min(
                        count, self._index_limit.get(prim.indices, count)
                    )

    # -- files and URIs ---------------------------------------------------------------------
    def _local_file(self, uri: str, what: str) -> Path:
        """The file a relative URI names, inside the avatar's folder; refuses any other."""
        parts = urlsplit(uri)
        if parts.scheme and len(parts.scheme) > 1:
            raise GltfFormatError(
                f"has {what} at {shown(uri)}, an address StickAnimator does not read "
                "(only files beside the avatar)"
            )
        rel = unquote(parts.path if not parts.scheme else uri)
        if (
            not rel
            or "\0" in rel
            or rel.startswith(("/", "\\"))
            or PureWindowsPath(rel).is_absolute()
            or PureWindowsPath(rel).drive
        ):
            raise GltfFormatError(
                f"has {what} at {shown(uri)}, an absolute path; "
                "StickAnimator reads only files inside the avatar's folder"
            )
        try:
            base = self.base_dir.resolve()
            target = (self.base_dir / rel).resolve()
        except (OSError, RuntimeError, ValueError):
            raise GltfFormatError(f"has {what} at {shown(uri)}, which cannot be found") from None
        if not target.is_relative_to(base):
            raise GltfFormatError(
                f"has {what} at {shown(uri)}, outside the avatar's folder; "
                "StickAnimator reads only files inside it"
            )
        return target

    def _read_file(self, path: Path, what: str, uri: str, missing_ok: bool = False) -> bytes | None:
        """The file's bytes (within the avatar's read budget); None for a missing file when
        `missing_ok`."""
        left = MAX_AVATAR_TOTAL_BYTES - self._bytes_read
        try:
            data = read_regular_file(path, min(MAX_AVATAR_FILE_BYTES, max(left, 0)))
        except UnreadableFile as exc:
            if exc.missing and missing_ok:
                return None
            raise GltfFormatError(f"has {what} at {shown(uri)}, which {exc}") from None
        self._bytes_read += len(data)
        return data

    @staticmethod
    def _data_uri(uri: str, what: str) -> bytes:
        header, comma, payload = uri.partition(",")
        if not comma:
            raise GltfFormatError(f"has {what} whose data: address has no data")
        if len(payload) // 4 * 3 > MAX_DATA_URI_BYTES:
            raise GltfFormatError(
                f"has {what} with more than {size_text(MAX_DATA_URI_BYTES)} of embedded data"
            )
        if header.endswith(";base64"):
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise GltfFormatError(f"has {what} whose embedded data is not base64") from None
        return unquote_to_bytes(payload)

    # -- buffers and views ------------------------------------------------------------------
    def buffer(self, index: int) -> bytes:
        if index not in self._buffers:
            buf = self.gltf.buffers[index]
            what = f"buffer {index}"
            if buf.uri is None:
                data = self.gltf.binary_blob() if index == 0 else None
                if data is None:
                    raise GltfFormatError(f"has {what} with no data")
            elif buf.uri.startswith("data:"):
                data = self._data_uri(buf.uri, what)
            else:
                path = self._local_file(buf.uri, f"the file of {what}")
                found = self._read_file(path, f"the file of {what}", buf.uri, missing_ok=True)
                if found is None:
                    raise GltfFormatError(
                        f"needs its buffer file {shown(buf.uri)}, which is missing"
                    )
                data = found
            if len(data) < buf.byteLength:
                raise GltfFormatError(
                    f"has {what} holding {len(data)} bytes, fewer than the {buf.byteLength} "
                    "it declares"
                )
            self._buffers[index] = data
        return self._buffers[index]

    def view(self, view_index: int) -> memoryview:
        """The bytes of one bufferView (decoded when it is EXT_meshopt_compression data)."""
        if view_index not in self._views:
            view = self.gltf.bufferViews[view_index]
            meshopt = (view.extensions or {}).get("EXT_meshopt_compression")
            if meshopt is not None:
                self._views[view_index] = memoryview(self._meshopt(view_index, meshopt))
            else:
                data = self.buffer(view.buffer)
                start = view.byteOffset or 0
                self._views[view_index] = memoryview(data)[start : start + view.byteLength]
        return self._views[view_index]

    def _meshopt(self, view_index: int, ext: dict) -> bytes:
        import meshopt

        data = self.buffer(ext["buffer"])
        start = ext.get("byteOffset", 0)
        source = bytes(memoryview(data)[start : start + ext["byteLength"]])
        try:
            with warnings_to_log():
                out = meshopt.decode_gltf_buffer(
                    source, ext["count"], ext["byteStride"], ext["mode"], ext.get("filter", "NONE")
                )
        except ValueError:
            raise GltfFormatError(
                f"has bufferView {view_index} whose EXT_meshopt_compression data cannot be decoded"
            ) from None
        return np.ascontiguousarray(out).tobytes()

    def view_bytes(self, view_index: int) -> tuple[memoryview, int, int | None, int]:
        """(the view's bytes, 0, byteStride, byteLength): offsets are relative to the view."""
        view = self.gltf.bufferViews[view_index]
        data = self.view(view_index)
        return data, 0, view.byteStride, len(data)

    # -- accessors --------------------------------------------------------------------------
    def _rows(self, view_index: int, offset: int, count: int, row: int, stride: int) -> np.ndarray:
        """(count, row) uint8: `count` rows of `row` bytes, `stride` apart, from a view."""
        data = self.view(view_index)
        need = offset + stride * (count - 1) + row
        if need > len(data):
            raise GltfFormatError(
                f"has an accessor needing {need} bytes of bufferView {view_index}, "
                f"which holds {len(data)}"
            )
        raw = np.frombuffer(data, np.uint8, count=need - offset, offset=offset)
        return np.lib.stride_tricks.as_strided(raw, (count, row), (stride, 1))

    def accessor(self, index: int) -> np.ndarray:
        """(count, width) array (float for normalised integers), sparse accessors applied;
        float data checked finite."""
        acc = self.gltf.accessors[index]
        dtype = np.dtype(_COMPONENT[acc.componentType])
        width = _WIDTH[acc.type]
        self._components += acc.count * width
        if self._components > MAX_ACCESSOR_COMPONENTS:
            raise GltfFormatError(
                f"has accessors holding more than {MAX_ACCESSOR_COMPONENTS // 1_000_000} "
                "million numbers, more than an avatar StickAnimator reads"
            )
        row = dtype.itemsize * width
        if acc.bufferView is None:
            out = np.zeros((acc.count, width), dtype=dtype)
        else:
            stride = self.gltf.bufferViews[acc.bufferView].byteStride or row
            raw = self._rows(acc.bufferView, acc.byteOffset or 0, acc.count, row, stride)
            out = np.ascontiguousarray(raw).view(dtype).reshape(acc.count, width)
        if acc.sparse is not None:
            out = self._apply_sparse(index, acc, out, dtype, width)
        if acc.normalized and acc.componentType in _NORMALISED_MAX:
            return np.maximum(out.astype(float) / _NORMALISED_MAX[acc.componentType], -1.0)
        if acc.componentType == FLOAT:
            self._check_finite(index, out)
        limit = self._index_limit.get(index)
        if limit is not None and len(out) and int(out.max()) >= limit:
            raise GltfFormatError(
                f"has triangle indices (accessor {index}) that refer past its {limit} vertices"
            )
        return out

    def _apply_sparse(self, index: int, acc: Any, out: np.ndarray, dtype: np.dtype, width: int):
        sp = acc.sparse
        ictype = np.dtype(_COMPONENT[sp.indices.componentType])
        idx = self._rows(
            sp.indices.bufferView,
            sp.indices.byteOffset or 0,
            sp.count,
            ictype.itemsize,
            ictype.itemsize,
        )
        idx = np.ascontiguousarray(idx).view(ictype).reshape(-1).astype(np.int64)
        if len(idx) and int(idx.max()) >= acc.count:
            raise GltfFormatError(f"has accessor {index} whose sparse indices reach past its end")
        row = dtype.itemsize * width
        vals = self._rows(sp.values.bufferView, sp.values.byteOffset or 0, sp.count, row, row)
        out = out.copy()
        out[idx] = np.ascontiguousarray(vals).view(dtype).reshape(sp.count, width)
        return out

    def _check_finite(self, index: int, out: np.ndarray) -> None:
        bad = ~(np.isfinite(out) & (np.abs(out) <= MAX_AVATAR_COORDINATE))
        if not bad.any():
            return
        row = int(np.flatnonzero(bad.any(axis=1))[0])
        raise GltfFormatError(f"has {self._user_of(index, row)} that is not finite")

    def _user_of(self, index: int, row: int) -> str:
        """Who uses accessor `index` (row `row`), for a sentence: the joint node of an inverse
        bind matrix, the mesh and node of a vertex attribute."""
        gltf = self.gltf
        nodes = [{"name": n.name} for n in gltf.nodes]
        for skin in gltf.skins or []:
            if skin.inverseBindMatrices == index and row < len(skin.joints):
                return f"an inverse bind matrix, of {node_label(nodes, skin.joints[row])},"
        for m, mesh in enumerate(gltf.meshes or []):
            for prim in mesh.primitives:
                for name, value in vars(prim.attributes).items():
                    if value == index:
                        users = [i for i, n in enumerate(gltf.nodes) if n.mesh == m]
                        where = f" on {node_label(nodes, users[0])}" if users else ""
                        mesh_name = f' ("{shown(mesh.name, 40)}")' if mesh.name else ""
                        return f"a {name} value in mesh {m}{mesh_name}{where}"
        return f"a value in accessor {index}"

    # -- images -----------------------------------------------------------------------------
    def image(self, image_index: int) -> np.ndarray | None:
        """(H, W, 4) uint8 or None when the image cannot be found or decoded; downscaled
        past `limits.MAX_TEXTURE_SIDE`; refused (GltfFormatError) past MAX_TEXTURE_PIXELS."""
        img = self.gltf.images[image_index]
        what = f"image {image_index}"
        if img.bufferView is not None:
            raw = bytes(self.view(img.bufferView))
        elif img.uri and img.uri.startswith("data:"):
            raw = self._data_uri(img.uri, what)
        elif img.uri:
            path = self._local_file(img.uri, f"the file of {what}")
            found = self._read_file(path, f"the file of {what}", img.uri, missing_ok=True)
            if found is None:
                log.info("texture %s is missing; the mesh is drawn without it", shown(img.uri))
                return None
            raw = found
        else:
            return None
        try:
            return decode_image(raw)
        except ImageRefused as exc:
            raise GltfFormatError(f"has {what}, which {exc}") from None


# -- the file -------------------------------------------------------------------------------------
_GLB_HEADER = struct.Struct("<4sII")
_GLB_CHUNK = struct.Struct("<I4s")


def _glb_chunks(data: bytes) -> tuple[bytes, bytes | None]:
    """(JSON chunk, BIN chunk or None) of a GLB file, every length checked against the file."""
    if len(data) < _GLB_HEADER.size + _GLB_CHUNK.size:
        raise GltfFormatError("is too short to be a GLB file")
    _, version, length = _GLB_HEADER.unpack_from(data)
    if version != 2:
        raise GltfFormatError(f"is a GLB version {version} file; StickAnimator reads version 2")
    if length > len(data):
        raise GltfFormatError(
            f"says it is {length} bytes long, but the file holds only {len(data)}"
        )
    chunks: list[tuple[bytes, bytes]] = []
    pos = _GLB_HEADER.size
    while pos + _GLB_CHUNK.size <= length:
        size, kind = _GLB_CHUNK.unpack_from(data, pos)
        pos += _GLB_CHUNK.size
        if size > length - pos:
            raise GltfFormatError(
                f"has a GLB chunk of {size} bytes where only {length - pos} are left"
            )
        chunks.append((kind, data[pos : pos + size]))
        pos += size
    if not chunks or chunks[0][0] != b"JSON":
        raise GltfFormatError("is a GLB file without its JSON chunk first")
    blobs = [body for kind, body in chunks[1:] if kind == b"BIN\0"]
    return chunks[0][1], blobs[0] if blobs else None


def _constant(name: str) -> float:
    """NaN and Infinity are read as numbers so that the checks can name where they are."""
    return float(name.replace("Infinity", "inf"))


def _plain(cls: Any, obj: dict) -> Any:
    """A pygltflib dataclass of plain JSON fields from a checked object (unknown keys,
    which glTF allows, dropped)."""
    names = _field_names(cls)
    return cls(**{k: v for k, v in obj.items() if k in names})


@functools.cache
def _field_names(cls: Any) -> frozenset[str]:
    return frozenset(f.name for f in dataclasses.fields(cls))


def load_document(path: Path) -> Any:
    """The checked pygltflib document for a .gltf, .glb or .vrm (a GLB) file.

    The file must be a regular file of at most `limits.MAX_AVATAR_FILE_BYTES`; a GLB's
    chunk lengths must fit it; the JSON must pass `gltf_checks.check_document`. Textures
    given by EXT_texture_webp are used as the textures' sources."""
    import pygltflib

    try:
        data = read_regular_file(path, MAX_AVATAR_FILE_BYTES)
    except UnreadableFile as exc:
        raise GltfFormatError(str(exc)) from None
    text_bytes, blob = _glb_chunks(data) if data[:4] == b"glTF" else (data, None)
    del data
    try:
        text = text_bytes.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise GltfFormatError("is not a glTF file (its JSON is not UTF-8 text)") from None
    try:
        raw = json.loads(text, parse_constant=_constant)
    except RecursionError:
        raise GltfFormatError("is not a glTF file (its JSON is nested too deeply)") from None
    except json.JSONDecodeError as exc:
        raise GltfFormatError(
            f"is not a glTF file (its JSON is not valid: {exc.msg}, line {exc.lineno})"
        ) from None
    except ValueError:  # an integer with more digits than Python converts
        raise GltfFormatError(
            "is not a glTF file (it holds a number that cannot be read)"
        ) from None
    del text
    check_document(raw)
    for texture in raw.get("textures") or []:
        webp = (texture.get("extensions") or {}).get("EXT_texture_webp")
        if webp is not None:
            texture["source"] = webp["source"]
    # the long lists of plain fields (nodes, skins, accessors, views, buffers) are built
    # directly: dataclasses_json's generic decoding costs about a millisecond an item
    plain = {
        "nodes": pygltflib.Node,
        "skins": pygltflib.Skin,
        "accessors": pygltflib.Accessor,
        "bufferViews": pygltflib.BufferView,
        "buffers": pygltflib.Buffer,
    }
    lists = {key: raw.pop(key, None) or [] for key in plain}
    raw.pop("animations", None)  # no reader uses them; their channels can be many thousands
    try:
        with warnings_to_log():
            gltf = pygltflib.GLTF2.from_dict(raw, infer_missing=True)
            for key, cls in plain.items():
                setattr(gltf, key, [_plain(cls, item) for item in lists[key]])
            for acc in gltf.accessors:
                if acc.sparse is not None:
                    sp = acc.sparse
                    acc.sparse = pygltflib.Sparse(
                        count=sp["count"],
                        indices=_plain(pygltflib.AccessorSparseIndices, sp["indices"]),
                        values=_plain(pygltflib.AccessorSparseValues, sp["values"]),
                    )
            for mesh in gltf.meshes:
                for prim in mesh.primitives:
                    if isinstance(prim.attributes, dict):
                        prim.attributes = pygltflib.Attributes(**prim.attributes)
    except (ValueError, TypeError, KeyError, AttributeError, OverflowError):
        # pygltflib's own parse of a value the checks do not look at (e.g. an unused field)
        raise GltfFormatError("is not a readable glTF file") from None
    if blob is not None:
        gltf.set_binary_blob(blob)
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
    names: list[str] = []
    taken: set[str] = set()  # a set, not the list: linear in the joint count
    for n in order:
        name = gltf.nodes[n].name or f"node_{n}"
        names.append(name if name not in taken else f"{name}_{n}")
        taken.add(names[-1])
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
