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

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.facing import facing_over_keys, guess_facing, wrap_degrees  # noqa: E402
from stickanimator.io.bvh import BVHMotion, read_bvh  # noqa: E402
from tests.core.mocap import facing_truth, mocap_sticks, subject  # noqa: E402

TUNING_SUBJECTS = ("01", "02")
#: Mocap frames per traced frame (120 fps -> 30 fps) and traced frames between keys.
STEP, SPARSE = 4, 15
VIEWS = {"front": 0.0, "profile right": 90.0, "profile left": -90.0, "back": 180.0}


def traced_keys(
    motion: BVHMotion, view_yaw: float, every: int = SPARSE
) -> tuple[np.ndarray, np.ndarray]:
    """(K, 5, 5, 2) traced 2D keys and (K,) the performer's true yaw in degrees, for the clip
    turned `view_yaw` from facing the viewer on average: traced as `tests/core/mocap.py` (and
    the app's video tracing) traces, each limb moved to start at its torso joint, a key every
    `every` frames at 30 fps."""
    sticks, _ = mocap_sticks(motion, step=STEP, view_yaw=view_yaw)
    truth = facing_truth(motion, step=STEP, view_yaw=view_yaw)
    keys = np.arange(0, len(sticks), every)
    return sticks[keys, ..., :2], truth[keys]


def accuracy(motion: BVHMotion, view_yaw: float) -> tuple[float, float, int]:
    """Share of keys whose guess is right: alone, and with the keys either side; key count."""
    parts, truth = traced_keys(motion, view_yaw)
    yaw, confidence = guess_facing(parts)
    over = facing_over_keys(yaw, confidence)
    right = np.abs(wrap_degrees(yaw - truth)) <= 45.0
    right_over = np.abs(wrap_degrees(over - truth)) <= 45.0
    return float(right.mean()), float(right_over.mean()), len(parts)


def depth_by_view(path: Path, view_yaw: float, every: int = SPARSE) -> tuple[float, float]:
    """Mean depth error at the keys, as a fraction of the figure's height, of the app's lift
    (facing guessed, no flags set) and of answering flat, for the clip turned `view_yaw`
    from facing the viewer; one global mirror allowed, as in lifting_accuracy.py."""
    from benchmarks.lifting_accuracy import _err, _mirror, lifted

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
    totals: dict[str, dict[str, list[tuple[float, int]]]] = {"tuning": {}, "held out": {}}
    for clip in clips:
        group = _group(clip)
        motion = read_bvh(clip)
        cells = []
        n = 0
        for view, yaw in VIEWS.items():
            _, acc, n = accuracy(motion, yaw)
            totals[group].setdefault(view, []).append((acc, n))
            cells.append(f"{acc:.0%}")
        print(f"| {clip.stem} | {group} | {n} | " + " | ".join(cells) + " |")
    for group, by_view in totals.items():
        if by_view:
            keys = sum(n for _, n in by_view["front"])
            over_clips = " | ".join(f"**{np.mean([a for a, _ in by_view[v]]):.0%}**" for v in VIEWS)
            print(f"| mean over clips, {group} | | {keys} | {over_clips} |")
            over_keys = " | ".join(f"{sum(a * n for a, n in by_view[v]) / keys:.0%}" for v in VIEWS)
            print(f"| mean over keys, {group} | | {keys} | {over_keys} |")
    print()
    print("Depth error at the keys (% of height), app / flat, keys every 15 frames, no flags:")
    print()
    print("| clip | " + " | ".join(VIEWS) + " |")
    print("|---|" + "---|" * len(VIEWS))
    sums: dict[str, dict[str, list[tuple[float, float]]]] = {"tuning": {}, "held out": {}}
    for clip in clips:
        cells = []
        for view, yaw in VIEWS.items():
            app, flat = depth_by_view(clip, yaw)
            sums[_group(clip)].setdefault(view, []).append((app, flat))
            cells.append(f"{app:.1%} / {flat:.1%}")
        print(f"| {clip.stem} | " + " | ".join(cells) + " |")
    for group, by_view in sums.items():
        if by_view:
            means = " | ".join(
                f"**{np.mean([a for a, _ in by_view[v]]):.1%} / "
                f"{np.mean([f for _, f in by_view[v]]):.1%}**"
                for v in VIEWS
            )
            print(f"| mean, {group} | {means} |")


def _group(clip: Path) -> str:
    return "tuning" if subject(clip) in TUNING_SUBJECTS else "held out"


if __name__ == "__main__":
    main()
