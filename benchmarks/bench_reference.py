"""What a reference video costs the sketch: frames fetched as the timeline asks for them
(`io.reference_media.ReferenceVideo`, the LRU cache and keyframe seeks), on every clip of
../shared/media, with the project at 30 fps. Prints milliseconds per frame for playback
(frame after frame), scrubbing back over the last second (from the cache), and jumps to
random frames (a seek each), and the machine's load average.

    .venv/bin/python benchmarks/bench_reference.py
"""

from __future__ import annotations

import os
import random
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.io.reference_media import CACHE_FRAMES, ReferenceVideo  # noqa: E402

MEDIA = ROOT.parent / "shared" / "media"
PROJECT_FPS = 30


def per_frame_ms(video: ReferenceVideo, frames: list[int]) -> tuple[float, float]:
    """(mean, worst) milliseconds to fetch each project frame in turn."""
    times = []
    for f in frames:
        t0 = time.perf_counter()
        video.frame_at(f / PROJECT_FPS)
        times.append((time.perf_counter() - t0) * 1000)
    return sum(times) / len(times), max(times)


def main() -> None:
    print(f"load average {os.getloadavg()[0]:.1f}; cache {CACHE_FRAMES} frames")
    print("| clip | size | fps | open ms | play mean / worst ms | scrub back | random jump |")
    print("|---|---|---|---|---|---|---|")
    for clip in sorted(MEDIA.glob("*.mp4")):
        t0 = time.perf_counter()
        video = ReferenceVideo(clip)
        opened = (time.perf_counter() - t0) * 1000
        count = int(video.frame_count / video.fps * PROJECT_FPS)
        play = per_frame_ms(video, list(range(count)))
        # back over the last frames the cache holds (in project frames)
        held = int(CACHE_FRAMES / video.fps * PROJECT_FPS * 0.9)
        scrub = per_frame_ms(video, list(range(count - 1, max(count - held, 0), -1)))
        rng = random.Random(1)
        jump = per_frame_ms(video, [rng.randrange(count) for _ in range(20)])
        w, h = video.size
        print(
            f"| {clip.name} | {w}x{h} | {video.fps:g} | {opened:.0f} | "
            f"{play[0]:.1f} / {play[1]:.0f} | {scrub[0]:.2f} / {scrub[1]:.1f} | "
            f"{jump[0]:.0f} / {jump[1]:.0f} |"
        )
        video.close()


if __name__ == "__main__":
    main()
