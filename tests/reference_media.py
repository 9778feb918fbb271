"""Reference files for the tests: a picture and a short video made on the spot, whose frames
say which they are (the red channel holds the frame number times 12, which a 16-bit display still tells apart)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

VIDEO_FPS = 10
VIDEO_FRAMES = 20
SIZE = (64, 48)  # W, H
RED_STEP = 12


def make_picture(path: Path, size: tuple[int, int] = (80, 120)) -> Path:
    from PIL import Image

    w, h = size
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[: h // 2] = (200, 40, 40)
    rgb[h // 2 :] = (40, 40, 200)
    Image.fromarray(rgb).save(path)
    return path


def make_video(path: Path, frames: int = VIDEO_FRAMES, fps: int = VIDEO_FPS) -> Path:
    """An MP4 (H.264, a keyframe every 5 frames) whose frame i is grey with red = 12 i."""
    import av

    w, h = SIZE
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264", rate=fps)
        stream.width, stream.height, stream.pix_fmt = w, h, "yuv420p"
        stream.options = {"g": "5", "crf": "10"}
        for i in range(frames):
            rgb = np.full((h, w, 3), 60, np.uint8)
            rgb[..., 0] = RED_STEP * i
            frame = av.VideoFrame.from_ndarray(rgb, format="rgb24")
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    return path


def frame_number(rgb: np.ndarray) -> int:
    """Which frame of `make_video` this is (from its red channel)."""
    return round(float(rgb[..., 0].mean()) / RED_STEP)
