"""Check a glTF document as plain JSON before anything is built from it.

Every index, offset, stride and count is checked against the sizes the file declares (the
buffers' real sizes are checked when they are read, in `gltf._Reader`), every transform is
finite, and the extensions a file requires are ones the reader has. What passes here cannot
make the avatar builder index past a list, loop, recurse without end or allocate more than
the limits in `io.limits` allow. Each refusal is a `GltfFormatError` whose text is a phrase
that follows the file's name ("has ...", "needs ...").
"""

from __future__ import annotations

import math
from typing import Any

from .limits import MAX_ACCESSOR_COMPONENTS, MAX_AVATAR_COORDINATE, MAX_JOINTS, shown

#: Accessor component types and their sizes in bytes.
COMPONENT_SIZE = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
FLOAT = 5126
_BYTE, _UBYTE, _SHORT, _USHORT, _UINT = 5120, 5121, 5122, 5123, 5125

#: Extensions the reader decodes.
HANDLED_EXTENSIONS = ("EXT_meshopt_compression", "KHR_mesh_quantization", "EXT_texture_webp")
#: Extensions that only change how a model looks or add what an avatar does not use: a file
#: that requires them still gives the right skeleton and mesh.
_IGNORABLE = ("KHR_texture_transform", "KHR_lights_punctual", "KHR_xmp_json_ld")
_IGNORABLE_PREFIXES = ("KHR_materials_",)

#: How deep a node hierarchy may be (real rigs: under 100).
MAX_HIERARCHY_DEPTH = 1000
_MESHOPT_MODES = ("ATTRIBUTES", "TRIANGLES", "INDICES")
_MESHOPT_FILTERS = ("NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL", "COLOR")


class GltfFormatError(Exception):
    """The file is not usable glTF; str is one sentence without the file name."""


def supported(extension: str) -> bool:
    return (
        extension in HANDLED_EXTENSIONS
        or extension in _IGNORABLE
        or extension.startswith(_IGNORABLE_PREFIXES)
    )


def _fail(text: str) -> GltfFormatError:
    return GltfFormatError(text)


def _is_int(value: object) -> bool:
    return type(value) is int


#: Items in each list decoded by pygltflib's generic (slow) decoder: meshes, materials,
#: textures, images, samplers, scenes, animations, cameras.
MAX_DECODED_ITEMS = 10_000
_PLAIN_LISTS = ("nodes", "skins", "accessors", "bufferViews", "buffers")


def _objects(raw: dict, key: str) -> list[dict]:
    value = raw.get(key, [])
    if value is None:
        return []
    if type(value) is not list or not all(type(item) is dict for item in value):
        raise _fail(f"has a {key} entry that is not a list of objects")
    if key not in _PLAIN_LISTS and len(value) > MAX_DECODED_ITEMS:
        raise _fail(
            f"has more than {MAX_DECODED_ITEMS} {key}, more than an avatar StickAnimator reads"
        )
    return value


def _index(value: object, items: list, what: str, kind: str) -> int:
    if not _is_int(value) or not 0 <= value < len(items):  # type: ignore[operator]
        raise _fail(f"has {what} that refers to {kind} {shown(value, 20)}, which does not exist")
    return value  # type: ignore[return-value]


def _uint(obj: dict, key: str, what: str, default: int | None = 0, low: int = 0) -> int:
    value = obj.get(key, default)
    if value is None and default is None:
        raise _fail(f"has {what} without {key}")
    if not _is_int(value) or value < low:  # type: ignore[operator]
        raise _fail(f"has {what} whose {key} is {shown(value, 20)}, not a whole number ≥ {low}")
    return value  # type: ignore[return-value]


def _numbers(value: object, count: int, what: str) -> list[float]:
    if (
        type(value) is not list
        or len(value) != count
        or not all(type(v) in (int, float) for v in value)
    ):
        raise _fail(f"has {what} that is not a list of {count} numbers")
    if not all(math.isfinite(v) and abs(v) <= MAX_AVATAR_COORDINATE for v in value):
        raise _fail(f"has {what} that is not finite (NaN, infinite or beyond ±1e7)")
    return [float(v) for v in value]


def node_label(nodes: list[dict], index: int) -> str:
    name = nodes[index].get("name") if 0 <= index < len(nodes) else None
    return (
        f'node {index} ("{shown(name, 40)}")' if isinstance(name, str) and name else f"node {index}"
    )


def check_document(raw: object) -> None:
    """Raise GltfFormatError unless `raw` (the parsed JSON) is a glTF 2.0 document whose
    references and declared sizes all hold together."""
    if type(raw) is not dict:
        raise _fail("is not a glTF file (its JSON is not an object)")
    asset = raw.get("asset")
    version = asset.get("version") if type(asset) is dict else None
    if not isinstance(version, str) or not version.startswith("2"):
        raise _fail("is not a glTF 2.0 file")
    for key in ("extensionsUsed", "extensionsRequired"):
        names = raw.get(key, [])
        if type(names) is not list or not all(isinstance(n, str) for n in names):
            raise _fail(f"has an {key} entry that is not a list of names")
    for name in raw.get("extensionsRequired", []):
        if not supported(name):
            raise _fail(
                f"needs the glTF extension {shown(name, 60)}, which StickAnimator does not read"
            )
    for key in ("extensions", "extras"):
        if key in raw and type(raw[key]) is not dict:
            raise _fail(f"has an {key} entry that is not an object")
    buffers = _objects(raw, "buffers")
    views = _objects(raw, "bufferViews")
    accessors = _objects(raw, "accessors")
    images = _objects(raw, "images")
    textures = _objects(raw, "textures")
    materials = _objects(raw, "materials")
    meshes = _objects(raw, "meshes")
    nodes = _objects(raw, "nodes")
    skins = _objects(raw, "skins")
    for key in ("scenes", "samplers", "animations", "cameras"):
        _objects(raw, key)
    _check_extension_objects(raw)
    _check_buffers(buffers)
    _check_views(views, buffers)
    _check_accessors(accessors, views)
    _check_images(images, views)
    _check_textures(textures, images)
    _check_materials(materials, textures)
    _check_meshes(meshes, accessors, materials)
    _check_nodes(nodes, meshes, skins)
    _check_skins(skins, nodes, accessors)
    _check_vrm(raw.get("extensions") or {}, nodes)


def _check_extension_objects(raw: dict) -> None:
    """Every "extensions" member the builder reads is an object."""
    for key in ("bufferViews", "textures", "buffers", "materials", "nodes", "meshes"):
        for i, item in enumerate(raw.get(key) or []):
            if "extensions" in item and type(item["extensions"]) is not dict:
                raise _fail(f"has {key[:-1]} {i} whose extensions are not an object")


def _check_buffers(buffers: list[dict]) -> None:
    for i, buf in enumerate(buffers):
        _uint(buf, "byteLength", f"buffer {i}", default=None, low=1)
        if "uri" in buf and not isinstance(buf["uri"], str):
            raise _fail(f"has buffer {i} whose uri is not text")


def _check_views(views: list[dict], buffers: list[dict]) -> None:
    for i, view in enumerate(views):
        what = f"bufferView {i}"
        b = _index(view.get("buffer"), buffers, what, "buffer")
        offset = _uint(view, "byteOffset", what)
        length = _uint(view, "byteLength", what, default=None, low=1)
        if offset + length > buffers[b]["byteLength"]:
            raise _fail(
                f"has {what} that reaches byte {offset + length} of buffer {b}, "
                f"which declares only {buffers[b]['byteLength']}"
            )
        stride = view.get("byteStride")
        if stride is not None and (not _is_int(stride) or not 4 <= stride <= 252 or stride % 4):
            raise _fail(f"has {what} whose byteStride {shown(stride, 20)} is not 4 to 252 in fours")
        ext = (view.get("extensions") or {}).get("EXT_meshopt_compression")
        if ext is not None:
            _check_meshopt(ext, what, length, buffers)


def _check_meshopt(ext: Any, what: str, view_length: int, buffers: list[dict]) -> None:
    what = f"{what} (EXT_meshopt_compression)"
    if type(ext) is not dict:
        raise _fail(f"has {what} that is not an object")
    b = _index(ext.get("buffer"), buffers, what, "buffer")
    offset = _uint(ext, "byteOffset", what)
    length = _uint(ext, "byteLength", what, default=None, low=1)
    if offset + length > buffers[b]["byteLength"]:
        raise _fail(f"has {what} that reaches past the end of buffer {b}")
    stride = _uint(ext, "byteStride", what, default=None, low=1)
    count = _uint(ext, "count", what, default=None, low=1)
    mode = ext.get("mode")
    if mode not in _MESHOPT_MODES:
        raise _fail(
            f"has {what} whose mode {shown(mode, 20)} is not one of {', '.join(_MESHOPT_MODES)}"
        )
    if ext.get("filter", "NONE") not in _MESHOPT_FILTERS:
        raise _fail(f"has {what} whose filter {shown(ext.get('filter'), 20)} is unknown")
    good_stride = stride <= 256 and stride % 4 == 0 if mode == "ATTRIBUTES" else stride in (2, 4)
    if not good_stride:
        raise _fail(f"has {what} whose byteStride {stride} does not suit mode {mode}")
    if mode == "TRIANGLES" and count % 3:
        raise _fail(f"has {what} whose triangle count {count} is not a multiple of 3")
    if count * stride > view_length:
        raise _fail(
            f"has {what} that decodes to {count * stride} bytes, more than its {view_length}"
        )


def _check_accessors(accessors: list[dict], views: list[dict]) -> None:
    total = 0
    for i, acc in enumerate(accessors):
        what = f"accessor {i}"
        ctype = acc.get("componentType")
        if type(ctype) is not int or ctype not in COMPONENT_SIZE:
            raise _fail(f"has {what} with an unknown componentType {shown(ctype, 20)}")
        kind = acc.get("type")
        if not isinstance(kind, str) or kind not in WIDTH:
            raise _fail(f"has {what} with an unknown type {shown(kind, 20)}")
        count = _uint(acc, "count", what, default=None, low=1)
        offset = _uint(acc, "byteOffset", what)
        if "normalized" in acc and type(acc["normalized"]) is not bool:
            raise _fail(f"has {what} whose normalized is not true or false")
        row = COMPONENT_SIZE[ctype] * WIDTH[kind]
        total += count * WIDTH[kind]
        if total > MAX_ACCESSOR_COMPONENTS:
            raise _fail(
                f"has accessors holding more than {MAX_ACCESSOR_COMPONENTS // 1_000_000} "
                "million numbers, more than an avatar StickAnimator reads"
            )
        if acc.get("bufferView") is not None:
            v = _index(acc["bufferView"], views, what, "bufferView")
            stride = views[v].get("byteStride") or row
            need = offset + stride * (count - 1) + row
            if need > views[v]["byteLength"]:
                raise _fail(
                    f"has {what} whose {count} items need {need} bytes of bufferView {v}, "
                    f"which holds {views[v]['byteLength']}"
                )
        elif offset:
            raise _fail(f"has {what} with a byteOffset but no bufferView")
        if "sparse" in acc:
            _check_sparse(acc["sparse"], what, count, row, views)


def _check_sparse(sparse: Any, what: str, count: int, row: int, views: list[dict]) -> None:
    what = f"{what}'s sparse part"
    if type(sparse) is not dict:
        raise _fail(f"has {what} that is not an object")
    n = _uint(sparse, "count", what, default=None, low=1)
    if n > count:
        raise _fail(f"has {what} with {n} items, more than the accessor's {count}")
    for part, size in (("indices", None), ("values", row)):
        obj = sparse.get(part)
        if type(obj) is not dict:
            raise _fail(f"has {what} without {part}")
        v = _index(obj.get("bufferView"), views, f"{what}'s {part}", "bufferView")
        offset = _uint(obj, "byteOffset", f"{what}'s {part}")
        if size is None:
            ctype = obj.get("componentType")
            if type(ctype) is not int or ctype not in (_UBYTE, _USHORT, _UINT):
                raise _fail(f"has {what} whose indices are not unsigned integers")
            size = COMPONENT_SIZE[ctype]
        if offset + size * n > views[v]["byteLength"]:
            raise _fail(f"has {what} whose {part} reach past the end of bufferView {v}")


def _check_images(images: list[dict], views: list[dict]) -> None:
    for i, img in enumerate(images):
        if img.get("bufferView") is not None:
            _index(img["bufferView"], views, f"image {i}", "bufferView")
        elif "uri" in img and not isinstance(img["uri"], str):
            raise _fail(f"has image {i} whose uri is not text")


def _check_textures(textures: list[dict], images: list[dict]) -> None:
    for i, tex in enumerate(textures):
        if tex.get("source") is not None:
            _index(tex["source"], images, f"texture {i}", "image")
        webp = (
            (tex.get("extensions") or {}).get("EXT_texture_webp")
            if type(tex.get("extensions")) is dict
            else None
        )
        if webp is not None:
            if type(webp) is not dict:
                raise _fail(f"has texture {i} whose EXT_texture_webp is not an object")
            _index(webp.get("source"), images, f"texture {i} (EXT_texture_webp)", "image")


def _check_materials(materials: list[dict], textures: list[dict]) -> None:
    for i, mat in enumerate(materials):
        pbr = mat.get("pbrMetallicRoughness")
        if pbr is None:
            continue
        if type(pbr) is not dict:
            raise _fail(f"has material {i} whose pbrMetallicRoughness is not an object")
        if "baseColorFactor" in pbr:
            _numbers(pbr["baseColorFactor"], 4, f"material {i}'s baseColorFactor")
        info = pbr.get("baseColorTexture")
        if info is not None:
            if type(info) is not dict:
                raise _fail(f"has material {i} whose baseColorTexture is not an object")
            _index(info.get("index"), textures, f"material {i}", "texture")
            coord = info.get("texCoord", 0)
            if not _is_int(coord) or not 0 <= coord < 8:
                raise _fail(f"has material {i} whose texCoord is not 0 to 7")


#: Attribute -> (allowed types, allowed component types, normalised integers allowed).
_ATTRIBUTE_RULES: dict[str, tuple[tuple[str, ...], tuple[int, ...]]] = {
    # integer positions, normals and UVs come with KHR_mesh_quantization
    "POSITION": (("VEC3",), (FLOAT, _BYTE, _UBYTE, _SHORT, _USHORT)),
    "NORMAL": (("VEC3",), (FLOAT, _BYTE, _SHORT)),
    "TEXCOORD": (("VEC2",), (FLOAT, _BYTE, _UBYTE, _SHORT, _USHORT)),
    "JOINTS": (("VEC4",), (_UBYTE, _USHORT)),
    "WEIGHTS": (("VEC4",), (FLOAT, _UBYTE, _USHORT)),
}


def _check_meshes(meshes: list[dict], accessors: list[dict], materials: list[dict]) -> None:
    for m, mesh in enumerate(meshes):
        prims = mesh.get("primitives")
        if type(prims) is not list or not prims or not all(type(p) is dict for p in prims):
            raise _fail(f"has mesh {m} without a list of primitives")
        for k, prim in enumerate(prims):
            what = f"mesh {m} primitive {k}"
            attrs = prim.get("attributes")
            if type(attrs) is not dict:
                raise _fail(f"has {what} without attributes")
            counts = set()
            for name, value in attrs.items():
                a = _index(value, accessors, f"{what} attribute {shown(name, 30)}", "accessor")
                counts.add(accessors[a]["count"])
                rule = _ATTRIBUTE_RULES.get(
                    name.split("_", 1)[0] if "_" in name and name[0] != "_" else name
                )
                if rule is not None and (
                    accessors[a]["type"] not in rule[0]
                    or accessors[a]["componentType"] not in rule[1]
                ):
                    raise _fail(f"has {what} whose {shown(name, 30)} accessor has the wrong type")
            if len(counts) > 1:
                raise _fail(f"has {what} whose attributes have different counts")
            if prim.get("indices") is not None:
                a = _index(prim["indices"], accessors, what, "accessor")
                if accessors[a]["type"] != "SCALAR" or accessors[a]["componentType"] not in (
                    _UBYTE,
                    _USHORT,
                    _UINT,
                ):
                    raise _fail(f"has {what} whose indices are not unsigned integer scalars")
            if prim.get("material") is not None:
                _index(prim["material"], materials, what, "material")
            mode = prim.get("mode", 4)
            if not _is_int(mode) or not 0 <= mode <= 6:
                raise _fail(f"has {what} with an unknown mode {shown(mode, 20)}")


def _check_nodes(nodes: list[dict], meshes: list[dict], skins: list[dict]) -> None:
    parent = [-1] * len(nodes)
    for i, node in enumerate(nodes):
        label = node_label(nodes, i)
        name = node.get("name")
        if name is not None and not isinstance(name, str):
            raise _fail(f"has node {i} whose name is not text")
        children = node.get("children", [])
        if type(children) is not list:
            raise _fail(f"has {label} whose children are not a list")
        for c in children:
            _index(c, nodes, label, "child node")
            if c == i or parent[c] >= 0:
                raise _fail(f"has {node_label(nodes, c)} with more than one parent")
            parent[c] = i
        if node.get("mesh") is not None:
            _index(node["mesh"], meshes, label, "mesh")
        if node.get("skin") is not None:
            _index(node["skin"], skins, label, "skin")
        if node.get("matrix") is not None:
            _numbers(node["matrix"], 16, f"{label} with a matrix")
        for key, width in (("translation", 3), ("rotation", 4), ("scale", 3)):
            if node.get(key) is not None:
                values = _numbers(node[key], width, f"{label} with a {key}")
                if key == "rotation" and math.fsum(v * v for v in values) < 1e-12:
                    raise _fail(f"has {label} with a rotation of length zero")
    _check_acyclic(nodes, parent)


def _check_acyclic(nodes: list[dict], parent: list[int]) -> None:
    """Each node's chain of parents ends at a root within MAX_HIERARCHY_DEPTH steps."""
    depth = [0 if p < 0 else -1 for p in parent]  # -1: not yet known
    for i in range(len(nodes)):
        chain, n = [], i
        while depth[n] < 0:
            chain.append(n)
            depth[n] = -2  # on the current chain
            n = parent[n]
            if depth[n] == -2:
                raise _fail(f"has a loop in its node hierarchy at {node_label(nodes, n)}")
        d = depth[n]
        for m in reversed(chain):
            d += 1
            depth[m] = d
        if d > MAX_HIERARCHY_DEPTH:
            raise _fail(f"has a node hierarchy more than {MAX_HIERARCHY_DEPTH} levels deep")


def _check_skins(skins: list[dict], nodes: list[dict], accessors: list[dict]) -> None:
    used: set[int] = set()
    for s, skin in enumerate(skins):
        joints = skin.get("joints")
        if type(joints) is not list or not joints:
            raise _fail(f"has skin {s} without a list of joints")
        for j in joints:
            used.add(_index(j, nodes, f"skin {s}", "joint node"))
        if len(used) > MAX_JOINTS:
            raise _fail(
                f"has more than {MAX_JOINTS} skin joints, more than a rig StickAnimator reads"
            )
        if skin.get("inverseBindMatrices") is not None:
            a = _index(skin["inverseBindMatrices"], accessors, f"skin {s}", "accessor")
            acc = accessors[a]
            if (
                acc["type"] != "MAT4"
                or acc["componentType"] != FLOAT
                or acc["count"] != len(joints)
            ):
                raise _fail(
                    f"has skin {s} whose inverse bind matrices are not {len(joints)} float 4x4 matrices"
                )
        if skin.get("skeleton") is not None:
            _index(skin["skeleton"], nodes, f"skin {s}", "node")


def _check_vrm(extensions: dict, nodes: list[dict]) -> None:
    """The VRM humanoid maps (1.0: name -> {"node": i}; 0.x: [{"bone", "node"}])."""
    for key in ("VRMC_vrm", "VRM"):
        if key not in extensions:
            continue
        ext = extensions[key]
        humanoid = ext.get("humanoid") if type(ext) is dict else None
        bones = humanoid.get("humanBones") if type(humanoid) is dict else None
        if type(ext) is not dict or (humanoid is not None and type(humanoid) is not dict):
            raise _fail(f"has a {key} extension that is not an object")
        if bones is None:
            continue
        if key == "VRMC_vrm":
            if type(bones) is not dict:
                raise _fail("has VRM humanBones that are not an object")
            entries = [(name, v) for name, v in bones.items()]
        else:
            if type(bones) is not list:
                raise _fail("has VRM humanBones that are not a list")
            entries = [(e.get("bone") if type(e) is dict else None, e) for e in bones]
        for name, entry in entries:
            if type(entry) is not dict:
                raise _fail(f"has the VRM bone {shown(name, 30)} that is not an object")
            if key == "VRMC_vrm" and "node" not in entry:
                continue  # the reader skips bones without a node
            if key == "VRM" and ("bone" not in entry or entry.get("node", -1) == -1):
                continue
            if key == "VRM" and not isinstance(name, str):
                raise _fail("has a VRM bone whose name is not text")
            _index(entry["node"], nodes, f"the VRM bone {shown(name, 30)}", "node")
