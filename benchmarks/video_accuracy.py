"""How well tracing recovers a pose from pictures with known truth: avatars (the default one
and two rigs from ../shared/assets) posed by CMU clips, drawn at 640x480 from the front and
from the side by the project's own offscreen renderer, traced by `io.pose_detect` +
`core.tracing`, and compared with the avatar's joints. Prints Markdown tables for
docs/video.md. Needs the video extra and a display:

    xvfb-run -a .venv-video/bin/python benchmarks/video_accuracy.py [--frames 24]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.lift import lift  # noqa: E402
from stickanimator.core.tracing import (  # noqa: E402
    HIPS,
    LIMB_LANDMARKS,
    SHOULDERS,
    to_project_axes,
    trace_clip,
)
from stickanimator.io import pose_detect  # noqa: E402
from stickanimator.io.avatar import default_avatar, load_humanoid  # noqa: E402
from stickanimator.io.bvh import read_bvh  # noqa: E402
from tests.core.mocap import relative_depth, resample3d  # noqa: E402
from tests.io.rendered_figures import clip_sticks, render_clip  # noqa: E402

ASSETS = ROOT.parent / "shared" / "assets"
RIGS = ("gltf/gdquest_mannequiny.glb", "gltf/sketchfab_mixamo_male_basemesh.glb")
CLIPS = ("01_01", "01_03", "cmu_02_05_punch_strike", "cmu_05_02_dance_pirouette")
VIEWS = {"front": 0.0, "side": 90.0}
#: bones whose sign is scored: turned out of the picture by more than this (sine)
SCORED_SINE = float(np.sin(np.radians(12.0)))
LANDMARKS = sorted({i for ids in LIMB_LANDMARKS.values() for i in ids})


def bones(points: np.ndarray) -> np.ndarray:
    """(F, 9, 2, 3): trunk (hips' midpoint -> shoulders' midpoint) and each limb's two bones."""
    sh = points[:, list(SHOULDERS)].mean(1)
    hp = points[:, list(HIPS)].mean(1)
    out = [np.stack([hp, sh], 1)]
    for a, b, c in LIMB_LANDMARKS.values():
        out += [points[:, [a, b]], points[:, [b, c]]]
    return np.stack(out, 1)


def relative_points(points: np.ndarray) -> np.ndarray:
    """(F, 9, 3): as docs/lifting.md measures: the shoulders' midpoint from the hips'
    midpoint, each elbow/wrist from its shoulder, each knee/ankle from its hip."""
    sh = points[:, list(SHOULDERS)].mean(1)
    hp = points[:, list(HIPS)].mean(1)
    out = [sh - hp]
    for a, b, c in LIMB_LANDMARKS.values():
        out += [points[:, b] - points[:, a], points[:, c] - points[:, a]]
    return np.stack(out, 1)


def stick_of(points: np.ndarray) -> np.ndarray:
    """(F, 5, 5, 3) the stick figure drawn over landmarks (F, 33, 3) as core.tracing draws it:
    torso neck -> shoulders' midpoint (point 1) -> hips' midpoint, limbs root-elbow/knee-tip
    moved onto their torso joint. The neck is a quarter trunk above the shoulders."""
    sh = points[:, list(SHOULDERS)].mean(1)
    hp = points[:, list(HIPS)].mean(1)
    neck = sh + 0.25 * (sh - hp)
    parts = [resample3d(np.stack([neck, sh, hp], 1), fixed_first=1)]
    for name, ids in LIMB_LANDMARKS.items():
        root = sh if "arm" in name else hp
        limb = resample3d(points[:, list(ids)])
        parts.append(limb + (root - points[:, ids[0]])[:, None])
    return np.stack(parts, 1)


def lift_errors(rendered, landmarks, trace) -> dict[str, float]:
    """Depth errors on the stick's points, as docs/lifting.md measures them (torso from the
    pelvis, limbs from their root, over the avatar's height): the drawing-based lift of the
    true figure drawn flat (every frame a key, automatic signs), the same lift given the
    traced keys' depth flags, and the world landmarks' own depth."""
    found = landmarks.found
    truth = stick_of(rendered.camera[found])
    tz = relative_depth(truth)
    frames = np.arange(len(truth))
    flat2d = truth[..., :2]
    auto = relative_depth(lift(flat2d, frames, frames, np.zeros((len(frames), 5, 4), np.int8)))
    keys = [k for k, f in zip(trace.frames, found, strict=True) if f]
    flags = np.zeros((len(frames), 5, 4), np.int8)
    drawn = np.zeros((len(frames), 5), bool)  # parts the tracer drew (others: not seen)
    for i, key in enumerate(keys):
        if key is not None and key.pose is not None:
            flags[i], drawn[i] = key.pose.depth, key.pose.drawn
    traced_flags = relative_depth(lift(flat2d, frames, frames, flags))
    world = stick_of(to_project_axes(landmarks.world[found]))
    t_len = np.linalg.norm(np.diff(world, axis=2), axis=3).sum((1, 2))
    r_len = np.linalg.norm(np.diff(truth, axis=2), axis=3).sum((1, 2))
    wz = relative_depth(world) * (r_len / t_len)[:, None, None]
    wz[~drawn] = np.nan
    h = rendered.height
    ok = np.isfinite(tz)
    return {
        "lift_flat": float(np.abs(tz[ok]).mean() / h),
        "lift_auto": float(np.abs(auto - tz)[ok].mean() / h),
        "lift_traced_flags": float(np.abs(traced_flags - tz)[ok].mean() / h),
        "world_depth": float(np.nanmean(np.abs(wz - tz)[ok]) / h),
        "drawn": float(drawn.mean()),
    }


def score(rendered, landmarks) -> dict[str, float]:
    found = landmarks.found
    truth_px = rendered.pixels[found][:, LANDMARKS]
    px_err = np.linalg.norm(landmarks.image[found][:, LANDMARKS] - truth_px, axis=2)
    traced = to_project_axes(landmarks.world[found])
    truth = rendered.camera[found]
    tb, rb = bones(traced), bones(truth)
    t_len = np.linalg.norm(tb[:, :, 1] - tb[:, :, 0], axis=2)
    r_len = np.linalg.norm(rb[:, :, 1] - rb[:, :, 0], axis=2)
    scale = r_len.sum(1, keepdims=True) / t_len.sum(1, keepdims=True)  # lengths only
    t_dz = (tb[:, :, 1, 2] - tb[:, :, 0, 2]) * scale
    r_dz = rb[:, :, 1, 2] - rb[:, :, 0, 2]
    scored = np.abs(r_dz) > SCORED_SINE * r_len
    signs = float((np.sign(t_dz) == np.sign(r_dz))[scored].mean()) if scored.any() else np.nan
    rel_t = relative_points(traced)[..., 2] * scale
    rel_r = relative_points(truth)[..., 2]
    h = rendered.height
    trace = trace_clip(landmarks)
    flags_right = flags_all = 0
    for i, f in enumerate(np.nonzero(found)[0]):
        key = trace.frames[f]
        if key is None or key.pose is None:
            continue
        for p, (a, b, c) in enumerate(LIMB_LANDMARKS.values(), start=1):
            true = np.sign(rendered.camera[f, [b, c], 2] - rendered.camera[f, [a, b], 2])
            flags = key.pose.depth[p][
                [0, 3]
            ]  # first segment lies on the upper bone, last on the lower
            ok = (flags != 0) & scored[i, [2 * p - 1, 2 * p]]
            flags_right += int((flags[ok] == true[ok]).sum())
            flags_all += int(ok.sum())
    lifted = lift_errors(rendered, landmarks, trace)
    return {
        **lifted,
        "found": float(found.mean()),
        "px": float(px_err.mean()),
        "px_p95": float(np.percentile(px_err, 95)),
        "signs": signs,
        "flags": flags_right / flags_all if flags_all else np.nan,
        "depth": float(np.abs(rel_t - rel_r).mean() / h),
        "flat": float(np.abs(rel_r).mean() / h),
        "n": int(found.sum()),
    }


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--assets", default=str(ASSETS))
    p.add_argument("--frames", type=int, default=24, help="frames per clip (30 fps)")
    p.add_argument("--clips", nargs="*", default=list(CLIPS))
    args = p.parse_args()
    assets = Path(args.assets)
    avatars = [("default", *load_humanoid(default_avatar()))]
    for rig in RIGS:
        avatars.append((Path(rig).stem, *load_humanoid(assets / rig)))
    rows, detect_time, detect_frames = [], 0.0, 0
    for clip in args.clips:
        motion = read_bvh(assets / "bvh" / f"{clip}.bvh")
        # 30 fps (every 4th frame of the 120 fps clips) from a third of the way in
        start = motion.frame_count // 3
        frames = np.arange(start, start + 4 * args.frames, 4)
        frames = frames[frames < motion.frame_count]
        sticks = clip_sticks(motion, frames)
        for name, avatar, mapping in avatars:
            for view, yaw in VIEWS.items():
                rendered = render_clip(avatar, mapping, sticks, yaw)
                t0 = time.perf_counter()
                landmarks = pose_detect.landmarks_of_frames(list(rendered.rgb), 30.0)
                detect_time += time.perf_counter() - t0
                detect_frames += len(rendered.rgb)
                rows.append((clip, name, view, score(rendered, landmarks)))
                r = rows[-1][3]
                print(f"{clip} {name} {view}: {r}", file=sys.stderr)
    print(
        "| clip | avatar | view | 2D error px (p95) | bone signs | key flags | depth: flat | "
        "drawing lift, automatic signs | drawing lift, traced flags | traced 3D |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for clip, name, view, r in rows:
        print(
            f"| {clip} | {name} | {view} | {r['px']:.1f} ({r['px_p95']:.1f}) | "
            f"{r['signs']:.0%} | {r['flags']:.0%} | {r['lift_flat']:.1%} | {r['lift_auto']:.1%} | "
            f"{r['lift_traced_flags']:.1%} | {r['world_depth']:.1%} |"
        )
    print()
    for view in VIEWS:
        sel = [r for _c, _n, v, r in rows if v == view]
        lifted = [r for r in sel if "lift_auto" in r]
        print(
            f"{view} ({len(lifted)} runs): flat {np.mean([r['lift_flat'] for r in lifted]):.1%}, "
            f"lift auto {np.mean([r['lift_auto'] for r in lifted]):.1%}, lift traced flags "
            f"{np.mean([r['lift_traced_flags'] for r in lifted]):.1%}, traced 3D "
            f"{np.mean([r['world_depth'] for r in lifted]):.1%}"
        )
        print(
            f"{view}: 2D {np.mean([r['px'] for r in sel]):.1f} px, signs "
            f"{np.nanmean([r['signs'] for r in sel]):.0%}, flags {np.nanmean([r['flags'] for r in sel]):.0%}, "
            f"depth {np.mean([r['depth'] for r in sel]):.1%} (flat {np.mean([r['flat'] for r in sel]):.1%})"
        )
    for clip in args.clips:
        sel = [r for c, _n, v, r in rows if c == clip and v == "front"]
        print(f"{clip} front: depth {np.mean([r['depth'] for r in sel]):.1%}")
    print(
        f"\ndetection: {detect_frames / detect_time:.1f} frames/s at 640x480 ({detect_frames} frames)"
    )


if __name__ == "__main__":
    main()
