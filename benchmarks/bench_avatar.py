"""Avatar speed figures: retargeting, skinning and loading, printed as the tables of
docs/performance-avatars.md.

    python -m benchmarks.bench_avatar [--frames 18000] [--loop-frames 300] [--write]

Retargeting is timed vectorised (Retargeter.solve on all frames at once) and, side by side
in the same run, as the same work done per frame and per joint in Python loops, the way the
original StickAnimator did it. Both produce the same rotations (checked). Never run as a test.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from stickanimator.core.mapping import detect_mapping
from stickanimator.core.retarget import _PART_OF_ROLE, Retargeter
from stickanimator.core.skeleton import Skeleton, SkinnedMesh
from stickanimator.core.skinning import skin
from stickanimator.io.avatar import AvatarError, default_avatar, load_avatar, load_humanoid

ASSETS = Path(
    os.environ.get(
        "STICKANIMATOR_ASSETS", Path(__file__).resolve().parents[2] / "shared" / "assets"
    )
)
ASSET_FILES = [
    "gltf/rigged_figure.glb",
    "gltf/kaykit_mannequin/manny_med_mod.gltf",
    "gltf/Fox.glb",
    "gltf/SimpleSkin.gltf",
    "md5/bob/Bob.md5mesh",
    "vrm/VRMC_materials_mtoon_UV_Animation_Test.vrm",
    "vrm/cryptovoxels.vrm",
    "gltf/orangejuice_male_base_mesh.glb",
    "gltf/gdquest_mannequiny.glb",
    "gltf/godot_platformer_robot.glb",
    "gltf/cesium_man_2017_unnamed.glb",
    "gltf/sketchfab_mixamo_male_basemesh.glb",
]


def _load_and_map(path: Path) -> None:
    """What opening an avatar costs: reading, bind pose, facing, and finding the limbs (a
    refusal is part of the cost for the non-humanoids)."""
    try:
        load_humanoid(path)
    except AvatarError:
        pass


def motion(frames: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(F, 5, 5, 3) lifted stick frames (canvas units) moving smoothly, and (F, 2) eyes."""
    t = np.arange(frames) / 30.0
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, (5, 4, 3))
    speed = rng.uniform(0.3, 1.5, (5, 4, 3))
    base = np.array(
        [[0, -1, 0], [1, -0.5, 0], [-1, -0.5, 0], [0.15, -1, 0], [-0.15, -1, 0]], dtype=float
    )  # each part's mean direction
    dirs = base[None, :, None, :] + 0.7 * np.sin(speed[None] * t[:, None, None, None] + phase[None])
    dirs /= np.linalg.norm(dirs, axis=3, keepdims=True)
    seg = np.array([25.0, 22.0, 22.0, 27.0, 27.0])[None, :, None, None]
    pts = np.concatenate([np.zeros((frames, 5, 1, 3)), np.cumsum(dirs * seg, axis=2)], axis=2)
    torso = pts[:, 0] + np.array([0.0, 100.0, 0.0])
    out = np.empty((frames, 5, 5, 3))
    out[:, 0] = torso
    out[:, 1] = pts[:, 1] + torso[:, 1:2]
    out[:, 2] = pts[:, 2] + torso[:, 1:2]
    out[:, 3] = pts[:, 3] + torso[:, 4:5]
    out[:, 4] = pts[:, 4] + torso[:, 4:5]
    eyes = np.column_stack([np.sin(t * 0.7), 0.5 * np.sin(t * 1.1)])
    return out, eyes


def rig_with_joints(target: int = 60) -> Skeleton:
    """The default avatar's skeleton grown to `target` joints with finger chains and twist
    leaves, as on a typical game rig (the mapping still finds the same limbs by name)."""
    sk = default_avatar().skeleton
    names, parents = list(sk.names), list(sk.parents)
    t, r, s = list(sk.rest_translations), list(sk.rest_rotations), list(sk.rest_scales)

    def add(name, parent, offset):
        names.append(name)
        parents.append(parent)
        t.append(np.asarray(offset, dtype=float))
        r.append(np.array([0.0, 0.0, 0.0, 1.0]))
        s.append(np.ones(3))
        return len(names) - 1

    for side, sx in (("Left", 1.0), ("Right", -1.0)):
        hand = names.index(f"{side}Hand")
        for f, finger in enumerate(("Thumb", "Index", "Middle", "Ring", "Little")):
            j = hand
            for k in range(3):
                if len(names) >= target - 4:
                    break
                j = add(
                    f"{side}{finger}{k + 1}",
                    j,
                    (sx * 0.03, -0.01, 0.02 * (f - 2)) if k == 0 else (sx * 0.025, -0.012, 0),
                )
        for limb in ("UpperArm", "LowerArm"):
            if len(names) < target:
                add(f"{side}{limb}Twist", names.index(f"{side}{limb}"), (sx * 0.1, -0.05, 0))
    while len(names) < target:
        add(f"Spare{len(names)}", names.index("Head"), (0, 0.05, 0))
    return Skeleton(names, np.array(parents), np.array(t), np.array(r), np.array(s))


def retarget_python_loop(rt: Retargeter, stick3d: np.ndarray, eyes: np.ndarray) -> np.ndarray:
    """The same solve as Retargeter.solve, done per frame and per joint in Python loops
    (local rotations (F, J, 4), for checking against the vectorised result)."""
    sk = rt.skeleton
    J = sk.n_joints
    out = np.empty((len(stick3d), J, 4))
    for f in range(len(stick3d)):
        world: list = [None] * J
        local = rt._rest_q.copy()
        for j in range(J):
            p = int(sk.parents[j])
            bone = rt._bone_at.get(j)
            if bone is not None:
                part, reverse = _PART_OF_ROLE[bone.role]
                pts = stick3d[f, part][::-1] if reverse else stick3d[f, part]
                cum = np.concatenate(
                    [[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
                )
                fr = rt.fractions[bone.role]
                a = np.array([np.interp(fr[bone.k] * cum[-1], cum, pts[:, c]) for c in range(3)])
                b = np.array(
                    [np.interp(fr[bone.k + 1] * cum[-1], cum, pts[:, c]) for c in range(3)]
                )
                v = (b - a) / np.linalg.norm(b - a)
                if p >= 0:
                    v = world[p].T @ v
                cross = np.cross(bone.rest_dir, v)
                q = np.append(cross, 1.0 + bone.rest_dir @ v)
                local[j] = (
                    Rotation.from_quat(q / np.linalg.norm(q)) * Rotation.from_quat(rt._rest_q[j])
                ).as_quat()
            if j == rt.head:
                known = {k: w[None] for k, w in enumerate(world) if w is not None}
                local[j] = rt._head_local(stick3d[f : f + 1], eyes[f : f + 1], known)[0]
            if rt._need_world[j]:
                rot = Rotation.from_quat(local[j]).as_matrix()
                world[j] = world[p] @ rot if p >= 0 else rot
        # forward kinematics, one 4x4 product per joint
        mats = np.empty((J, 4, 4))
        for j in range(J):
            m = np.eye(4)
            m[:3, :3] = Rotation.from_quat(local[j]).as_matrix() * sk.rest_scales[j]
            m[:3, 3] = sk.rest_translations[j]
            mats[j] = m if sk.parents[j] < 0 else mats[sk.parents[j]] @ m
        out[f] = local
    return out


def best_time(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_retarget(frames: int, loop_frames: int) -> list[tuple]:
    stick, eyes = motion(frames)
    rows = []
    default = default_avatar()
    rigs = [
        ("default avatar", default.skeleton, detect_mapping(default)),
        ("60-joint rig", None, None),
    ]
    big = rig_with_joints(60)
    rigs[1] = ("60-joint rig", big, detect_mapping(big))
    for label, skeleton, mapping in rigs:
        t0 = time.perf_counter()
        rt = Retargeter(skeleton, mapping)
        setup = time.perf_counter() - t0
        vec = best_time(lambda rt=rt: rt.solve(stick, eyes, root_motion=True))
        n = min(loop_frames, frames)
        loop = best_time(lambda rt=rt, n=n: retarget_python_loop(rt, stick[:n], eyes[:n]), repeat=1)
        # same work, same answer (up to the sign of each quaternion)
        ref = rt.solve(stick[:n], eyes[:n]).local_rotations
        got = retarget_python_loop(rt, stick[:n], eyes[:n])
        err = float(np.abs(np.abs(np.sum(ref * got, axis=2)) - 1).max())
        assert err < 1e-9, err
        fps_vec, fps_loop = frames / vec, n / loop
        rows.append(
            (label, skeleton.n_joints, frames, vec, fps_vec, n, fps_loop, fps_vec / fps_loop, setup)
        )
    return rows


def bench_single_frame() -> float:
    avatar = default_avatar()
    rt = Retargeter(avatar, detect_mapping(avatar))
    stick, eyes = motion(200)
    t0 = time.perf_counter()
    for f in range(200):
        rt.solve(stick[f], eyes[f : f + 1], reference_pelvis=stick[0, 0, 4], height_scale=0.01)
    return (time.perf_counter() - t0) / 200


def bench_skinning(vertices: int = 20000, influences: int = 4) -> tuple[float, float]:
    avatar = default_avatar()
    sk = avatar.skeleton
    rng = np.random.default_rng(0)
    joints = np.argsort(rng.random((vertices, sk.n_joints)), axis=1)[:, :influences]
    weights = rng.random((vertices, influences))
    weights /= weights.sum(axis=1, keepdims=True)
    normals = rng.normal(size=(vertices, 3))
    mesh = SkinnedMesh(
        positions=rng.normal(size=(vertices, 3)),
        normals=normals / np.linalg.norm(normals, axis=1, keepdims=True),
        indices=np.arange(vertices - vertices % 3).reshape(-1, 3),
        joints=joints,
        weights=weights,
        inverse_bind=np.linalg.inv(sk.rest_world_matrices()),
    )
    stick, eyes = motion(200)
    world = Retargeter(avatar, detect_mapping(avatar)).solve(stick, eyes).world_matrices
    skin(mesh, world[0])  # builds the cached weight matrix once
    times = []
    for f in range(len(world)):
        t0 = time.perf_counter()
        skin(mesh, world[f])
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), float(np.percentile(times, 95))


def _parse_only(path: Path) -> None:
    from stickanimator.io.gltf import load_document

    if path.suffix.lower() in (".gltf", ".glb", ".vrm"):
        load_document(path)


def bench_loading() -> list[tuple[str, float, float, float]]:
    """(file, first load, best of 5) seconds; imports are warmed up by one load first."""
    default_glb = Path(__file__).resolve().parents[1] / "resources" / "avatars" / "default.glb"
    load_avatar(default_glb)
    rows = []
    for rel in ["resources/avatars/default.glb"] + ASSET_FILES:
        path = default_glb if rel.startswith("resources/") else ASSETS / rel
        if not path.exists():
            continue
        t0 = time.perf_counter()
        _load_and_map(path)
        first = time.perf_counter() - t0
        rest = best_time(lambda path=path: _load_and_map(path), repeat=5)
        parse = best_time(lambda path=path: _parse_only(path), repeat=3)
        rows.append((rel, first, rest, parse))
    return rows


def report(frames: int, loop_frames: int) -> str:
    retarget_rows = bench_retarget(frames, loop_frames)
    single = bench_single_frame()
    skin_median, skin_p95 = bench_skinning()
    loading = bench_loading()
    lines = [
        f"Measured {time.strftime('%Y-%m-%d')} on {platform.machine()}, {os.cpu_count()} cores shared with other work, "
        f"Python {platform.python_version()}, numpy {np.__version__} (`python -m benchmarks.bench_avatar`).",
        "",
        "## Retargeting (lifted stick frames -> local rotations + world matrices, root motion and head look on)",
        "",
        "| rig | joints | frames | vectorised time | vectorised frames/s | loop frames timed | Python-loop frames/s | speed-up | per-avatar setup |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, joints, n, vec, fps_vec, n_loop, fps_loop, ratio, setup in retarget_rows:
        lines.append(
            f"| {label} | {joints} | {n:,} | {vec * 1000:.0f} ms | {fps_vec:,.0f} | {n_loop} | {fps_loop:,.0f} | {ratio:,.0f}x | {setup * 1000:.1f} ms |"
        )
    lines += [
        "",
        f"One frame at a time (the UI while dragging), default avatar: {single * 1000:.2f} ms per `solve` call.",
        "",
        "## Skinning (20,000 vertices, 4 influences each, default avatar skeleton)",
        "",
        f"median {skin_median * 1000:.2f} ms per frame, 95th percentile {skin_p95 * 1000:.2f} ms (200 posed frames).",
        "",
        "## Loading (`load_humanoid`: read, bind pose, facing, mapping; first call and best of 5)",
        "",
        "| file | first load | best of 5 | of which pygltflib's JSON decoding (`load_document`) | the rest (skeleton, meshes, bind pose, facing, mapping) |",
        "|---|---|---|---|---|",
    ]
    for rel, first, rest, parse in loading:
        lines.append(
            f"| {rel} | {first * 1000:.1f} ms | {rest * 1000:.1f} ms | {parse * 1000:.1f} ms | {max(rest - parse, 0) * 1000:.1f} ms |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=18000)
    ap.add_argument(
        "--loop-frames", type=int, default=300, help="frames for the Python-loop timing"
    )
    ap.add_argument(
        "--write", action="store_true", help="write docs/performance-avatars.md's figures section"
    )
    args = ap.parse_args()
    text = report(args.frames, args.loop_frames)
    print(text)
    if args.write:
        doc = Path(__file__).resolve().parents[1] / "docs" / "performance-avatars.md"
        head = (
            doc.read_text(encoding="utf-8").split("<!-- figures -->")[0]
            if doc.exists()
            else "# Avatar performance\n\n"
        )
        doc.write_text(head + "<!-- figures -->\n" + text, encoding="utf-8")


if __name__ == "__main__":
    main()
