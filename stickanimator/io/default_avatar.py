"""Build the built-in default avatar and write it as resources/avatars/default.glb.

Run `python -m stickanimator.io.default_avatar [OUT.glb]`. The figure is made of trimesh
primitives (capsules, spheres) in metres, Y-up, facing +z, resting in an A-pose (arms 30
degrees below horizontal), with bones named like Unity/VRM humanoid bones (Hips, Spine,
Chest, Neck, Head, LeftShoulder, LeftUpperArm, LeftLowerArm, LeftHand, LeftUpperLeg,
LeftLowerLeg, LeftFoot, LeftToes and the Right ones). Each primitive is weighted to its bone
and blends half-and-half into the neighbouring bone across each joint, so elbows and knees
bend smoothly. The output is deterministic and passes the Khronos glTF validator.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ARM_DROP_DEG = 30.0


def _joints() -> list[tuple[str, str | None, np.ndarray]]:
    """(name, parent, world position) in hierarchy order."""
    drop = np.radians(ARM_DROP_DEG)
    out: list[tuple[str, str | None, np.ndarray]] = []

    def add(name, parent, pos):
        out.append((name, parent, np.asarray(pos, dtype=float)))

    add("Hips", None, (0.0, 0.95, 0.0))
    add("Spine", "Hips", (0.0, 1.06, 0.0))
    add("Chest", "Spine", (0.0, 1.24, 0.0))
    add("Neck", "Chest", (0.0, 1.45, 0.0))
    add("Head", "Neck", (0.0, 1.55, 0.0))
    for side, sx in (("Left", 1.0), ("Right", -1.0)):
        arm_dir = np.array([sx * np.cos(drop), -np.sin(drop), 0.0])
        shoulder = np.array([sx * 0.19, 1.40, 0.0])
        add(f"{side}Shoulder", "Chest", (sx * 0.04, 1.39, 0.0))
        add(f"{side}UpperArm", f"{side}Shoulder", shoulder)
        add(f"{side}LowerArm", f"{side}UpperArm", shoulder + 0.28 * arm_dir)
        add(f"{side}Hand", f"{side}LowerArm", shoulder + 0.53 * arm_dir)
    for side, sx in (("Left", 1.0), ("Right", -1.0)):
        add(f"{side}UpperLeg", "Hips", (sx * 0.095, 0.91, 0.0))
        add(f"{side}LowerLeg", f"{side}UpperLeg", (sx * 0.095, 0.50, 0.01))
        add(f"{side}Foot", f"{side}LowerLeg", (sx * 0.095, 0.09, 0.0))
        add(f"{side}Toes", f"{side}Foot", (sx * 0.095, 0.03, 0.13))
    return out


def _segment(a, b, radius, scale_xz=(1.0, 1.0)):
    """A trimesh capsule from point a to point b (radius in metres), optionally squashed."""
    import trimesh

    a, b = np.asarray(a, float), np.asarray(b, float)
    length = float(np.linalg.norm(b - a))
    cap = trimesh.creation.capsule(height=max(length, 1e-3), radius=radius, count=[16, 16])
    cap.apply_translation([0, 0, length / 2])  # capsule along +z, from 0 to length
    squash = np.diag([scale_xz[0], scale_xz[1], 1.0, 1.0])
    cap.apply_transform(squash)
    z = (b - a) / max(length, 1e-9)
    ref = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, a
    cap.apply_transform(m)
    return cap


def _sphere(center, radius, scale=(1.0, 1.0, 1.0), subdivisions=3):
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    s.apply_transform(np.diag([*scale, 1.0]))
    s.apply_translation(center)
    return s


def build_parts():
    """(joints, parts): parts are (material, trimesh, bone, bone_from, bone_to, neighbours)."""
    joints = _joints()
    pos = {n: p for n, _, p in joints}
    parts = []
    skin_mat, shirt, trousers, shoes = "skin", "shirt", "trousers", "shoes"

    def part(material, mesh, bone, a, b, parent=None, child=None):
        parts.append(
            (material, mesh, bone, np.asarray(a, float), np.asarray(b, float), parent, child)
        )

    head_c = pos["Head"] + [0, 0.11, 0.01]
    part(
        skin_mat,
        _sphere(head_c, 0.11, (0.9, 1.05, 1.0)),
        "Head",
        pos["Head"],
        head_c + [0, 0.1, 0],
        "Neck",
        None,
    )
    part(
        skin_mat,
        _sphere(head_c + [0, -0.005, 0.105], 0.022),
        "Head",
        pos["Head"],
        head_c,
        None,
        None,
    )  # nose: +z is the front
    # a face (eyes, brows, mouth; small, so coarser spheres), so that the front of the head is
    # told from its back: by the user, and by a pose detector tracing the avatar's pictures (a
    # blank sphere is read as a head seen from behind)
    for x in (-0.037, 0.037):
        eye = head_c + [x, 0.018, 0.094]
        part("eye_white", _sphere(eye, 0.021, (1.0, 0.8, 0.6), 2), "Head", pos["Head"], head_c)
        part(
            "features",
            _sphere(eye + [0, 0, 0.006], 0.011, subdivisions=2),
            "Head",
            pos["Head"],
            head_c,
        )
        brow = head_c + [x, 0.05, 0.086]
        part("features", _sphere(brow, 0.022, (1.0, 0.22, 0.4), 2), "Head", pos["Head"], head_c)
    # hair over the back and top of the head (a back view is then told by it, as a person's)
    part(
        "hair",
        _sphere(head_c + [0, 0.012, -0.03], 0.116, (0.93, 1.07, 1.0)),
        "Head",
        pos["Head"],
        head_c,
    )
    mouth = head_c + [0, -0.055, 0.09]
    part("lips", _sphere(mouth, 0.026, (1.0, 0.28, 0.45), 2), "Head", pos["Head"], head_c)
    part(
        skin_mat,
        _segment(pos["Neck"] - [0, 0.03, 0], pos["Head"] + [0, 0.03, 0], 0.05),
        "Neck",
        pos["Neck"],
        pos["Head"],
        "Chest",
        "Head",
    )
    part(
        shirt,
        _segment(pos["Spine"] + [0, 0.02, 0], pos["Neck"] - [0, 0.06, 0], 0.16, (1.0, 0.62)),
        "Chest",
        pos["Chest"],
        pos["Neck"],
        "Spine",
        "Neck",
    )
    part(
        shirt,
        _segment(pos["Hips"] + [0, 0.02, 0], pos["Chest"], 0.14, (1.0, 0.65)),
        "Spine",
        pos["Spine"],
        pos["Chest"],
        "Hips",
        "Chest",
    )
    part(
        trousers,
        _segment(pos["Hips"] - [0, 0.07, 0], pos["Spine"], 0.145, (1.0, 0.7)),
        "Hips",
        pos["Hips"],
        pos["Spine"],
        None,
        "Spine",
    )
    for side in ("Left", "Right"):
        sh, up, lo, ha = (pos[f"{side}{n}"] for n in ("Shoulder", "UpperArm", "LowerArm", "Hand"))
        hand_dir = (ha - lo) / np.linalg.norm(ha - lo)
        part(shirt, _segment(sh, up, 0.055), f"{side}Shoulder", sh, up, "Chest", f"{side}UpperArm")
        part(
            shirt,
            _segment(up, lo, 0.052),
            f"{side}UpperArm",
            up,
            lo,
            f"{side}Shoulder",
            f"{side}LowerArm",
        )
        part(
            skin_mat,
            _segment(lo, ha, 0.045),
            f"{side}LowerArm",
            lo,
            ha,
            f"{side}UpperArm",
            f"{side}Hand",
        )
        part(
            skin_mat,
            _sphere(ha + 0.07 * hand_dir, 0.055, (0.8, 1.0, 0.55)),
            f"{side}Hand",
            ha,
            ha + 0.14 * hand_dir,
            f"{side}LowerArm",
            None,
        )
        ul, ll, ft, to = (pos[f"{side}{n}"] for n in ("UpperLeg", "LowerLeg", "Foot", "Toes"))
        part(
            trousers, _segment(ul, ll, 0.075), f"{side}UpperLeg", ul, ll, "Hips", f"{side}LowerLeg"
        )
        part(
            trousers,
            _segment(ll, ft, 0.06),
            f"{side}LowerLeg",
            ll,
            ft,
            f"{side}UpperLeg",
            f"{side}Foot",
        )
        part(
            shoes,
            _segment(ft + [0, -0.03, -0.04], to, 0.045, (1.0, 0.8)),
            f"{side}Foot",
            ft,
            to,
            f"{side}LowerLeg",
            f"{side}Toes",
        )
        part(
            shoes,
            _sphere(to + [0, 0.0, 0.03], 0.045, (1.0, 0.75, 1.2)),
            f"{side}Toes",
            to,
            to + [0, 0, 0.08],
            f"{side}Foot",
            None,
        )
    return joints, parts


def _weights(verts, a, b, bone, parent, child, index):
    """(V, 4) joints and weights: the bone, blended 50/50 into parent/child at its ends."""
    axis = b - a
    t = ((verts - a) @ axis) / max(float(axis @ axis), 1e-12)
    w_child = np.clip((t - 0.8) / 0.4, 0.0, 1.0) * 0.5 if child else np.zeros(len(verts))
    w_parent = np.clip((0.2 - t) / 0.4, 0.0, 1.0) * 0.5 if parent else np.zeros(len(verts))
    w_self = 1.0 - w_child - w_parent
    ids = np.stack(
        [
            np.full(len(verts), index[bone]),
            np.full(len(verts), index[child] if child else -1),
            np.full(len(verts), index[parent] if parent else -1),
            np.full(len(verts), -1),
        ],
        axis=1,
    )
    w = np.stack([w_self, w_child, w_parent, np.zeros(len(verts))], axis=1)
    return ids, w


def _zero_unused(ids: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Zero-weight slots point at joint 0, as the glTF validator recommends."""
    ids = ids.copy()
    ids[w <= 0] = 0
    return ids


def build_gltf():
    """The pygltflib document of the default avatar."""
    import pygltflib as g

    joints, parts = build_parts()
    names = [n for n, _, _ in joints]
    index = {n: i for i, n in enumerate(names)}
    world = {n: p for n, _, p in joints}
    materials = {
        "skin": (0.93, 0.76, 0.62, 1.0),
        "shirt": (0.22, 0.45, 0.78, 1.0),
        "trousers": (0.20, 0.22, 0.28, 1.0),
        "shoes": (0.35, 0.25, 0.18, 1.0),
        "eye_white": (0.96, 0.96, 0.94, 1.0),
        "features": (0.12, 0.09, 0.08, 1.0),
        "lips": (0.72, 0.36, 0.34, 1.0),
        "hair": (0.30, 0.20, 0.13, 1.0),
    }
    mat_names = list(materials)
    groups: dict[str, list] = {m: [] for m in mat_names}
    for material, mesh, bone, a, b, parent, child in parts:
        verts = np.asarray(mesh.vertices, dtype=float)
        ids, w = _weights(verts, a, b, bone, parent, child, index)
        groups[material].append(
            (verts, np.asarray(mesh.vertex_normals, dtype=float), np.asarray(mesh.faces), ids, w)
        )
    blob = bytearray()
    views, accessors = [], []

    def add(array: np.ndarray, comp: int, kind: str, target: int | None, minmax=False) -> int:
        while len(blob) % 4:
            blob.append(0)
        data = np.ascontiguousarray(array).tobytes()
        views.append(
            g.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data), target=target)
        )
        blob.extend(data)
        acc = g.Accessor(bufferView=len(views) - 1, componentType=comp, count=len(array), type=kind)
        if minmax:
            acc.min = [float(v) for v in array.min(axis=0)]
            acc.max = [float(v) for v in array.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    primitives = []
    for m_index, material in enumerate(mat_names):
        if not groups[material]:
            continue
        verts, norms, faces, ids, ws = [], [], [], [], []
        base = 0
        for v, n, f, i, w in groups[material]:
            verts.append(v)
            norms.append(n)
            faces.append(f + base)
            ids.append(i)
            ws.append(w)
            base += len(v)
        v = np.concatenate(verts).astype(np.float32)
        n = np.concatenate(norms)
        n = (n / np.linalg.norm(n, axis=1, keepdims=True)).astype(np.float32)
        w = np.concatenate(ws).astype(np.float32)
        w[:, 0] = 1.0 - w[:, 1:].sum(axis=1)  # exact float32 sums of 1
        j = _zero_unused(np.concatenate(ids), w).astype(np.uint8)
        f = np.concatenate(faces).astype(np.uint16 if base < 65536 else np.uint32).reshape(-1)
        attrs = g.Attributes(
            POSITION=add(v, g.FLOAT, g.VEC3, g.ARRAY_BUFFER, minmax=True),
            NORMAL=add(n, g.FLOAT, g.VEC3, g.ARRAY_BUFFER),
            JOINTS_0=add(j, g.UNSIGNED_BYTE, g.VEC4, g.ARRAY_BUFFER),
            WEIGHTS_0=add(w, g.FLOAT, g.VEC4, g.ARRAY_BUFFER),
        )
        idx = add(
            f,
            g.UNSIGNED_SHORT if f.dtype == np.uint16 else g.UNSIGNED_INT,
            g.SCALAR,
            g.ELEMENT_ARRAY_BUFFER,
        )
        primitives.append(g.Primitive(attributes=attrs, indices=idx, material=m_index))
    ibm = np.stack([np.eye(4) for _ in names]).astype(np.float32)
    for i, n in enumerate(names):
        ibm[i, :3, 3] = -world[n]
    ibm_acc = add(np.transpose(ibm, (0, 2, 1)).reshape(-1, 16), g.FLOAT, g.MAT4, None)
    nodes = []
    for name, parent, p in joints:
        local = p - (world[parent] if parent else 0.0)
        nodes.append(g.Node(name=name, translation=[float(x) for x in local], children=[]))
    for i, (_, parent, _) in enumerate(joints):
        if parent:
            nodes[index[parent]].children.append(i)
    for node in nodes:
        if not node.children:
            node.children = None
    body = len(nodes)
    nodes.append(g.Node(name="Body", mesh=0, skin=0))
    doc = g.GLTF2(
        asset=g.Asset(version="2.0", generator="StickAnimator default_avatar.py"),
        scene=0,
        scenes=[g.Scene(name="DefaultAvatar", nodes=[index["Hips"], body])],
        nodes=nodes,
        meshes=[g.Mesh(name="Body", primitives=primitives)],
        skins=[
            g.Skin(
                name="Humanoid",
                joints=list(range(len(names))),
                skeleton=index["Hips"],
                inverseBindMatrices=ibm_acc,
            )
        ],
        materials=[
            g.Material(
                name=name,
                pbrMetallicRoughness=g.PbrMetallicRoughness(
                    baseColorFactor=list(materials[name]), metallicFactor=0.0, roughnessFactor=0.8
                ),
            )
            for name in mat_names
        ],
        accessors=accessors,
        bufferViews=views,
        buffers=[g.Buffer(byteLength=len(blob))],
    )
    doc.set_binary_blob(bytes(blob))
    return doc


def write_default_avatar(path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = build_gltf()
    path.write_bytes(b"".join(doc.save_to_bytes()))
    return path


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = (
        Path(argv[0])
        if argv
        else Path(__file__).resolve().parents[2] / "resources" / "avatars" / "default.glb"
    )
    write_default_avatar(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
