"""Tracing speed at 640x480: the frames of ../shared/media/v02 (a rendered dancer) scaled to
640x480 and written to a temporary 640x480 H.264 file, then
- the detector alone, frame after frame as `import-video` runs it (BlazePose Full, tracking
  mode, on the frame and on its mirror image: `pose_detect.MIRROR`), with each frame's time;
- smoothing and keys;
- `import-video` end to end on the 640x480 file (decoding, detection, keys; what a user waits
  for).
Prints frames per second and the machine's load average (the figure depends on what else runs).

    .venv-video/bin/python benchmarks/video_speed.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.tracing import trace_clip  # noqa: E402
from stickanimator.io import pose_detect, video_import  # noqa: E402

CLIP = ROOT.parent / "shared" / "media" / "v02_dance_front_synthetic.mp4"


def write_640x480(frames: list[np.ndarray], fps: float, path: Path) -> None:
    import imageio.v2 as imageio

    with imageio.get_writer(os.fspath(path), format="FFMPEG", fps=fps, codec="libx264") as w:
        for f in frames:
            w.append_data(f)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    info, frames = pose_detect.read_video(CLIP)
    rgb = [np.asarray(Image.fromarray(f).resize((640, 480))) for f in frames]
    with tempfile.TemporaryDirectory() as tmp:
        video = Path(tmp) / "v02_640x480.mp4"
        write_640x480(rgb, info.fps, video)
        for _ in range(args.repeat):
            load = os.getloadavg()[0]
            times: list[float] = []
            # as import-video reads each frame: as it is and, with pose_detect.MIRROR, mirrored
            with pose_detect.detector(video=True) as det, pose_detect.detector(video=True) as m:
                for f in rgb:
                    t = time.perf_counter()
                    det.detect(f)
                    if pose_detect.MIRROR:
                        m.detect(f[:, ::-1])
                    times.append(time.perf_counter() - t)
            t0 = time.perf_counter()
            landmarks = pose_detect.landmarks_of_frames(rgb, info.fps)
            t1 = time.perf_counter()
            trace = trace_clip(landmarks)
            t2 = time.perf_counter()
            result = video_import.import_media(video)
            t3 = time.perf_counter()
            ms = np.array(times[1:]) * 1000  # the first frame starts the graph
            print(
                f"{len(rgb)} frames 640x480: detector {np.median(ms):.1f} ms a frame median "
                f"(p95 {np.percentile(ms, 95):.1f}, first {times[0] * 1000:.0f}), detection "
                f"{len(rgb) / (t1 - t0):.1f} frames/s, keys {(t2 - t1) * 1000:.0f} ms "
                f"({len(trace.keys)} keys); import-video end to end {len(rgb) / (t3 - t2):.1f} "
                f"frames/s ({len(result.project.keys)} keys); load average {load:.1f} on "
                f"{os.cpu_count()} cores"
            )


if __name__ == "__main__":
    main()
