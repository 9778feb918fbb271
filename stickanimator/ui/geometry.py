"""Display-only geometry for the sketch editor: canvas <-> scene coordinates, the smooth curve
drawn through a part's 5 points, and hit tests. numpy only, so the window opens fast.

Canvas coordinates have +y up (CONVENTIONS.md); Qt's scene has +y down. The conversion lives
here and nowhere else.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF

#: Samples drawn per segment of a part's curve.
SAMPLES_PER_SEGMENT = 12


def scene_from_canvas(xy) -> QPointF:
    """A canvas point (x, y up) as a Qt scene point (y down)."""
    return QPointF(float(xy[0]), -float(xy[1]))


def canvas_from_scene(point: QPointF) -> np.ndarray:
    """(2,) canvas coordinates of a Qt scene point."""
    return np.array([point.x(), -point.y()])


def smooth_curve(points: np.ndarray, samples: int = SAMPLES_PER_SEGMENT) -> np.ndarray:
    """Centripetal Catmull-Rom curve through `points` (N, 2), N >= 2.

    Returns (N - 1, samples + 1, 2): for each segment i (points i to i + 1) the curve sampled
    at `samples + 1` evenly spaced parameters, both ends included, so a segment can be drawn
    (and coloured) on its own. The end tangents come from mirrored phantom points.
    Centripetal parametrisation (alpha = 0.5; Yuksel, Schaefer and Keyser 2011) avoids the
    cusps and loops that the uniform form makes when points bunch up.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError(f"points must have shape (N >= 2, 2), got {p.shape}")
    ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    # knots: t_{i+1} = t_i + |P_{i+1} - P_i|^alpha, guarded against repeated points
    step = np.sqrt(np.maximum(np.linalg.norm(np.diff(ext, axis=0), axis=1), 1e-6))
    knots = np.concatenate([[0.0], np.cumsum(step)])
    n_seg = len(p) - 1
    u = np.linspace(0.0, 1.0, samples + 1)
    out = np.empty((n_seg, samples + 1, 2))
    for i in range(n_seg):  # at most four segments: vectorising over them gains nothing
        p0, p1, p2, p3 = ext[i : i + 4]
        t0, t1, t2, t3 = knots[i : i + 4]
        t = (t1 + u * (t2 - t1))[:, None]
        a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1
        a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2
        a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3
        b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2
        b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3
        out[i] = (t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2
    return out


def distance_to_polyline(point: np.ndarray, polyline: np.ndarray) -> float:
    """Shortest distance from `point` (2,) to the polyline (M, 2)."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    length2 = np.maximum((ab * ab).sum(axis=1), 1e-12)
    t = np.clip(((point - a) * ab).sum(axis=1) / length2, 0.0, 1.0)
    nearest = a + t[:, None] * ab
    return float(np.min(np.linalg.norm(nearest - point, axis=1)))


def eye_positions(center: np.ndarray, radius: float, eyes: np.ndarray) -> np.ndarray:
    """(2, 2) canvas positions of the two eye dots (screen-left first).

    The eyes sit slightly above the centre and slide with the look direction `eyes` in
    [-1, 1]^2, by up to half the radius, so dragging them reads as turning the head.
    """
    center = np.asarray(center, dtype=float)
    look = center + np.array([0.0, 0.12 * radius]) + 0.5 * radius * np.asarray(eyes, float)
    spread = np.array([0.28 * radius, 0.0])
    return np.stack([look - spread, look + spread])


def eyes_from_drag(center: np.ndarray, radius: float, eye_midpoint: np.ndarray) -> np.ndarray:
    """The look direction (2,) in [-1, 1]^2 that puts the eyes' midpoint at `eye_midpoint`;
    the inverse of `eye_positions`."""
    offset = np.asarray(eye_midpoint, float) - np.asarray(center, float)
    offset = offset - np.array([0.0, 0.12 * radius])
    return np.clip(offset / (0.5 * radius), -1.0, 1.0)
