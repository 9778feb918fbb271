"""Tracing speed at 640x480: the frames of ../shared/media/v02 (a rendered dancer) scaled to
640x480, detected frame after frame as `import-video` does (BlazePose Full, tracking mode),
then smoothed and made into keys. Prints frames per second and the machine's load average
(the figure depends on what else runs).

    .venv-video/bin/python benchmarks/video_speed.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.tracing import trace_clip  # noqa: E402
from stickanimator.io import pose_detect  # noqa: E402

CLIP = ROOT.parent / "shared" / "media" / "v02_dance_front_synthetic.mp4"


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    info, frames = pose_detect.read_video(CLIP)
    rgb = [np.asarray(Image.fromarray(f).resize((640, 480))) for f in frames]
    for _ in range(args.repeat):
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        landmarks = pose_detect.landmarks_of_frames(rgb, info.fps)
        t1 = time.perf_counter()
        trace = trace_clip(landmarks)
        t2 = time.perf_counter()
        print(
            f"{len(rgb)} frames: detection {len(rgb) / (t1 - t0):.1f} frames/s, keys "
            f"{(t2 - t1) * 1000:.0f} ms ({len(trace.keys)} keys), overall "
            f"{len(rgb) / (t2 - t0):.1f} frames/s; load average {load:.1f} on {os.cpu_count()} cores"
        )


if __name__ == "__main__":
    main()
