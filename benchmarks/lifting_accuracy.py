"""How well lifting recovers depth from real motion: CMU mocap clips projected onto the screen
(front view), lifted, and compared with the true depth. Prints a Markdown table for
docs/lifting.md.

    python benchmarks/lifting_accuracy.py [--assets ../shared/assets]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.lift import lift, segment_directions  # noqa: E402
from stickanimator.io.bvh import read_bvh  # noqa: E402
from tests.core.mocap import mocap_sticks, relative_depth  # noqa: E402


def depth_errors(truth: np.ndarray, height: float, key_step: int = 1) -> dict[str, float]:
    """Mean |z error| / height over all points and frames, for: flat (z = 0), automatic
    signs, and signs set by the user where the guess is wrong (the true signs at the keys)."""
    frames = np.arange(len(truth))
    keys = frames[::key_step]
    parts = truth[..., :2]
    tz = truth[..., 2]
    auto = relative_depth(lift(parts, frames, keys, np.zeros((len(keys), 5, 4), np.int8)))
    user = relative_depth(lift(parts, frames, keys, segment_directions(truth[keys])))
    unsigned = np.abs(np.abs(np.diff(user, axis=-1)) - np.abs(np.diff(tz, axis=-1))).sum(-1)
    return {
        "flat": float(np.abs(tz).mean() / height),
        "auto": float(np.abs(auto - tz).mean() / height),
        "user": float(np.abs(user - tz).mean() / height),
        "flat_p95": float(np.percentile(np.abs(tz), 95) / height),
        "user_p95": float(np.percentile(np.abs(user - tz), 95) / height),
        "unsigned": float(unsigned.mean() / height / 4),
        "flat_unsigned": float(np.abs(np.diff(tz, axis=-1)).sum(-1).mean() / height / 4),
    }


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--assets", default=str(ROOT.parent / "shared" / "assets"))
    args = p.parse_args()
    print(
        "| clip | frames | flat (z = 0) | automatic signs | automatic, keys every 8th frame | user-set signs | p95 flat | p95 user-set | per-segment |dz| error (flat) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for clip in ("01_01", "01_03"):
        motion = read_bvh(Path(args.assets) / "bvh" / f"{clip}.bvh")
        truth, height = mocap_sticks(motion, step=4)
        e = depth_errors(truth, height)
        sparse = depth_errors(truth, height, key_step=8)
        print(
            f"| {clip} | {len(truth)} | {e['flat']:.1%} | {e['auto']:.1%} | {sparse['auto']:.1%} | {e['user']:.1%} | "
            f"{e['flat_p95']:.1%} | {e['user_p95']:.1%} | {e['unsigned']:.1%} ({e['flat_unsigned']:.1%}) |"
        )


if __name__ == "__main__":
    main()
