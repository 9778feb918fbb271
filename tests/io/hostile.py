"""Small avatar files built by the tests of hostile input: a two-joint skinned triangle as
glTF JSON plus its binary buffer, written as .gltf (external or embedded buffer) or .glb,
and a matching .md5mesh text."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np

FLOAT, UBYTE, USHORT, SHORT = 5126, 5121, 5123, 5122


def skinned_triangle() -> tuple[dict, bytes]:
    """(glTF JSON, buffer bytes): nodes Hips > Spine and a skinned mesh node; accessors
    0 POSITION, 1 JOINTS_0, 2 WEIGHTS_0, 3 indices, 4 inverse binds, 5 TEXCOORD_0."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    joints = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]], np.uint8)
    weights = np.array([[1, 0, 0, 0]] * 3, np.float32)
    indices = np.array([0, 1, 2, 0], np.uint16)  # padded to 4 bytes; count 3
    ibm = np.stack([np.eye(4), np.eye(4)]).astype(np.float32)
    ibm[1, 3, 1] = -1.0  # column-major: translation (0, -1, 0) of the second joint
    uvs = np.array([[0, 0], [1, 0], [0, 1]], np.float32)
    parts = [positions, joints, weights, indices, ibm, uvs]
    blob, views = b"", []
    for a in parts:
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": a.nbytes})
        blob += a.tobytes()
    accessors = [
        {"bufferView": 0, "componentType": FLOAT, "count": 3, "type": "VEC3"},
        {"bufferView": 1, "componentType": UBYTE, "count": 3, "type": "VEC4"},
        {"bufferView": 2, "componentType": FLOAT, "count": 3, "type": "VEC4"},
        {"bufferView": 3, "componentType": USHORT, "count": 3, "type": "SCALAR"},
        {"bufferView": 4, "componentType": FLOAT, "count": 2, "type": "MAT4"},
        {"bufferView": 5, "componentType": FLOAT, "count": 3, "type": "VEC2"},
    ]
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 2]}],
        "nodes": [
            {"name": "Hips", "children": [1], "translation": [0.0, 0.0, 0.0]},
            {"name": "Spine", "translation": [0.0, 1.0, 0.0]},
            {"name": "Body", "mesh": 0, "skin": 0},
        ],
        "skins": [{"joints": [0, 1], "inverseBindMatrices": 4}],
        "meshes": [
            {
                "name": "Body",
                "primitives": [
                    {
                        "attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2},
                        "indices": 3,
                    }
                ],
            }
        ],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    return doc, blob


def with_texture(doc: dict, uri: str | None = None, **image) -> dict:
    """The triangle textured by image 0 (given by `uri` or the `image` fields)."""
    doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = 5
    doc["meshes"][0]["primitives"][0]["material"] = 0
    doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    doc["textures"] = [{"source": 0}]
    doc["images"] = [{"uri": uri} if uri is not None else image]
    return doc


def write_gltf(
    folder: Path, doc: dict, blob: bytes | None, name: str = "hero.gltf", bin_name: str = "hero.bin"
) -> Path:
    """A .gltf whose buffer 0 is `bin_name` beside it (when `blob` is given and the buffer
    has no uri yet)."""
    folder.mkdir(parents=True, exist_ok=True)
    doc = json.loads(json.dumps(doc))
    if blob is not None and "uri" not in doc["buffers"][0]:
        (folder / bin_name).write_bytes(blob)
        doc["buffers"][0]["uri"] = bin_name
    path = folder / name
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def embedded(doc: dict, blob: bytes) -> dict:
    doc = json.loads(json.dumps(doc))
    doc["buffers"][0]["uri"] = (
        "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    )
    return doc


def glb_bytes(doc: dict, blob: bytes) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob = blob + b"\0" * (-len(blob) % 4)
    body = (
        struct.pack("<I4s", len(text), b"JSON")
        + text
        + struct.pack("<I4s", len(blob), b"BIN\0")
        + blob
    )
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


MD5_TRIANGLE = """MD5Version 10
commandline ""

numJoints 2
numMeshes 1

joints {
	"origin"	-1 ( 0.0 0.0 0.0 ) ( 0.0 0.0 0.0 )		// root
	"spine"	0 ( 0.0 0.0 10.0 ) ( 0.0 0.0 0.0 )		// origin
}

mesh {
	shader "body"

	numverts 3
	vert 0 ( 0.0 0.0 ) 0 1
	vert 1 ( 1.0 0.0 ) 1 1
	vert 2 ( 0.0 1.0 ) 2 2

	numtris 1
	tri 0 0 2 1

	numweights 4
	weight 0 0 1.0 ( 0.0 0.0 0.0 )
	weight 1 0 1.0 ( 1.0 0.0 0.0 )
	weight 2 1 0.5 ( 0.0 0.0 0.0 )
	weight 3 0 0.5 ( 0.0 0.0 10.0 )
}
"""
