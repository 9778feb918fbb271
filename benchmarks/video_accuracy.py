"""How well tracing recovers a pose from pictures with known truth: avatars (the default one
and two rigs from ../shared/assets) posed by CMU clips, drawn at 640x480 from the front and
from the side by the project's own offscreen renderer, traced by `io.pose_detect` +
`core.tracing`, and compared with the avatar's joints. Prints Markdown tables for
docs/video.md. Needs the video extra and a display:

    xvfb-run -a .venv-video/bin/python benchmarks/video_accuracy.py [--frames 24] [--cache DIR]

The split: the tracer's constants were chosen on the TUNING clips (CMU subjects 01, 02, 05,
the ones docs/lifting.md fits its prior on) drawn on the default avatar and Mannequiny. The
Mixamo base mesh is a HELD-OUT rig, and the clips of subjects 06, 07, 10 and 13 (held out in
docs/lifting.md too) are HELD-OUT clips, drawn on all three avatars. The goals are judged on the
held-out runs. `--cache DIR` keeps each run's truth and detected landmarks, of the frames and
of their mirror images (the slow part), so that scoring a change to core/tracing.py does not
render and detect again; `--reading` scores the two combined as the app does (the default),
or either alone. Beside the keys lifted with the traced flags, two bounds are printed: the same
lift given every segment's true sign ("every flag right": what flags alone can reach), and the
lift of only the keys the tracer chose (the frames between lifted with the signs carried over,
as the app lifts a traced clip); `--bones` adds the traced signs by bone.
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
    Landmarks,
    combine_mirrored,
    smooth,
    to_project_axes,
    trace_clip,
    unbias_limbs,
)
from tests.core.mocap import relative_depth, resample3d  # noqa: E402

ASSETS = ROOT.parent / "shared" / "assets"
AVATARS = {
    "default": None,
    "mannequiny": "gltf/gdquest_mannequiny.glb",
    "mixamo basemesh": "gltf/sketchfab_mixamo_male_basemesh.glb",
}
TUNING_CLIPS = ("01_01", "01_03", "cmu_02_05_punch_strike", "cmu_05_02_dance_pirouette")
HELD_OUT_CLIPS = (
    "cmu_06_14_basketball_dribble_shoot",
    "cmu_07_01_walk",
    "cmu_10_01_soccer_kick_daz",
    "cmu_13_26_direct_traffic_wave",
)
TUNING_AVATARS = ("default", "mannequiny")
VIEWS = {"front": 0.0, "side": 90.0}
#: the avatar view's default camera looks down by 8 degrees; `--pitch` changes it (a check of
#: robustness: the benchmark's figures are at the default)
DEFAULT_PITCH = 8.0
#: bones whose sign is scored the old way: turned out of the picture by more than this (sine)
SCORED_SINE = float(np.sin(np.radians(12.0)))
#: stick segments whose sign is scored as docs/lifting.md scores them: deeper than this
#: fraction of the height
SIGN_DEPTH = 0.02
LANDMARKS = sorted({i for ids in LIMB_LANDMARKS.values() for i in ids})
#: take the detector's forward bias out of the limbs, as the app does (`--no-unbias`: not)
UNBIAS = True


def group_of(clip: str, avatar: str) -> str:
    if clip in TUNING_CLIPS:
        return "tuning" if avatar in TUNING_AVATARS else "held-out rig"
    return "held-out clip"


# -- truth and landmarks (rendered and detected once; cached) -----------------------------------
def _landmarks(d, suffix: str = "") -> Landmarks:
    return Landmarks(
        d["image" + suffix],
        d["world" + suffix],
        d["visibility" + suffix],
        d["found" + suffix],
        tuple(d["size"]),
        30.0,
        d["image_depth" + suffix],
    )


def collect(
    clip: str,
    avatar_name: str,
    view: str,
    n_frames: int,
    cache: Path | None,
    avatars,
    pitch: float = DEFAULT_PITCH,
):
    """(truth dict: pixels, camera, height; [the frames' Landmarks, their mirror images'
    (un-mirrored)]; detection seconds per frame, both readings, or nan)."""
    path = None
    if cache is not None:
        tag = "" if pitch == DEFAULT_PITCH else f"_pitch{pitch:g}"
        path = cache / f"{clip}_{avatar_name.replace(' ', '_')}_{view}_{n_frames}{tag}.npz"
        if path.is_file():
            d = np.load(path)
            if "image_depth_m" in d:  # a cache of both readings, with the image depths
                truth = {k: d[k] for k in ("pixels", "camera", "height")}
                return truth, [_landmarks(d), _landmarks(d, "_m")], float("nan")
    from stickanimator.io import pose_detect
    from stickanimator.io.bvh import read_bvh
    from tests.io.rendered_figures import clip_sticks, render_clip

    motion = read_bvh(ASSETS / "bvh" / f"{clip}.bvh")
    # 30 fps (every 4th frame of the 120 fps clips) from a third of the way in
    start = motion.frame_count // 3
    frames = np.arange(start, start + 4 * n_frames, 4)
    frames = frames[frames < motion.frame_count]
    avatar, mapping = avatars(avatar_name)
    rendered = render_clip(
        avatar, mapping, clip_sticks(motion, frames), VIEWS[view], pitch_deg=pitch
    )
    t0 = time.perf_counter()
    readings = pose_detect.readings_of_frames(list(rendered.rgb), 30.0, mirror=True)
    per_frame = (time.perf_counter() - t0) / len(rendered.rgb)
    truth = {"pixels": rendered.pixels, "camera": rendered.camera, "height": rendered.height}
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {}
        for suffix, lm in zip(("", "_m"), readings, strict=True):
            arrays.update(
                {
                    "image" + suffix: lm.image,
                    "world" + suffix: lm.world,
                    "visibility" + suffix: lm.visibility,
                    "found" + suffix: lm.found,
                    "image_depth" + suffix: lm.image_depth,
                }
            )
        np.savez_compressed(path, **truth, **arrays, size=np.array(readings[0].size))
    return truth, readings, per_frame


#: how the two readings make the landmarks that are traced (`--reading`)
READINGS = {
    "combined": lambda r: combine_mirrored(*r),  # what the app does (io.pose_detect.MIRROR)
    "direct": lambda r: r[0],  # the frames alone (until this session)
    "mirrored": lambda r: r[1],  # the mirror images alone
}


# -- scoring -----------------------------------------------------------------------------------
def bones(points: np.ndarray) -> np.ndarray:
    """(F, 9, 2, 3): trunk (hips' midpoint -> shoulders' midpoint) and each limb's two bones."""
    sh = points[:, list(SHOULDERS)].mean(1)
    hp = points[:, list(HIPS)].mean(1)
    out = [np.stack([hp, sh], 1)]
    for a, b, c in LIMB_LANDMARKS.values():
        out += [points[:, [a, b]], points[:, [b, c]]]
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


def to_truth_units(points: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """`points` (F, 33, 3) scaled so that each frame's bones sum to the truth's length (the
    tracer knows the figure's shape, not its size in the avatar's units)."""
    t_len = np.linalg.norm(np.diff(bones(points), axis=2), axis=3).sum((1, 2))
    r_len = np.linalg.norm(np.diff(bones(truth), axis=2), axis=3).sum((1, 2))
    return points * (r_len / t_len)[:, None, None]


#: the stick part each of `bones`' nine bones belongs to
BONE_PART = np.array([0, 1, 1, 2, 2, 3, 3, 4, 4])


def sign_scores(est: np.ndarray, truth: np.ndarray, h: float, drawn: np.ndarray) -> dict:
    """Signs right: of the bones turned out of the picture by more than 12 degrees, and of the
    stick's segments deeper than 2 % of the height (as docs/lifting.md counts them); only in
    the parts the tracer drew (`drawn` (F, 5): a part not seen is not in the key)."""
    tb, rb = bones(est), bones(truth)
    t_dz = tb[:, :, 1, 2] - tb[:, :, 0, 2]
    r_dz = rb[:, :, 1, 2] - rb[:, :, 0, 2]
    r_len = np.linalg.norm(rb[:, :, 1] - rb[:, :, 0], axis=2)
    tilted = (np.abs(r_dz) > SCORED_SINE * r_len) & drawn[:, BONE_PART]
    ts, rs = np.diff(stick_of(est)[..., 2], axis=-1), np.diff(stick_of(truth)[..., 2], axis=-1)
    deep = (np.abs(rs) > SIGN_DEPTH * h) & drawn[..., None]
    # by bone (`--bones`): of the bones deeper than 2 % of the height
    deep_bone = (np.abs(r_dz) > SIGN_DEPTH * h) & drawn[:, BONE_PART]
    return {
        "signs_12deg": float((np.sign(t_dz) == np.sign(r_dz))[tilted].mean()),
        "signs_deep": float((np.sign(ts) == np.sign(rs))[deep].mean()),
        "n_12deg": int(tilted.sum()),
        "n_deep": int(deep.sum()),
        "bones_right": ((np.sign(t_dz) == np.sign(r_dz)) & deep_bone).sum(0),
        "bones_n": deep_bone.sum(0),
    }


def score(truth: dict, landmarks: Landmarks) -> dict[str, float]:
    found = landmarks.found.astype(bool)
    h = float(truth["height"])
    camera = truth["camera"][found]
    px_err = np.linalg.norm(
        landmarks.image[found][:, LANDMARKS] - truth["pixels"][found][:, LANDMARKS], axis=2
    )
    trace = trace_clip(landmarks, unbias=UNBIAS)
    # the 3D the keys' flags come from: the world landmarks, smoothed and unbiased as
    # trace_clip does
    world = smooth(landmarks)
    world = unbias_limbs(world) if UNBIAS else world
    est = to_truth_units(to_project_axes(world.world)[found], camera)
    truth_stick = stick_of(camera)
    tz = relative_depth(truth_stick)
    drawn = np.zeros((int(found.sum()), 5), bool)
    flags = np.zeros((int(found.sum()), 5, 4), np.int8)
    keys = [k for k, f in zip(trace.frames, found, strict=True) if f]
    for i, key in enumerate(keys):
        if key is not None and key.pose is not None:
            flags[i], drawn[i] = key.pose.depth, key.pose.drawn
    true_seg = np.diff(truth_stick[..., 2], axis=-1)
    deep = (np.abs(true_seg) > SIGN_DEPTH * h) & drawn[..., None]
    set_flags = deep & (flags != 0)
    out = {
        "found": float(found.mean()),
        "px": float(px_err.mean()),
        "px_p95": float(np.percentile(px_err, 95)),
        "flags_right": float((flags == np.sign(true_seg))[set_flags].mean()),
        # a run without deep segments (the hops from the side) has no share to count
        "flags_set": float(set_flags.sum() / deep.sum()) if deep.any() else float("nan"),
        "n": int(found.sum()),
    }
    z = relative_depth(stick_of(est))
    z[~drawn] = np.nan
    out["depth_traced"] = float(np.nanmean(np.abs(z - tz)) / h)
    out.update({f"{k}_traced": v for k, v in sign_scores(est, camera, h, drawn).items()})
    # the drawing-based lift of the true figure drawn flat (every frame a key): with automatic
    # signs, and given the traced keys' flags (what a traced key becomes in the app)
    flat2d = truth_stick[..., :2]
    frames = np.arange(len(flat2d))
    auto = relative_depth(lift(flat2d, frames, frames, np.zeros_like(flags)))
    with_flags = lift(flat2d, frames, frames, flags)
    lifted_seg = np.diff(with_flags[..., 2], axis=-1)
    # every depth figure over the same points: the parts the tracer drew
    out["flat"] = float(np.abs(tz[drawn]).mean() / h)
    out["lift_auto"] = float(np.abs(auto - tz)[drawn].mean() / h)
    out["lift_traced_flags"] = float(np.abs(relative_depth(with_flags) - tz)[drawn].mean() / h)
    # the bound on what flags can do: the same lift given every segment's true sign (a segment
    # lying exactly in the picture keeps "infer")
    true_flags = np.sign(true_seg).astype(np.int8)
    with_true = relative_depth(lift(flat2d, frames, frames, true_flags))
    out["lift_true_flags"] = float(np.abs(with_true - tz)[drawn].mean() / h)
    # the keys the tracer chose (not every frame): their flags, the lengths solved from them,
    # the frames between lifted from the true figure's drawing with the signs carried over
    found_at = np.cumsum(found) - 1  # a frame's row among the found ones
    chosen = np.array(sorted(found_at[f] for f in trace.keys if found[f]), dtype=int)
    with_keys = lift(flat2d, frames, chosen, flags[chosen])
    out["lift_chosen_keys"] = float(np.abs(relative_depth(with_keys) - tz)[drawn].mean() / h)
    out["drawn"] = float(drawn.mean())
    out["signs_deep_lifted"] = float((np.sign(lifted_seg) == np.sign(true_seg))[deep].mean())
    out["n_deep_lifted"] = int(deep.sum())
    return out


COLUMNS = (
    ("2D px (p95)", lambda r: f"{r['px']:.1f} ({r['px_p95']:.1f})"),
    ("parts drawn", lambda r: f"{r['drawn']:.0%}"),
    ("signs, segments >2 %", lambda r: f"{r['signs_deep_traced']:.0%}"),
    ("signs, bones >12°", lambda r: f"{r['signs_12deg_traced']:.0%}"),
    ("key flags right (share set)", lambda r: f"{r['flags_right']:.0%} ({r['flags_set']:.0%})"),
    ("keys lifted: signs >2 %", lambda r: f"{r['signs_deep_lifted']:.0%}"),
    ("depth: flat", lambda r: f"{r['flat']:.1%}"),
    ("drawing lift", lambda r: f"{r['lift_auto']:.1%}"),
    ("keys lifted (traced flags)", lambda r: f"{r['lift_traced_flags']:.1%}"),
    ("traced 3D", lambda r: f"{r['depth_traced']:.1%}"),
    ("traced 3D / drawing lift", lambda r: f"{r['depth_traced'] / r['lift_auto']:.2f}"),
    ("keys lifted / drawing lift", lambda r: f"{r['lift_traced_flags'] / r['lift_auto']:.2f}"),
    ("every flag right / drawing lift", lambda r: f"{r['lift_true_flags'] / r['lift_auto']:.2f}"),
    (
        "chosen keys lifted / drawing lift",
        lambda r: f"{r['lift_chosen_keys'] / r['lift_auto']:.2f}",
    ),
)


def weighted(rows: list[dict], key: str, weight: str | None) -> float:
    vals = np.array([r[key] for r in rows])
    w = np.array([r[weight] for r in rows], float) if weight else np.ones(len(rows))
    ok = np.isfinite(vals)
    return float((vals[ok] * w[ok]).sum() / w[ok].sum())


def summary(rows: list[dict]) -> dict[str, float]:
    """Means over runs; signs pooled over the scored bones/segments of all runs."""
    out = {
        k: weighted(rows, k, None) for k in rows[0] if not k.startswith(("n_", "signs", "bones"))
    }
    for key in ("deep_traced", "12deg_traced", "deep_lifted"):
        out[f"signs_{key}"] = weighted(rows, f"signs_{key}", f"n_{key}")
    return out


BONE_NAMES = (
    "trunk",
    "left upper arm",
    "left forearm",
    "right upper arm",
    "right forearm",
    "left thigh",
    "left shin",
    "right thigh",
    "right shin",
)


def print_bones(groups: list[tuple[str, str, list[dict]]]) -> None:
    """Signs right by bone (the traced 3D's, of the bones deeper than 2 % of the height in
    the parts drawn), pooled over each group's runs, with the count scored."""
    print("| runs | view | " + " | ".join(BONE_NAMES) + " |")
    print("|---|---|" + "---|" * len(BONE_NAMES))
    for group, view, sel in groups:
        right = np.sum([r["bones_right_traced"] for r in sel], axis=0)
        n = np.sum([r["bones_n_traced"] for r in sel], axis=0)
        cells = " | ".join(
            f"{a / b:.0%} ({b})" if b else "– (0)" for a, b in zip(right, n, strict=True)
        )
        print(f"| {group} ({len(sel)}) | {view} | {cells} |")


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--assets", default=str(ASSETS))
    p.add_argument("--frames", type=int, default=24, help="frames per clip (30 fps)")
    p.add_argument("--clips", nargs="*", default=[*TUNING_CLIPS, *HELD_OUT_CLIPS])
    p.add_argument("--avatars", nargs="*", default=list(AVATARS))
    p.add_argument("--cache", type=Path, default=None)
    p.add_argument("--reading", choices=list(READINGS), default="combined")
    p.add_argument(
        "--no-unbias", action="store_true", help="keep the limbs' forward bias (until session 4)"
    )
    p.add_argument(
        "--yaws",
        nargs="*",
        type=float,
        default=None,
        help="camera turns to draw from (default 0 and 90: front and side; others are named yawN)",
    )
    p.add_argument("--pitch", type=float, default=DEFAULT_PITCH, help="camera pitch, degrees down")
    p.add_argument("--bones", action="store_true", help="also print the traced signs right by bone")
    args = p.parse_args()
    global UNBIAS
    UNBIAS = not args.no_unbias
    if args.yaws is not None:
        names = {0.0: "front", 90.0: "side"}
        VIEWS.clear()
        VIEWS.update({names.get(y, f"yaw{y:g}"): y for y in args.yaws})
    assets = Path(args.assets)
    loaded: dict = {}

    def avatars(name: str):
        if name not in loaded:
            from stickanimator.io.avatar import default_avatar, load_avatar, load_humanoid

            rig = AVATARS[name]
            loaded[name] = load_humanoid(
                default_avatar() if rig is None else load_avatar(assets / rig)
            )
        return loaded[name]

    rows, detect = [], []
    for clip in args.clips:
        for name in args.avatars:
            for view in VIEWS:
                truth, readings, per_frame = collect(
                    clip, name, view, args.frames, args.cache, avatars, args.pitch
                )
                detect.append(per_frame)
                r = score(truth, READINGS[args.reading](readings))
                rows.append((clip, name, view, r))
                print(
                    f"{clip} {name} {view}: "
                    + ", ".join(f"{k} {v:.3g}" for k, v in r.items() if np.ndim(v) == 0),
                    file=sys.stderr,
                )
    print("| clip | avatar | view | " + " | ".join(c for c, _ in COLUMNS) + " |")
    print("|---|---|---|" + "---|" * len(COLUMNS))
    for clip, name, view, r in rows:
        cells = " | ".join(f(r) for _, f in COLUMNS)
        print(f"| {clip.replace('cmu_', '')} | {name} | {view} | {cells} |")
    print()
    print("| runs | view | " + " | ".join(c for c, _ in COLUMNS) + " |")
    print("|---|---|" + "---|" * len(COLUMNS))
    groups = []
    for group in ("tuning", "held-out rig", "held-out clip", "all held out"):
        for view in VIEWS:
            sel = [
                r
                for c, n, v, r in rows
                if v == view
                and (
                    group_of(c, n) == group
                    or (group == "all held out" and group_of(c, n) != "tuning")
                )
            ]
            if sel:
                cells = " | ".join(f(summary(sel)) for _, f in COLUMNS)
                print(f"| {group} ({len(sel)}) | {view} | {cells} |")
                groups.append((group, view, sel))
    if args.bones:
        print()
        print_bones(groups)
    if np.isfinite(detect).any():
        print(f"\ndetection, both readings: {1 / np.nanmean(detect):.1f} frames/s at 640x480")


if __name__ == "__main__":
    main()
