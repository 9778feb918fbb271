"""How often the facing guess is right on real motion: each CMU clip in ../shared/assets/bvh is
turned so that the performer faces the viewer, the screen's right, its left, or away (by the
clip's median facing), projected orthographically and traced as a person draws (torso head →
shoulders' midpoint → hips' midpoint, limbs shoulder–elbow–wrist and hip–knee–ankle, 5
points), with a key every 15 frames at 30 fps. A key's guess is right when it is within 45° of
the performer's true facing at that frame (from the hip line). Prints a Markdown table for
docs/lifting.md.

The limbs carry their true names (as imported or traced poses do); drawn strokes are named
by screen side, which is why a drawing seen from behind is marked by the user.

    python benchmarks/facing_accuracy.py [--assets ../shared/assets] [--tune]

Clips of subjects 01 and 02 are the tuning set (the thresholds in core/facing.py were chosen on
them); the others are held out and reported separately.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.facing import facing_over_keys, guess_facing, wrap_degrees  # noqa: E402
from stickanimator.io.bvh import BVHMotion, read_bvh  # noqa: E402
from tests.core.mocap import mocap_sticks, resample3d  # noqa: E402

TUNING_SUBJECTS = ("01", "02")
VIEWS = {"front": 0.0, "profile right": 90.0, "profile left": -90.0, "back": 180.0}

#: Joint names per naming style: head, left/right shoulder (upper arm), elbow, wrist, hip,
#: knee, ankle.
STYLES = {
    "MB": {
        "head": "Head",
        "arm": ("{s}Arm", "{s}ForeArm", "{s}Hand"),
        "leg": ("{s}UpLeg", "{s}Leg", "{s}Foot"),
        "sides": ("Left", "Right"),
    },
    "DAZ": {
        "head": "head",
        "arm": ("{s}Shldr", "{s}ForeArm", "{s}Hand"),
        "leg": ("{s}Thigh", "{s}Shin", "{s}Foot"),
        "sides": ("l", "r"),
    },
}


def _style(motion: BVHMotion) -> dict:
    return STYLES["MB"] if "LeftArm" in motion.names else STYLES["DAZ"]


def traced_keys(
    motion: BVHMotion, view_yaw: float, every: int = 15
) -> tuple[np.ndarray, np.ndarray]:
    """(K, 5, 5, 2) traced 2D keys and (K,) the performer's true yaw in degrees, for the clip
    turned so that its median facing is `view_yaw`, a key every `every` frames at 30 fps."""
    step = max(1, round(every / (30.0 * motion.frame_time)))
    frames = np.arange(0, motion.frame_count, step)
    w = motion.world_positions(frames)
    st = _style(motion)
    idx = motion.index
    left, right = st["sides"]
    j = {
        f"{side}_{kind}": [idx(n.format(s=s)) for n in st[kind]]
        for side, s in (("left", left), ("right", right))
        for kind in ("arm", "leg")
    }
    hip_l, hip_r = w[:, j["left_leg"][0]], w[:, j["right_leg"][0]]
    across = hip_l - hip_r
    yaw = np.degrees(np.arctan2(-across[:, 2], across[:, 0]))  # facing = across × up
    turn = view_yaw - float(np.degrees(np.angle(np.exp(1j * np.radians(yaw)).mean())))
    rot = Rotation.from_euler("y", turn, degrees=True).as_matrix()
    w = w @ rot.T
    shoulders = 0.5 * (w[:, j["left_arm"][0]] + w[:, j["right_arm"][0]])
    hips = 0.5 * (hip_l + hip_r) @ rot.T
    torso = np.stack([w[:, idx(st["head"])], shoulders, 0.5 * (shoulders + hips), hips], 1)
    parts = [resample3d(torso, fixed_first=1)]
    for name in ("left_arm", "right_arm", "left_leg", "right_leg"):
        parts.append(resample3d(w[:, j[name]]))
    sticks = np.stack(parts, axis=1)
    return sticks[..., :2], wrap_degrees(yaw + turn)


def accuracy(motion: BVHMotion, view_yaw: float) -> tuple[float, float, int]:
    """Share of keys whose guess is right: alone, and with the keys either side; key count."""
    parts, truth = traced_keys(motion, view_yaw)
    yaw, confidence = guess_facing(parts)
    over = facing_over_keys(yaw, confidence)
    right = np.abs(wrap_degrees(yaw - truth)) <= 45.0
    right_over = np.abs(wrap_degrees(over - truth)) <= 45.0
    return float(right.mean()), float(right_over.mean()), len(parts)


def depth_by_view(path: Path, view_yaw: float, every: int = 15) -> tuple[float, float]:
    """Mean depth error at the keys, as a fraction of the figure's height, of the app's lift
    (facing guessed, no flags set) and of answering flat, for the clip turned `view_yaw`
    from facing the viewer; one global mirror allowed, as in lifting_accuracy.py."""
    from benchmarks.lifting_accuracy import STEP, _err, _mirror, lifted

    truth, height = mocap_sticks(read_bvh(path), step=STEP, view_yaw=view_yaw)
    keys = np.arange(0, len(truth), every)
    tz = truth[..., 2]
    app, _ = lifted(truth, keys, height, np.zeros((len(keys), 5, 4), np.int8))
    app *= _mirror(app, tz, keys)
    return _err(app[keys], tz[keys], height), _err(0.0, tz[keys], height)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--assets", default=str(ROOT.parent / "shared" / "assets"))
    args = p.parse_args()
    clips = sorted((Path(args.assets) / "bvh").glob("*.bvh"))
    if not clips:
        sys.exit(f"no BVH clips in {args.assets}/bvh")
    print("| clip | set | keys | " + " | ".join(VIEWS) + " |")
    print("|---|---|---|" + "---|" * len(VIEWS))
    totals: dict[str, dict[str, list[float]]] = {"tuning": {}, "held out": {}}
    for clip in clips:
        subject = clip.stem.split("_")[1] if clip.stem.startswith("cmu_") else clip.stem[:2]
        group = "tuning" if subject in TUNING_SUBJECTS else "held out"
        motion = read_bvh(clip)
        cells = []
        n = 0
        for view, yaw in VIEWS.items():
            _, acc, n = accuracy(motion, yaw)
            totals[group].setdefault(view, []).append(acc)
            cells.append(f"{acc:.0%}")
        print(f"| {clip.stem} | {group} | {n} | " + " | ".join(cells) + " |")
    for group, by_view in totals.items():
        if by_view:
            means = " | ".join(f"**{np.mean(by_view[v]):.0%}**" for v in VIEWS)
            print(f"| mean, {group} | | | {means} |")
    print()
    print("Depth error at the keys (% of height), app / flat, keys every 15 frames, no flags:")
    print()
    print("| clip | " + " | ".join(VIEWS) + " |")
    print("|---|" + "---|" * len(VIEWS))
    sums: dict[str, list[tuple[float, float]]] = {v: [] for v in VIEWS}
    for clip in clips:
        cells = []
        for view, yaw in VIEWS.items():
            app, flat = depth_by_view(clip, yaw)
            sums[view].append((app, flat))
            cells.append(f"{app:.1%} / {flat:.1%}")
        print(f"| {clip.stem} | " + " | ".join(cells) + " |")
    means = " | ".join(
        f"**{np.mean([a for a, _ in sums[v]]):.1%} / {np.mean([f for _, f in sums[v]]):.1%}**"
        for v in VIEWS
    )
    print(f"| mean | {means} |")


if __name__ == "__main__":
    main()
