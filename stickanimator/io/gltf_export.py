"""Write an avatar with one animation as glTF 2.0 (.glb, or .gltf with the data embedded).

A pure writer: it takes plain data (`core.skeleton.Avatar`, a `core.retarget.AvatarMotion`
solved for every exported frame, the fps and a name) and knows nothing of projects or
documents. The file holds the avatar's skinned meshes with their materials and textures, one
node per skeleton joint in its rest pose, one skin per distinct set of inverse bind matrices,
and one animation named after the project: a rotation channel for every joint that moves and
a translation channel for the skeleton's root(s), sampled at `fps` with LINEAR interpolation.
Quaternions are kept in one hemisphere from frame to frame (`core.retarget.keep_hemisphere`),
so nothing interpolates the long way round. Output passes the Khronos glTF validator with no
errors or warnings.
"""

from __future__ import annotations

import base64
import io as _io
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pygltflib

from ..core.retarget import AvatarMotion, keep_hemisphere
from ..core.skeleton import Avatar, SkinnedMesh
from .stickfile import write_atomic

_FLOAT, _UINT8, _UINT16, _UINT32 = 5126, 5121, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_LINEAR, _LINEAR_MIPMAP_LINEAR, _REPEAT = 9729, 9987, 10497
#: a joint whose local rotation stays this close to its rest rotation gets no channel
_STILL = 1e-7

Progress = Callable[[float], bool]


class _Blob:
    """The binary buffer, built as aligned bufferViews."""

    def __init__(self) -> None:
        self.chunks: list[bytes] = []
        self.size = 0
        self.views: list[pygltflib.BufferView] = []

    def view(self, data: bytes, target: int | None = None) -> int:
        pad = (-self.size) % 4
        if pad:
            self.chunks.append(b"\0" * pad)
            self.size += pad
        self.views.append(
            pygltflib.BufferView(
                buffer=0, byteOffset=self.size, byteLength=len(data), target=target
            )
        )
        self.chunks.append(data)
        self.size += len(data)
        return len(self.views) - 1

    def data(self) -> bytes:
        tail = (-self.size) % 4
        return b"".join(self.chunks) + b"\0" * tail


class _Builder:
    def __init__(self) -> None:
        self.blob = _Blob()
        self.accessors: list[pygltflib.Accessor] = []

    def accessor(
        self,
        array: np.ndarray,
        kind: str,
        component: int = _FLOAT,
        target: int | None = None,
        bounds: bool = False,
    ) -> int:
        dtype = {_FLOAT: np.float32, _UINT8: np.uint8, _UINT16: np.uint16, _UINT32: np.uint32}
        a = np.ascontiguousarray(array, dtype=dtype[component])
        count = a.shape[0]
        view = self.blob.view(a.tobytes(), target)
        acc = pygltflib.Accessor(bufferView=view, componentType=component, count=count, type=kind)
        if bounds:
            flat = a.reshape(count, -1)
            acc.min = [float(v) for v in flat.min(axis=0)]
            acc.max = [float(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _unit(vectors: np.ndarray, fallback: tuple[float, ...]) -> np.ndarray:
    v = np.asarray(vectors, dtype=np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = np.isfinite(n) & (n > 1e-12)
    return np.where(ok, v / np.where(ok, n, 1.0), np.asarray(fallback, dtype=np.float64))


def _skin_influences(mesh: SkinnedMesh, skin_joints: np.ndarray) -> tuple[list, list]:
    """(JOINTS_n arrays, WEIGHTS_n arrays), four influences each, indices into skin_joints;
    unused slots have weight 0 and index 0, and weights sum to 1."""
    slot = np.full(int(skin_joints.max()) + 1, 0, dtype=np.int64)
    slot[skin_joints] = np.arange(len(skin_joints))
    joints = slot[np.asarray(mesh.joints, dtype=np.int64)]
    weights = np.asarray(mesh.weights, dtype=np.float64).copy()
    # merge duplicate joints on one vertex (the validator refuses them)
    k = joints.shape[1]
    for a in range(k):
        for b in range(a + 1, k):
            same = (joints[:, a] == joints[:, b]) & (weights[:, b] > 0)
            weights[same, a] += weights[same, b]
            weights[same, b] = 0.0
    width = -(-k // 4) * 4
    if width != k:
        joints = np.pad(joints, ((0, 0), (0, width - k)))
        weights = np.pad(weights, ((0, 0), (0, width - k)))
    total = weights.sum(axis=1, keepdims=True)
    weights = np.where(total > 0, weights / np.where(total > 0, total, 1.0), 0.0)
    weights[total[:, 0] <= 0, 0] = 1.0  # an unweighted vertex follows the skin's first joint
    weights = weights.astype(np.float32)
    # float32 rounding: put the remainder on each vertex's largest weight
    big = np.argmax(weights, axis=1)
    rows = np.arange(len(weights))
    weights[rows, big] += np.float32(1.0) - weights.sum(axis=1, dtype=np.float32)
    joints[weights <= 0] = 0
    return (
        [joints[:, i : i + 4] for i in range(0, width, 4)],
        [weights[:, i : i + 4] for i in range(0, width, 4)],
    )


def _png(texture: np.ndarray) -> bytes:
    from PIL import Image

    out = _io.BytesIO()
    Image.fromarray(np.asarray(texture, dtype=np.uint8), "RGBA").save(out, "PNG")
    return out.getvalue()


def animated_gltf(
    avatar: Avatar,
    motion: AvatarMotion,
    fps: float,
    name: str,
    progress: Progress | None = None,
) -> pygltflib.GLTF2 | None:
    """The pygltflib document with its binary blob set; None when `progress` said stop."""
    sk = avatar.skeleton
    J = sk.n_joints
    F = motion.frame_count
    if F < 1:
        raise ValueError("there are no frames to export")
    if motion.local_rotations.shape != (F, J, 4):
        raise ValueError(f"the motion has {motion.local_rotations.shape[1]} joints, the avatar {J}")
    b = _Builder()
    children: list[list[int]] = [[] for _ in range(J)]
    for j, p in enumerate(sk.parents):
        if p >= 0:
            children[int(p)].append(j)
    nodes = [
        pygltflib.Node(
            name=sk.names[j],
            translation=[float(v) for v in sk.rest_translations[j]],
            rotation=[float(v) for v in _unit(sk.rest_rotations[j], (0, 0, 0, 1))],
            scale=[float(v) for v in sk.rest_scales[j]],
            children=children[j] or None,
        )
        for j in range(J)
    ]
    roots = [j for j in range(J) if sk.parents[j] < 0]
    # a skin's joints need one common root: several skeleton roots hang under one plain node
    top = roots[0]
    if len(roots) > 1:
        nodes.append(pygltflib.Node(name=f"{avatar.name or 'avatar'} skeleton", children=roots))
        top = len(nodes) - 1
    # materials, textures, meshes, skins
    images: list[pygltflib.Image] = []
    textures: list[pygltflib.Texture] = []
    materials: list[pygltflib.Material] = []
    meshes: list[pygltflib.Mesh] = []
    skins: list[pygltflib.Skin] = []
    skin_of: dict[bytes, int] = {}
    mesh_nodes: list[int] = []
    for m_index, mesh in enumerate(avatar.meshes):
        if progress is not None and not progress(0.4 * m_index / max(len(avatar.meshes), 1)):
            return None
        skin_joints = np.arange(J)  # the mesh's inverse binds are aligned with the skeleton
        ibm = np.asarray(mesh.inverse_bind, dtype=np.float64)[skin_joints]
        key = ibm.astype(np.float32).tobytes()
        if key not in skin_of:
            acc = b.accessor(np.transpose(ibm, (0, 2, 1)).reshape(-1, 16), "MAT4")
            skins.append(
                pygltflib.Skin(
                    inverseBindMatrices=acc,
                    joints=[int(j) for j in skin_joints],
                    skeleton=top,
                )
            )
            skin_of[key] = len(skins) - 1
        positions = np.asarray(mesh.positions, dtype=np.float32)
        attributes = pygltflib.Attributes(
            POSITION=b.accessor(positions, "VEC3", target=_ARRAY_BUFFER, bounds=True),
            NORMAL=b.accessor(_unit(mesh.normals, (0, 1, 0)), "VEC3", target=_ARRAY_BUFFER),
        )
        joint_sets, weight_sets = _skin_influences(mesh, skin_joints)
        joint_type = _UINT8 if J <= 256 else _UINT16
        for k, (jn, wt) in enumerate(zip(joint_sets, weight_sets, strict=True)):
            setattr(
                attributes,
                f"JOINTS_{k}",
                b.accessor(jn, "VEC4", joint_type, target=_ARRAY_BUFFER),
            )
            setattr(attributes, f"WEIGHTS_{k}", b.accessor(wt, "VEC4", target=_ARRAY_BUFFER))
        pbr = pygltflib.PbrMetallicRoughness(
            baseColorFactor=[float(np.clip(v, 0.0, 1.0)) for v in mesh.base_color],
            metallicFactor=0.0,
            roughnessFactor=0.8,
        )
        if mesh.texture is not None and mesh.uvs is not None:
            attributes.TEXCOORD_0 = b.accessor(mesh.uvs, "VEC2", target=_ARRAY_BUFFER)
            images.append(
                pygltflib.Image(bufferView=b.blob.view(_png(mesh.texture)), mimeType="image/png")
            )
            textures.append(pygltflib.Texture(sampler=0, source=len(images) - 1))
            pbr.baseColorTexture = pygltflib.TextureInfo(index=len(textures) - 1)
        alpha = "BLEND" if float(mesh.base_color[3]) < 1.0 else "OPAQUE"
        materials.append(
            pygltflib.Material(
                name=mesh.name or f"material_{m_index}", pbrMetallicRoughness=pbr, alphaMode=alpha
            )
        )
        indices = np.asarray(mesh.indices, dtype=np.uint32).reshape(-1)
        index_type = _UINT16 if len(positions) <= 65535 else _UINT32
        prim = pygltflib.Primitive(
            attributes=attributes,
            indices=b.accessor(indices, "SCALAR", index_type, target=_ELEMENT_ARRAY_BUFFER),
            material=len(materials) - 1,
            mode=4,
        )
        meshes.append(pygltflib.Mesh(name=mesh.name or f"mesh_{m_index}", primitives=[prim]))
        nodes.append(
            pygltflib.Node(
                name=mesh.name or f"mesh_{m_index}", mesh=len(meshes) - 1, skin=skin_of[key]
            )
        )
        mesh_nodes.append(len(nodes) - 1)
    if progress is not None and not progress(0.45):
        return None
    # the animation
    times = np.arange(F, dtype=np.float64) / float(fps)
    time_acc = b.accessor(times[:, None], "SCALAR", bounds=True)
    rest = _unit(sk.rest_rotations, (0, 0, 0, 1))
    quats = keep_hemisphere(_unit(motion.local_rotations, (0, 0, 0, 1)), rest)
    still = np.all(np.abs(np.einsum("fjk,jk->fj", quats, rest)) > 1.0 - _STILL, axis=0)
    samplers: list[pygltflib.AnimationSampler] = []
    channels: list[pygltflib.AnimationChannel] = []

    def channel(node: int, path: str, values: np.ndarray, kind: str) -> None:
        out = b.accessor(values, kind)
        samplers.append(
            pygltflib.AnimationSampler(input=time_acc, output=out, interpolation="LINEAR")
        )
        channels.append(
            pygltflib.AnimationChannel(
                sampler=len(samplers) - 1,
                target=pygltflib.AnimationChannelTarget(node=node, path=path),
            )
        )

    animated = [j for j in range(J) if not still[j]]
    for n, j in enumerate(animated):
        if progress is not None and n % 8 == 0 and not progress(0.45 + 0.45 * n / len(animated)):
            return None
        channel(j, "rotation", quats[:, j], "VEC4")
    root_t = np.asarray(motion.root_translation, dtype=np.float64).reshape(F, 3)
    for j in roots:
        channel(j, "translation", sk.rest_translations[j] + root_t, "VEC3")
    data = b.blob.data()
    gltf = pygltflib.GLTF2(
        asset=pygltflib.Asset(generator="StickAnimator", version="2.0"),
        scene=0,
        scenes=[pygltflib.Scene(name=name, nodes=[top, *mesh_nodes])],
        nodes=nodes,
        meshes=meshes,
        materials=materials,
        skins=skins,
        accessors=b.accessors,
        bufferViews=b.blob.views,
        buffers=[pygltflib.Buffer(byteLength=len(data))],
        animations=[pygltflib.Animation(name=name, samplers=samplers, channels=channels)],
    )
    if textures:
        gltf.textures = textures
        gltf.images = images
        gltf.samplers = [
            pygltflib.Sampler(
                magFilter=_LINEAR, minFilter=_LINEAR_MIPMAP_LINEAR, wrapS=_REPEAT, wrapT=_REPEAT
            )
        ]
    gltf.set_binary_blob(data)
    return gltf


def write_animated_gltf(
    path: str | os.PathLike,
    avatar: Avatar,
    motion: AvatarMotion,
    fps: float,
    name: str,
    progress: Progress | None = None,
) -> bool:
    """Write `path` (.glb binary, .gltf JSON with the buffer embedded as a data URI)
    atomically; False (nothing written) when `progress(fraction)` returned False."""
    gltf = animated_gltf(avatar, motion, fps, name, progress)
    if gltf is None:
        return False
    path = Path(path)
    if path.suffix.lower() == ".gltf":
        blob = gltf.binary_blob() or b""
        gltf.buffers[0].uri = "data:application/octet-stream;base64," + base64.b64encode(
            blob
        ).decode("ascii")
        gltf.set_binary_blob(b"")
        payload = gltf.gltf_to_json().encode("utf-8")
    else:
        payload = b"".join(gltf.save_to_bytes())
    if progress is not None and not progress(0.95):
        return False
    write_atomic(path, payload)
    if progress is not None:
        progress(1.0)
    return True
