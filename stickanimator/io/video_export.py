"""Pictures of an animation: the 2D stick figure drawn with Pillow, and writers for GIF
(Pillow), MP4 H.264 (PyAV, whose wheels carry libx264) and numbered PNG sequences.

Pure writers over plain data: `StickPainter` draws `core.interpolate.Frames2D`-like arrays
(parts (F, 5, 5, 2), head_center (F, 2), head_radius (F,), eyes (F, 2); canvas units, +y up),
and the writers take any iterable of same-sized RGB pictures, so the avatar view (rendered
offscreen by `ui.render`) and side-by-side pictures go through the same code.
"""

from __future__ import annotations

import itertools
import os
import re
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

Progress = Callable[[float], bool]

#: picture size when none is asked for
DEFAULT_SIZE = (480, 360)
#: picture side limits in pixels (every picture export and `render`): below this a figure is
#: unreadable; above it llvmpipe runs out of texture size for the avatar view
MIN_SIDE, MAX_SIDE = 16, 8192
#: default size of each view per format (side by side doubles the width)
SIZE_FOR = {".gif": (480, 360), ".mp4": (1280, 720), ".png": (960, 720)}
BACKGROUND = (255, 255, 255)
INK = (20, 20, 24)
#: part colours: torso, left arm, right arm, left leg, right leg (left limbs red, right ones
#: green, the sketch's side colours, ui.sketch_tools LEFT_SIDE and RIGHT_SIDE, so crossing
#: legs stay readable and each limb keeps its editor colour)
PART_INK = ((20, 20, 24), (200, 45, 45), (35, 140, 65), (200, 45, 45), (35, 140, 65))
#: points per drawn segment of the smooth curve through a part's five points
_SMOOTH = 6
#: the shortest GIF frame delay viewers honour (ms): browsers play 0 and 10 ms as 100 ms
GIF_MIN_DELAY = 20
_MARGIN = 0.08


def _catmull_rom(points: np.ndarray) -> np.ndarray:
    """(N, 2) points -> a smooth curve through them ((N-1) * _SMOOTH + 1, 2)."""
    p = np.concatenate([2 * points[:1] - points[1:2], points, 2 * points[-1:] - points[-2:-1]])
    t = np.linspace(0.0, 1.0, _SMOOTH, endpoint=False)[:, None]
    out = []
    for i in range(1, len(p) - 2):
        p0, p1, p2, p3 = p[i - 1], p[i], p[i + 1], p[i + 2]
        out.append(
            0.5
            * (
                2 * p1
                + (-p0 + p2) * t
                + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2
                + (-p0 + 3 * p1 - 3 * p2 + p3) * t**3
            )
        )
    out.append(points[-1:])
    return np.concatenate(out)


class StickPainter:
    """Draws the 2D stick animation, framed once for all its frames so the figure moves
    across a still picture as in the editor."""

    def __init__(
        self,
        parts: np.ndarray,
        head_center: np.ndarray,
        head_radius: np.ndarray,
        eyes: np.ndarray,
        size: tuple[int, int] = DEFAULT_SIZE,
        mode: str = "RGB",
    ) -> None:
        """`mode` "RGB", or "YCbCr" for pictures going straight into a video."""
        self.parts = np.asarray(parts, dtype=float)
        self.head_center = np.asarray(head_center, dtype=float)
        self.head_radius = np.asarray(head_radius, dtype=float)
        self.eyes = np.asarray(eyes, dtype=float)
        self.size = (int(size[0]), int(size[1]))
        pts = [self.parts.reshape(-1, 2)]
        r = np.nan_to_num(self.head_radius)[:, None]
        pts += [self.head_center - r, self.head_center + r]
        allp = np.concatenate(pts)
        allp = allp[np.isfinite(allp).all(axis=1)]
        if len(allp) == 0:
            allp = np.array([[-100.0, -100.0], [100.0, 100.0]])
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        span = np.maximum(hi - lo, 1.0)
        w, h = self.size
        self.scale = float(min(w / span[0], h / span[1]) * (1 - 2 * _MARGIN))
        self.center = (lo + hi) / 2
        self.line = max(2, round(min(w, h) / 90))
        self.mode = mode

        def ink(rgb: tuple[int, int, int]) -> tuple[int, ...]:
            return tuple(Image.new("RGB", (1, 1), rgb).convert(mode).getpixel((0, 0)))  # type: ignore[arg-type]

        self._background = ink(BACKGROUND)
        self._ink = ink(INK)
        self._part_ink = [ink(c) for c in PART_INK]

    @property
    def frame_count(self) -> int:
        return len(self.parts)

    def _xy(self, p: np.ndarray) -> np.ndarray:
        w, h = self.size
        q = (np.asarray(p, dtype=float) - self.center) * self.scale
        return (
            np.column_stack([w / 2 + q[..., 0], h / 2 - q[..., 1]])
            if q.ndim > 1
            else np.array([w / 2 + q[0], h / 2 - q[1]])
        )

    def draw(self, frame: int) -> Image.Image:
        """Frame `frame` (index into the arrays) as a picture in the painter's mode."""
        img = Image.new(self.mode, self.size, self._background)
        d = ImageDraw.Draw(img)
        for k in range(5):
            pts = self.parts[frame, k]
            if not np.isfinite(pts).all():
                continue
            xy = self._xy(_catmull_rom(pts))
            d.line([tuple(v) for v in xy], fill=self._part_ink[k], width=self.line, joint="curve")
        c, r = self.head_center[frame], float(self.head_radius[frame])
        if np.isfinite(c).all() and np.isfinite(r) and r > 0:
            cx, cy = self._xy(c)
            rr = r * self.scale
            d.ellipse((cx - rr, cy - rr, cx + rr, cy + rr), outline=self._ink, width=self.line)
            e = np.nan_to_num(self.eyes[frame])
            dot = max(1.5, rr * 0.12)
            for side in (-1.0, 1.0):
                ex = cx + rr * (0.35 * side + 0.4 * e[0])
                ey = cy - rr * (0.1 + 0.4 * e[1])
                d.ellipse((ex - dot, ey - dot, ex + dot, ey + dot), fill=self._ink)
        return img

    def frames(self) -> Iterator[Image.Image]:
        for i in range(self.frame_count):
            yield self.draw(i)


def side_by_side(
    left: Iterable[Image.Image], right: Iterable[Image.Image]
) -> Iterator[Image.Image]:
    """Pairs of pictures of one height, joined left to right."""
    for a, b in zip(left, right, strict=True):
        out = Image.new("RGB", (a.width + b.width, max(a.height, b.height)), BACKGROUND)
        out.paste(a, (0, 0))
        out.paste(b, (a.width, 0))
        yield out


def _tick(progress: Progress | None, i: int, count: int) -> bool:
    return progress is None or progress(0.98 * (i + 1) / max(count, 1))


def _temp_beside(path: Path) -> Path:
    return path.with_name(f".{path.stem}.{os.getpid()}.part{path.suffix}")


def gif_durations(count: int, fps: float) -> list[int]:
    """Per-picture durations in ms on GIF's 10 ms grid whose running total stays on the
    project's clock (30 fps: 30, 30, 40, ... averaging 33.3 ms). No frame is shorter than
    `GIF_MIN_DELAY`: browsers and most viewers play a 0 or 10 ms GIF frame as 100 ms, so above
    50 fps a picture that would start less than 20 ms after the last one shown is left out
    (its duration 0) and the clock still holds."""
    if count <= 0:
        return []
    starts = np.round(np.arange(count + 1) * 100.0 / fps).astype(int)  # centiseconds
    step = GIF_MIN_DELAY // 10
    shown = [0]
    for i in range(1, count):
        if starts[i] - starts[shown[-1]] >= step:
            shown.append(i)
    if len(shown) > 1 and starts[count] - starts[shown[-1]] < step:
        shown.pop()  # the last would be too short: the one before lasts to the end
    durations = [0] * count
    for a, b in zip(shown, [*shown[1:], count], strict=True):
        durations[a] = 10 * max(step, int(starts[b] - starts[a]))
    return durations


def _gif_palette(first: Image.Image) -> Image.Image:
    """A palette image of up to 256 colours from the first picture."""
    quantized = first.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    palette = Image.new("P", (1, 1))
    palette.putpalette(quantized.getpalette() or [0, 0, 0])
    return palette


class _Cancelled(Exception):
    pass


def _gif_frames(pictures: Iterable[Image.Image], count: int, progress: Progress | None):
    """The pictures quantized to one palette made from the first."""
    palette: Image.Image | None = None
    for i, pic in enumerate(pictures):
        rgb = pic if pic.mode == "RGB" else pic.convert("RGB")
        if palette is None:
            palette = _gif_palette(rgb)
        yield rgb.quantize(palette=palette, dither=Image.Dither.NONE)
        if not _tick(progress, i, count):
            raise _Cancelled


def _changed_box(previous: np.ndarray | None, current: np.ndarray) -> tuple[int, int, int, int]:
    """The rectangle (left, top, right, bottom) of pixels that differ from the previous
    frame: the whole picture for the first, one pixel for a repeated frame (a GIF frame must
    cover at least one pixel; with "do not dispose" the rest stays as it was)."""
    if previous is None:
        return (0, 0, current.shape[1], current.shape[0])
    diff = previous != current
    rows, cols = np.flatnonzero(diff.any(axis=1)), np.flatnonzero(diff.any(axis=0))
    if rows.size == 0:
        return (0, 0, 1, 1)
    return (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)


def write_gif(
    path: str | os.PathLike,
    pictures: Iterable[Image.Image],
    count: int,
    fps: float,
    progress: Progress | None = None,
) -> bool:
    """A looping animated GIF of `count` pictures at `fps`, one GIF frame per picture (a held
    pose keeps all its frames; above 50 fps only the pictures `gif_durations` keeps); False when cancelled (nothing written).

    Written a frame at a time with Pillow's GIF encoder (`GifImagePlugin.getheader` and
    `getdata`), each frame cropped to what changed since the last: Pillow's `save_all` keeps
    every frame until the end (it compares and merges frames), which took 399 MB for a
    minute at 480x360; this holds two."""
    from PIL import GifImagePlugin

    path = Path(path)
    frames = _gif_frames(pictures, count, progress)
    first = next(frames, None)
    if first is None:
        raise ValueError("there are no frames to export")
    durations = gif_durations(count, fps)
    tmp = _temp_beside(path)
    try:
        with open(tmp, "wb") as fp:
            header, _ = GifImagePlugin.getheader(first, info={"loop": 0})
            fp.write(b"".join(header))
            previous: np.ndarray | None = None
            for i, frame in enumerate(itertools.chain([first], frames)):
                duration = durations[min(i, len(durations) - 1)]
                if duration == 0:
                    continue  # above 50 fps: shown within 20 ms of the last frame
                current = np.asarray(frame)
                box = _changed_box(previous, current)
                data = GifImagePlugin.getdata(
                    frame.crop(box),
                    offset=box[:2],
                    duration=duration,
                    disposal=1,
                )
                fp.write(b"".join(data))
                previous = current
            fp.write(b";")  # the GIF trailer
        os.replace(tmp, path)
    except _Cancelled:
        return False
    finally:
        tmp.unlink(missing_ok=True)
    return True


def write_mp4(
    path: str | os.PathLike,
    pictures: Iterable[Image.Image],
    count: int,
    fps: float,
    progress: Progress | None = None,
) -> bool:
    """An H.264 MP4 (yuv420p, so every player opens it) at `fps`; the picture sides must be
    even. False when cancelled (nothing written)."""
    from fractions import Fraction

    import av

    path = Path(path)
    tmp = _temp_beside(path)
    done = False
    try:
        with av.open(str(tmp), mode="w", format="mp4") as container:
            stream = container.add_stream("libx264", rate=Fraction(fps).limit_denominator(1001))
            stream.pix_fmt = "yuv420p"
            stream.options = {"preset": "ultrafast", "crf": "18"}
            started = False
            for i, pic in enumerate(pictures):
                if not started:
                    if pic.width % 2 or pic.height % 2:
                        raise ValueError(f"an MP4 needs even sides, not {pic.width}x{pic.height}")
                    stream.width, stream.height = pic.width, pic.height
                    started = True
                frame = _yuv420_frame(av, pic)
                for packet in stream.encode(frame):
                    container.mux(packet)
                if not _tick(progress, i, count):
                    return False
            if not started:
                raise ValueError("there are no frames to export")
            for packet in stream.encode():
                container.mux(packet)
        os.replace(tmp, path)
        done = True
    finally:
        if not done:
            tmp.unlink(missing_ok=True)
    return True


def _yuv420_frame(av, pic: Image.Image):
    """A yuv420p VideoFrame from a picture, converted by Pillow (BT.601, as JPEG) with the
    chroma planes box-averaged to half size: several times faster than swscale here."""
    y, cb, cr = (pic if pic.mode == "YCbCr" else pic.convert("YCbCr")).split()
    half = (pic.width // 2, pic.height // 2)
    frame = av.VideoFrame(pic.width, pic.height, "yuv420p")
    for plane, band in zip(frame.planes, (y, cb.reduce(2), cr.reduce(2)), strict=True):
        width, height = band.size if band is y else half
        data = band.tobytes()
        if plane.line_size != width:
            rows = np.frombuffer(data, np.uint8).reshape(height, width)
            data = np.pad(rows, ((0, 0), (0, plane.line_size - width))).tobytes()
        plane.update(data)
    return frame


def sequence_pattern(path: str | os.PathLike) -> str:
    """A printf pattern for numbered files: `out_%04d.png` as given, else `out.png` ->
    `out_%04d.png`."""
    text = str(path)
    if re.search(r"%0?\d*d", Path(text).name):
        return text
    p = Path(text)
    return str(p.with_name(f"{p.stem}_%04d{p.suffix}"))


def write_png_sequence(
    pattern: str,
    pictures: Iterable[Image.Image],
    numbers: Iterable[int],
    count: int,
    progress: Progress | None = None,
) -> list[Path]:
    """One PNG per picture, named `pattern % number`. Returns the files written; when
    cancelled, the ones already written are removed and the list is empty."""
    written: list[Path] = []
    try:
        for i, (pic, n) in enumerate(zip(pictures, numbers, strict=False)):
            out = Path(pattern % n)
            pic.save(out, "PNG", compress_level=3)
            written.append(out)
            if not _tick(progress, i, count):
                raise _Cancelled
    except _Cancelled:
        for path in written:
            path.unlink(missing_ok=True)
        return []
    return written
