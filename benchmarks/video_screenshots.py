"""Screenshots for docs/video.md: a frame of each clip in ../shared/media beside the key traced
from it (drawn over a blank canvas in the frame's pixels). Needs the video extra.

    .venv-video/bin/python benchmarks/video_screenshots.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.tracing import placement_for, trace_clip  # noqa: E402
from stickanimator.io import pose_detect  # noqa: E402

MEDIA = ROOT.parent / "shared" / "media"
OUT = ROOT / "docs" / "images"
COLOURS = [(40, 40, 40), (200, 60, 60), (60, 90, 200), (220, 120, 40), (40, 150, 200)]


def picture(rgb: np.ndarray, key, place) -> Image.Image:
    h, w = rgb.shape[:2]
    canvas = Image.new("RGB", (w, h), (250, 250, 245))
    d = ImageDraw.Draw(canvas)

    def px(p):
        return (p[0] / place.scale + place.origin[0], place.origin[1] - p[1] / place.scale)

    width = max(3, w // 150)
    if key is not None and key.pose is not None:
        pose = key.pose
        for i, part in enumerate(pose.parts):
            if np.isfinite(part).all():
                d.line([px(p) for p in part], fill=COLOURS[i], width=width)
        c, r = px(pose.head_center), pose.head_radius / place.scale
        d.ellipse([c[0] - r, c[1] - r, c[0] + r, c[1] + r], outline=(40, 40, 40), width=width)
        e = (c[0] + pose.eyes[0] * r * 0.5, c[1] - pose.eyes[1] * r * 0.5)
        d.ellipse([e[0] - width, e[1] - width, e[0] + width, e[1] + width], fill=(40, 40, 40))
    both = Image.new("RGB", (2 * w, h))
    both.paste(Image.fromarray(rgb), (0, 0))
    both.paste(canvas, (w, 0))
    scale = 360 / h
    return both.resize((int(2 * w * scale), 360))


def main() -> None:
    OUT.mkdir(exist_ok=True)
    for path in sorted(MEDIA.glob("v*.mp4")):
        info, frames = pose_detect.read_video(path)
        rgbs = list(frames)
        landmarks = pose_detect.landmarks_of_frames(rgbs, info.fps)
        trace = trace_clip(landmarks)
        f = sorted(trace.keys)[len(trace.keys) // 2]
        picture(rgbs[f], trace.keys[f], placement_for(landmarks)).save(
            OUT / f"video_{path.stem}.png"
        )
        print(path.name, "frame", f, "keys", len(trace.keys), "of", landmarks.frame_count)
    for name in ("p03_warrior_lunge_arms_out.jpg", "p09_skier_three_quarter.jpg"):
        rgb = pose_detect.read_image(MEDIA / name)
        landmarks = pose_detect.landmarks_of_image(rgb)
        trace = trace_clip(landmarks)
        picture(rgb, trace.keys.get(0), placement_for(landmarks)).save(
            OUT / f"video_{Path(name).stem}.png"
        )
        print(name, trace.messages)


if __name__ == "__main__":
    main()
