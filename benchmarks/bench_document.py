"""Document benchmarks: the cost of one edit and of undoing many, on a 10-minute project.

    python benchmarks/bench_document.py [--repeats 200]

A 10-minute animation at 30 fps (18,000 frames) with 120 complete keys. Figures are
wall-clock times on this machine; docs/performance-document.md keeps the last run.
Targets: a point move pushed and the current frame ready for display < 5 ms; undo of 1,000
commands in a row < 1 s.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

FRAMES = 18_000
KEYS = 120


def make_project():
    from stickanimator.core.pose import PART_NAMES, Pose
    from stickanimator.core.project import Project, Settings

    rng = np.random.default_rng(1)
    base = np.array(
        [
            [[0, 95], [0, 71.25], [0, 47.5], [0, 23.75], [0, 0]],
            [[0, 71.25], [12, 58], [24, 45], [33, 32], [42, 20]],
            [[0, 71.25], [-12, 58], [-24, 45], [-33, 32], [-42, 20]],
            [[0, 0], [6, -24], [12, -48], [18, -72], [24, -95]],
            [[0, 0], [-6, -24], [-12, -48], [-18, -72], [-24, -95]],
        ],
        dtype=float,
    )
    keys = {}
    for i, frame in enumerate(np.linspace(0, FRAMES - 1, KEYS).round().astype(int)):
        parts = base.copy()
        parts[1:, 1:] += rng.normal(0, 6, (4, 4, 2))  # limbs move, joints stay joined
        parts += rng.normal(0, 20, 2)  # the figure walks about
        pose = Pose(parts=parts, head_center=parts[0, 0] + (0, 25), eyes=rng.uniform(-1, 1, 2))
        keys[int(frame)] = pose.with_depth(PART_NAMES[1 + i % 4], i % 4, (-1, 1)[i % 2])
    return Project(settings=Settings(fps=30, duration_frames=FRAMES), keys=keys)


def ms(seconds: float) -> str:
    return f"{seconds * 1000:.2f} ms"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtGui import QGuiApplication

    app = QGuiApplication.instance() or QGuiApplication(sys.argv[:1])
    from stickanimator.document import ProjectDocument
    from stickanimator.io.stickfile import write_project

    with tempfile.TemporaryDirectory() as tmp:
        os.environ["STICKANIMATOR_AUTOSAVE_DIR"] = str(Path(tmp) / "autosave")
        path = Path(tmp) / "long.stick"
        write_project(make_project(), path)
        doc = ProjectDocument()
        t = time.perf_counter()
        doc.open(path)
        t_open = time.perf_counter() - t
        keys = doc.key_frames()
        t = time.perf_counter()
        doc.stick3d_at(0)
        has_avatar = doc.avatar_session.motion_at(0) is not None
        t_first = time.perf_counter() - t

        rng = np.random.default_rng(2)

        def moves(jitter: float):
            """Point moves with the current frame made ready after each: seconds for
            (2D pose, + 3D stick, + avatar pose)."""
            out = []
            for _ in range(args.repeats):
                key = keys[int(rng.integers(1, len(keys) - 1))]
                current = key + int(rng.integers(1, 100))  # an in-between near the key
                xy = doc.key(key).part("left_arm")[4] + rng.normal(0, jitter, 2)
                t = time.perf_counter()
                doc.move_point(key, "left_arm", 4, xy)
                doc.pose_at(current)
                t2 = time.perf_counter()
                doc.stick3d_at(current)
                t3 = time.perf_counter()
                doc.avatar_session.motion_at(current)
                t4 = time.perf_counter()
                out.append((t2 - t, t3 - t, t4 - t))
            return np.array(out)

        # a small drag keeps every bone within its longest drawn length; a large one can
        # make a bone the longest of the animation, which rescales every depth (core)
        small, large = moves(0.5), moves(8.0)
        n_relift = [int((m[:, 1] - m[:, 0] > 0.02).sum()) for m in (small, large)]

        doc.undo_stack.clear()
        for i in range(1000):
            key = keys[i % len(keys)]
            doc.move_point(key, "right_leg", 4, doc.key(key).part("right_leg")[4] + (1.0, 0.0))
        doc.pose_at(5)
        t = time.perf_counter()
        for _ in range(1000):
            doc.undo_stack.undo()
        t_undo = time.perf_counter() - t
        doc.pose_at(5)
        doc.stick3d_at(5)
        t_undo_ready = time.perf_counter() - t
        t = time.perf_counter()
        for _ in range(1000):
            doc.undo_stack.redo()
        doc.pose_at(5)
        doc.stick3d_at(5)
        t_redo_ready = time.perf_counter() - t

        t = time.perf_counter()
        doc.save(Path(tmp) / "saved.stick")
        t_save = time.perf_counter() - t
        doc.autosave.discard()

    def spread(values: np.ndarray) -> str:
        return f"{ms(np.median(values))} / {ms(np.percentile(values, 95))} / {ms(values.max())}"

    rows = [
        ("open the project (read + validate + build)", ms(t_open)),
        ("first full evaluation (2D + 3D + avatar frame)", ms(t_first)),
        ("small point move + 2D pose, median / p95 / max", spread(small[:, 0])),
        ("small point move + 2D + 3D", spread(small[:, 1])),
        ("small point move + 2D + 3D + avatar pose", spread(small[:, 2])),
        ("large point move + 2D pose", spread(large[:, 0])),
        ("large point move + 2D + 3D", spread(large[:, 1])),
        ("large point move + 2D + 3D + avatar pose", spread(large[:, 2])),
        ("undo of 1,000 commands in a row", ms(t_undo)),
        ("... and the current frame ready (2D + 3D)", ms(t_undo_ready)),
        ("redo of 1,000 commands + current frame ready", ms(t_redo_ready)),
        ("save (atomic, with backup)", ms(t_save)),
    ]
    print(f"{FRAMES} frames, {KEYS} keys, {args.repeats} point moves each, avatar: {has_avatar}")
    print(
        f"  (moves after which the engine re-lifted every frame: small {n_relift[0]}, "
        f"large {n_relift[1]}, of {args.repeats} each)"
    )
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"  {name:<{width}}  {value}")
    ok = np.median(small[:, 1]) < 0.005 and t_undo_ready < 1.0
    print("targets met (median 2D + 3D < 5 ms, undo 1,000 < 1 s)" if ok else "TARGETS MISSED")
    del app
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
