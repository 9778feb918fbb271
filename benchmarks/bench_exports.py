"""Export timings and peak memory (docs/performance.md, "Exports").

    python benchmarks/bench_exports.py            # every case, each in a fresh process
    python benchmarks/bench_exports.py CASE       # one case: prints one JSON line

An animation of SECONDS at 30 fps with a key every 15 frames (random adult figures, as
bench_engine), on the default avatar. Each case runs in its own process so that its peak
resident memory (ru_maxrss, which includes Python, numpy and scipy) is its own. Times:
`evaluate` (the engine: 2D frames and lifting, shared with the app, which already has them),
`solve` (the avatar's motion for every frame) and `write` (the exporter itself), best of
REPEAT for the 1-minute cases.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.api import Animation  # noqa: E402
from tests.core.figures import random_figure  # noqa: E402

FPS, KEY_EVERY, REPEAT = 30, 15, 3
CASES = {
    # name: (seconds, what)
    "glb_1min": (60, "glb"),
    "bvh_avatar_1min": (60, "bvh_avatar"),
    "bvh_stick_1min": (60, "bvh_stick"),
    "gif_480x360_1min": (60, "gif"),
    "mp4_1280x720_1min": (60, "mp4"),
    "glb_10min": (600, "glb"),
    "json_10min": (600, "json"),
}


def animation(seconds: int) -> Animation:
    rng = np.random.default_rng(0)
    anim = Animation.new(fps=FPS, duration_frames=FPS * seconds)
    for f in range(0, FPS * seconds, KEY_EVERY):
        anim.project.keys[f] = random_figure(rng, min_arm=55.0)
    return anim


def run_case(name: str) -> dict:
    from stickanimator.cli_exports import posed_avatar
    from stickanimator.io.bvh_export import avatar_bvh, stick_bvh, write_bvh
    from stickanimator.io.frames_export import avatar_section, frames_document, write_frames
    from stickanimator.io.gltf_export import write_animated_gltf
    from stickanimator.io.video_export import StickPainter, write_gif, write_mp4

    seconds, what = CASES[name]
    anim = animation(seconds)
    t = time.perf_counter()
    f2, s3 = anim.frames2d(), anim.stick3d()
    evaluate = time.perf_counter() - t
    t = time.perf_counter()
    posed = posed_avatar(anim) if what in ("glb", "bvh_avatar", "json") else None
    solve = time.perf_counter() - t
    repeat = REPEAT if seconds <= 60 and what not in ("gif", "mp4") else 1
    out_dir = Path(tempfile.mkdtemp())
    times = []
    size = 0
    for _ in range(repeat):
        t = time.perf_counter()
        if what == "glb":
            out = out_dir / "a.glb"
            write_animated_gltf(out, posed.avatar, posed.motion, FPS, "bench")
        elif what == "bvh_avatar":
            out = out_dir / "a.bvh"
            write_bvh(out, avatar_bvh(posed.avatar.skeleton, posed.motion, FPS))
        elif what == "bvh_stick":
            out = out_dir / "s.bvh"
            write_bvh(out, stick_bvh(s3, FPS))
        elif what == "gif":
            out = out_dir / "a.gif"
            p = StickPainter(f2.parts, f2.head_center, f2.head_radius, f2.eyes, (480, 360))
            write_gif(out, p.frames(), p.frame_count, FPS)
        elif what == "mp4":
            out = out_dir / "a.mp4"
            p = StickPainter(
                f2.parts, f2.head_center, f2.head_radius, f2.eyes, (1280, 720), mode="YCbCr"
            )
            write_mp4(out, p.frames(), p.frame_count, FPS)
        else:
            out = out_dir / "a.json"
            section = avatar_section(posed.avatar, posed.motion, posed.mapping)
            write_frames(frames_document(FPS, f2, s3, None, section), out)
        times.append(time.perf_counter() - t)
        size = out.stat().st_size
    return {
        "case": name,
        "frames": FPS * seconds,
        "evaluate_s": round(evaluate, 3),
        "solve_s": round(solve, 3),
        "write_s": round(min(times), 3),
        "file_mb": round(size / 1e6, 2),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
    }


def main() -> None:
    if len(sys.argv) > 1:
        print(json.dumps(run_case(sys.argv[1])))
        return
    print(
        f"{'case':<20} {'frames':>6} {'evaluate':>9} {'solve':>7} {'write':>7} {'MB':>7} {'peak RSS':>9}"
    )
    for name in CASES:
        done = subprocess.run(
            [sys.executable, __file__, name], capture_output=True, text=True, check=True
        )
        r = json.loads(done.stdout.strip().splitlines()[-1])
        print(
            f"{r['case']:<20} {r['frames']:>6} {r['evaluate_s']:>8.3f}s {r['solve_s']:>6.3f}s "
            f"{r['write_s']:>6.3f}s {r['file_mb']:>7.2f} {r['peak_rss_mb']:>7.1f}MB"
        )


if __name__ == "__main__":
    main()
