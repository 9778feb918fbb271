"""Engine figures for docs/performance.md: a 10-minute animation at 30 fps with 120 keys.

- every frame in 2D and 3D (interpolate + lift), vectorised, against the same work done the
  original's way (benchmarks/looped_engine.py: a Python loop over frames and points that
  gives the same numbers), side by side;
- re-evaluating the frames around one key after one point moved;
- opening and saving the project;
- peak memory of the whole run.

    python benchmarks/bench_engine.py
"""

from __future__ import annotations

import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.looped_engine import looped_frames  # noqa: E402
from stickanimator.core.animation import Evaluator  # noqa: E402
from stickanimator.core.project import Project, Settings  # noqa: E402
from stickanimator.io.stickfile import read_project, write_project  # noqa: E402
from tests.core.figures import random_figure  # noqa: E402

FPS, SECONDS, KEYS = 30, 600, 120


def make_keys(rng) -> dict:
    frames = np.linspace(0, FPS * SECONDS - 1, KEYS).astype(int)
    return {int(f): random_figure(rng, min_arm=55.0) for f in frames}


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    keys = make_keys(rng)
    count = FPS * SECONDS
    Evaluator(keys, count).stick3d  # noqa: B018  (warm up imports and caches of scipy)

    def ours():
        ev = Evaluator(keys, count)
        ev.frames2d  # noqa: B018
        ev.stick3d  # noqa: B018

    t_ours = best_of(ours, 5)
    t_orig = best_of(lambda: looped_frames(keys, count), 1)

    ev = Evaluator(keys, count)
    ev.stick3d  # noqa: B018
    frames = sorted(keys)
    edits = []
    for i in range(60):
        k = frames[10 + i]
        current = ev.keys
        pose = current[k]
        part = ("left_arm", "right_arm", "left_leg", "right_leg", "torso")[i % 5]
        current[k] = pose.with_point(part, 3, pose.part(part)[3] + rng.normal(0, 1.5, 2))
        t = time.perf_counter()
        ev.set_keys(current, [k])
        ev.stick3d_at(k)
        edits.append(time.perf_counter() - t)
    limb_edits = [t for i, t in enumerate(edits) if i % 5 != 4]
    torso_edits = edits[4::5]

    project = Project(settings=Settings(fps=FPS, duration_frames=count), keys=keys)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "ten-minutes.stick"
        write_project(project, path)
        t_save = best_of(lambda: write_project(project, path), 5)
        t_open = best_of(lambda: read_project(path), 5)
        size = path.stat().st_size

    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"10-minute animation, {count} frames at {FPS} fps, {KEYS} keys")
    print(f"| every frame, 2D + 3D (vectorised) | {t_ours * 1e3:.0f} ms |")
    print(
        f"| the same work, the original's way (Python loops over frames and points) | {t_orig * 1e3:.0f} ms |"
    )
    print(f"| speed-up | {t_orig / t_ours:.0f}x |")
    print(
        f"| one point moved: re-evaluate around the key (limb, median / max) | "
        f"{statistics.median(limb_edits) * 1e3:.2f} / {max(limb_edits) * 1e3:.2f} ms |"
    )
    print(
        f"| one torso point moved (median / max) | "
        f"{statistics.median(torso_edits) * 1e3:.2f} / {max(torso_edits) * 1e3:.2f} ms |"
    )
    print(f"| open the project ({size / 1024:.0f} KiB) | {t_open * 1e3:.1f} ms |")
    print(f"| save the project | {t_save * 1e3:.1f} ms |")
    print(f"| peak memory of the whole run (max RSS) | {peak_mb:.0f} MB |")


if __name__ == "__main__":
    main()
