"""The seam of a looped playback range: the largest frame-to-frame move of any point across
the seam (last frame -> first) against the largest inside the range, with and without the
loop's cyclic in-betweens, on the example projects and the shared cases. The range runs
from the first key to one key spacing past the last key (where the next cycle's first key
would be). Figures: docs/performance.md, "Looped playback".

    .venv/bin/python benchmarks/loop_seam.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.animation import Evaluator  # noqa: E402
from stickanimator.io.stickfile import read_project  # noqa: E402


def seam_and_inside(parts: np.ndarray) -> tuple[float, float]:
    finite = np.nan_to_num(parts)
    inside = float(np.abs(np.diff(finite, axis=0)).max())
    seam = float(np.abs(finite[0] - finite[-1]).max())
    return seam, inside


def main() -> int:
    files = sorted((ROOT / "resources" / "examples").glob("*.stick"))
    files += sorted((ROOT.parent / "shared" / "cases").glob("*.stick"))
    print(f"{'project':24s} {'range':>10s} {'seam/inside looped':>20s} {'seam/inside plain':>18s}")
    for path in files:
        project = read_project(path)
        keys = sorted(project.keys)
        spacing = int(np.median(np.diff(keys)))
        start, end = keys[0], min(keys[-1] + spacing - 1, project.settings.duration_frames - 1)
        count = project.settings.duration_frames
        plain = Evaluator(project.keys, count, project.settings.interpolation)
        looped = Evaluator(project.keys, count, project.settings.interpolation)
        looped.set_cycle((start, end))
        ratios = []
        for ev in (looped, plain):
            seam, inside = seam_and_inside(np.array(ev.frames2d.parts[start : end + 1]))
            ratios.append(seam / inside)
        print(f"{path.name:24s} {f'{start}-{end}':>10s} {ratios[0]:20.2f} {ratios[1]:18.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
