"""Every frame from the keys: `spline` (through every key, lengths kept), `linear`, `bspline`.

`spline` works in a rig space: each part is a root position and, per segment, an angle (taken
the short way round between keys) and a length; each channel is interpolated with a PCHIP
spline (Fritsch & Carlson 1980, scipy's PchipInterpolator), which passes through the keys and
never overshoots them, so a length never leaves the range of its keys. Limb roots are kept as
offsets from their torso joint and the head as an offset from the neck, so the figure stays
joined while it moves. `linear` blends the points themselves; `bspline` is the original
StickAnimator's approximating curve, kept for comparison.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from .anatomy import PELVIS
from .pose import ATTACH_POINT, EASINGS, N_PARTS, N_POINTS, PART_INDEX, PART_NAMES, Pose

MODES = ("spline", "linear", "bspline")
#: KeyArrays.easing code of a key that follows the project's interpolation.
EASE_DEFAULT = -1


@dataclass(frozen=True)
class Frames2D:
    """The 2D animation. parts (F, 5, 5, 2), NaN for parts no key has; head_center (F, 2);
    head_radius (F,); eyes (F, 2); drawn (F, 5) bool."""

    parts: np.ndarray
    head_center: np.ndarray
    head_radius: np.ndarray
    eyes: np.ndarray
    drawn: np.ndarray

    @property
    def frame_count(self) -> int:
        return self.parts.shape[0]

    def copy(self) -> Frames2D:
        """An independent copy, keeping the parts' points-major memory layout."""
        xy = np.array(self.parts.transpose(3, 1, 2, 0))
        return Frames2D(
            xy.transpose(3, 1, 2, 0),
            self.head_center.copy(),
            self.head_radius.copy(),
            self.eyes.copy(),
            self.drawn.copy(),
        )


@dataclass(frozen=True)
class KeyArrays:
    """Keys stacked as arrays, in frame order: frames (K,), parts (K, 5, 5, 2), drawn (K, 5),
    head_center (K, 2), head_radius (K,), eyes (K, 2), depth (K, 5, 4); easing (K,) int8,
    the index into EASINGS of each key's easing or EASE_DEFAULT; facing (K,) yaw in degrees,
    NaN where the key leaves it to the guess."""

    frames: np.ndarray
    parts: np.ndarray
    drawn: np.ndarray
    head_center: np.ndarray
    head_radius: np.ndarray
    eyes: np.ndarray
    depth: np.ndarray
    easing: np.ndarray | None = None
    facing: np.ndarray | None = None

    @staticmethod
    def from_keys(keys: Mapping[int, Pose]) -> KeyArrays:
        frames = np.array(sorted(keys), dtype=int)
        poses = [keys[int(f)] for f in frames]
        if not poses:
            return KeyArrays(
                frames,
                np.zeros((0, N_PARTS, N_POINTS, 2)),
                np.zeros((0, N_PARTS), bool),
                np.zeros((0, 2)),
                np.zeros(0),
                np.zeros((0, 2)),
                np.zeros((0, N_PARTS, N_POINTS - 1), np.int8),
            )
        return KeyArrays(
            frames,
            np.stack([p.parts for p in poses]),
            np.stack([p.drawn for p in poses]),
            np.stack([p.head_center for p in poses]),
            np.array([p.head_radius for p in poses]),
            np.stack([p.eyes for p in poses]),
            np.stack([p.depth for p in poses]),
            np.array(
                [EASE_DEFAULT if p.easing is None else EASINGS.index(p.easing) for p in poses],
                np.int8,
            ),
            np.array([np.nan if p.facing is None else p.facing for p in poses]),
        )

    def take(self, index: slice | np.ndarray) -> KeyArrays:
        """The keys at `index` (a slice: views, not copies; or an array of key numbers, in
        the order given)."""
        return KeyArrays(
            self.frames[index],
            self.parts[index],
            self.drawn[index],
            self.head_center[index],
            self.head_radius[index],
            self.eyes[index],
            self.depth[index],
            None if self.easing is None else self.easing[index],
            None if self.facing is None else self.facing[index],
        )

    def replaced(self, keys: Mapping[int, Pose], changed: Iterable[int]) -> KeyArrays | None:
        """These arrays with the keys at `changed` frames re-read from `keys` (an edit of
        existing keys: a copy of each array with those rows replaced, instead of stacking
        every key again); None when `keys` has other frames than these arrays."""
        if len(keys) != len(self.frames) or keys.keys() != set(self.frames.tolist()):
            return None
        rows = np.searchsorted(self.frames, sorted({int(f) for f in changed}))
        if np.any(rows >= len(self.frames)):
            return None
        fresh = KeyArrays.from_keys({int(self.frames[r]): keys[int(self.frames[r])] for r in rows})
        if not np.array_equal(fresh.frames, self.frames[rows]):
            return None
        out = {}
        for name in KeyArrays.__dataclass_fields__:
            old, new = getattr(self, name), getattr(fresh, name)
            if old is None or new is None:  # arrays made without easing or facing
                return None
            if name == "frames":  # the same frames (checked above): shared, so that what
                out[name] = old  # is cached per key frames (the facing's features) stays
                continue
            merged = old.copy()
            merged[rows] = new
            out[name] = merged
        return KeyArrays(**out)


def cyclic_keys(ka: KeyArrays, start: int, end: int) -> KeyArrays | None:
    """The keys inside the frames [start, end], repeated with the loop's period
    (end - start + 1) as two extra keys either side, so that the in-betweens of a looped range
    are cyclic: after its last key the motion flows into the first key's pose as it will be
    at the loop's start again, with no pop at the seam. None with fewer than two keys inside
    (one key is a still pose; no keys leave the range as it is)."""
    inside = np.nonzero((ka.frames >= start) & (ka.frames <= end))[0]
    if len(inside) < 2:
        return None
    period = end - start + 1
    ghosts = min(2, len(inside))
    order = np.concatenate([inside[-ghosts:], inside, inside[:ghosts]])
    shift = np.concatenate(
        [np.full(ghosts, -period), np.zeros(len(inside), int), np.full(ghosts, period)]
    )

    taken = ka.take(order)
    return replace(taken, frames=taken.frames + shift)


# -- one-dimensional interpolators over key frames, vectorised over channels -----------------
def _hold_range(x: np.ndarray, frames: np.ndarray) -> np.ndarray:
    return np.clip(frames, x[0], x[-1]).astype(float)


def interp_linear(x: np.ndarray, y: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Piecewise-linear through (x (K,), y (K, ...)) at frames (F,), holding outside."""
    if len(x) == 1:
        return np.broadcast_to(y[0], (len(frames),) + y.shape[1:]).copy()
    f = _hold_range(x, frames)
    i = np.clip(np.searchsorted(x, f, side="right") - 1, 0, len(x) - 2)
    t = ((f - x[i]) / (x[i + 1] - x[i])).reshape((-1,) + (1,) * (y.ndim - 1))
    return y[i] * (1.0 - t) + y[i + 1] * t


def interp_pchip(x: np.ndarray, y: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Shape-preserving cubic (PCHIP) through the keys, holding outside them."""
    if len(x) < 3:
        return interp_linear(x, y, frames)
    return pchip_rows(x, y.reshape(len(x), -1).T, frames).T.reshape((len(frames),) + y.shape[1:])


def pchip_rows(x: np.ndarray, rows: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """PCHIP of channel rows (C, K) at frames (F,) -> (C, F), each row contiguous."""
    from scipy.interpolate import PchipInterpolator

    # subnormal inputs (eyes at 5e-324) make scipy's slopes overflow harmlessly
    with np.errstate(over="ignore", divide="ignore", under="ignore"):
        return PchipInterpolator(x, rows, axis=1, extrapolate=False)(_hold_range(x, frames))


def interp_bspline(x: np.ndarray, y: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """The original StickAnimator curve: a midpoint is inserted between consecutive keys and a
    clamped cubic B-spline is run over keys and midpoints as control points. Frames map to the
    curve's parameter piecewise-linearly through each control point's Greville abscissa, which
    resamples the curve where keys are unevenly spaced. It approximates: it misses inner keys."""
    if len(x) == 1:
        return interp_linear(x, y, frames)
    from scipy.interpolate import BSpline

    mids = 0.5 * (y[:-1] + y[1:])
    ctrl = np.empty((2 * len(x) - 1,) + y.shape[1:])
    ctrl[0::2], ctrl[1::2] = y, mids
    ctrl_x = np.empty(2 * len(x) - 1)
    ctrl_x[0::2], ctrl_x[1::2] = x, 0.5 * (x[:-1] + x[1:])
    n = len(ctrl)
    k = min(3, n - 1)
    inner = np.arange(1, n - k) / (n - k)
    knots = np.concatenate([np.zeros(k + 1), inner, np.ones(k + 1)])
    greville = np.array([knots[j + 1 : j + k + 1].mean() for j in range(n)])
    u = np.interp(_hold_range(x, frames), ctrl_x, greville)
    flat = ctrl.reshape(n, -1)
    return BSpline(knots, flat, k, axis=0)(u).reshape((len(frames),) + y.shape[1:])


_INTERPOLATORS = {"spline": interp_pchip, "linear": interp_linear, "bspline": interp_bspline}


def eased(interp, key_frames: np.ndarray, easing: np.ndarray | None):
    """`interp` with each key's own easing applied to the motion leaving it: for frames
    between key i and key i+1 (of the keys passed to the interpolator) whose key i has an
    easing, the value is `linear`, `smooth` (smoothstep: at rest at both keys), `hold`
    (key i's value) or `spline` (PCHIP) between the two keys' values instead. Keys are still
    met exactly, and in rig space lengths stay between their keys'. key_frames (K,) and
    easing (K,) are the whole key set's; the interpolator may be called with a subset."""
    if easing is None or not (easing != EASE_DEFAULT).any():
        return interp
    key_frames = np.asarray(key_frames, dtype=float)
    smooth, hold, spline = (EASINGS.index(n) for n in ("smooth", "hold", "spline"))

    def interp_eased(x: np.ndarray, y: np.ndarray, frames: np.ndarray) -> np.ndarray:
        out = interp(x, y, frames)
        if len(x) < 2:
            return out
        codes = easing[np.searchsorted(key_frames, x)]
        f = _hold_range(x, frames)
        i = np.clip(np.searchsorted(x, f, side="right") - 1, 0, len(x) - 2)
        code = codes[i]
        own = (code != EASE_DEFAULT) & (f < x[-1])
        if not own.any():
            return out
        shape = (-1,) + (1,) * (y.ndim - 1)
        t = (f - x[i]) / (x[i + 1] - x[i])
        w = np.where(code == smooth, t * t * (3.0 - 2.0 * t), np.where(code == hold, 0.0, t))
        eased_values = y[i] * (1.0 - w.reshape(shape)) + y[i + 1] * w.reshape(shape)
        if (own & (code == spline)).any():
            pchip = out if interp is interp_pchip else interp_pchip(x, y, frames)
            eased_values = np.where((code == spline).reshape(shape), pchip, eased_values)
        return np.where(own.reshape(shape), eased_values, out)

    return interp_eased


# -- rig space ---------------------------------------------------------------------------------
def rig_from_points(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment angles and lengths of parts (..., 5, 2) -> angles (..., 4), lengths (..., 4)."""
    seg = np.diff(points, axis=-2)
    return np.arctan2(seg[..., 1], seg[..., 0]), np.linalg.norm(seg, axis=-1)


def points_from_rig(root: np.ndarray, angles: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Inverse of rig_from_points: root (..., 2), angles (..., 4), lengths (..., 4) -> (..., 5, 2)."""
    # computed points-major, (5, 2, ...), so each step works on whole contiguous blocks
    a = np.moveaxis(angles, -1, 0)
    n = np.moveaxis(lengths, -1, 0)
    out = np.empty((N_POINTS, 2) + angles.shape[:-1])
    out[0] = np.moveaxis(np.broadcast_to(root, angles.shape[:-1] + (2,)), -1, 0)
    np.cumsum(np.cos(a) * n, axis=0, out=out[1:, 0])
    np.cumsum(np.sin(a) * n, axis=0, out=out[1:, 1])
    out[1:] += out[:1]
    return np.moveaxis(out, (0, 1), (-2, -1))


def _short_way(angles: np.ndarray) -> np.ndarray:
    """Unwrap key angles (K, S) over time so each step between keys is at most half a turn."""
    return np.unwrap(angles, axis=0)


def _interp_grouped(
    interp, x: np.ndarray, blocks: list[tuple[np.ndarray, np.ndarray]], frames: np.ndarray
) -> list[np.ndarray]:
    """Interpolate several channel blocks (mask (K,), values (k, C)) with one call per distinct
    key mask: every part of complete keys shares one spline evaluation."""
    out: list[np.ndarray | None] = [None] * len(blocks)
    groups: dict[bytes, list[int]] = {}
    for i, (mask, _) in enumerate(blocks):
        groups.setdefault(mask.tobytes(), []).append(i)
    for members in groups.values():
        mask = blocks[members[0]][0]
        widths = [blocks[i][1].shape[1] for i in members]
        values = interp(x[mask], np.concatenate([blocks[i][1] for i in members], axis=1), frames)
        for i, part in zip(members, np.split(values, np.cumsum(widths)[:-1], axis=1), strict=True):
            out[i] = part
    return out  # type: ignore[return-value]


def _torso_at(ka: KeyArrays, interp, frames: np.ndarray) -> np.ndarray:
    """The spline torso (n, 5, 2) at `frames` from the keys that have one."""
    t = PART_INDEX["torso"]
    have = ka.drawn[:, t]
    tp = ka.parts[have, t]
    ang, length = rig_from_points(tp)
    x = ka.frames[have].astype(float)
    rel = points_from_rig(
        np.zeros((len(frames), 2)), interp(x, _short_way(ang), frames), interp(x, length, frames)
    )
    return rel - rel[:, PELVIS : PELVIS + 1] + interp(x, tp[:, PELVIS], frames)[:, None, :]


def _cumulative(ch: np.ndarray, c: int) -> np.ndarray:
    """(5, F) one coordinate (c = 0 for x, 1 for y) of a part's points relative to its point
    0, from its channel rows ch (10, F): angles in rows 2..5, lengths in rows 6..9."""
    trig = np.cos if c == 0 else np.sin
    step = trig(ch[2:6]) * ch[6:10]
    out = np.empty((N_POINTS, ch.shape[1]))
    out[0] = 0.0
    for k in range(N_POINTS - 1):  # row adds: a cumsum over axis 0 is slower here
        np.add(out[k], step[k], out=out[k + 1])
    return out


def _spline_channels(
    ka: KeyArrays, p: int, torso_k: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Rig-space channels of part p at the keys that have it: (mask (K,), (k, 10)) with the
    root (the torso's pelvis, or a limb's offset from its torso joint), 4 angles, 4 lengths."""
    have = ka.drawn[:, p]
    pts = ka.parts[have, p]
    ang, length = rig_from_points(pts)
    if p == PART_INDEX["torso"]:
        root = pts[:, PELVIS]
    else:
        anchor = torso_k[have, ATTACH_POINT[PART_NAMES[p]]] if torso_k is not None else 0.0
        root = pts[:, 0] - anchor
    return have, np.concatenate([root, _short_way(ang), length], axis=1)


def evaluate_limb(
    ka: KeyArrays, p: int, frames: np.ndarray, mode: str, anchor: np.ndarray
) -> np.ndarray:
    """One limb (n, 5, 2) at `frames`, hanging from `anchor` (n, 2), the torso joint already
    evaluated there: the fast path for an edit that touched only this limb. Every key must
    have a torso (in `spline`) and the limb; `bspline` is global, use `evaluate`."""
    interp = eased(_INTERPOLATORS[mode], ka.frames, ka.easing)
    frames = np.asarray(frames, dtype=int).reshape(-1)
    x = ka.frames.astype(float)
    if mode != "spline":
        return interp(x, ka.parts[:, p], frames)
    _, channels = _spline_channels(ka, p, ka.parts[:, PART_INDEX["torso"]])
    # as `evaluate` places a limb, on rows of frames: the same sums, and no strided steps
    ch = np.ascontiguousarray(interp(x, channels, frames).T)  # (10, F)
    anchor = np.asarray(anchor, dtype=float)
    xy = np.empty((2, N_POINTS, len(frames)))
    for c in (0, 1):
        xy[c] = _cumulative(ch, c) + (anchor[:, c] + ch[c])
    return xy.transpose(2, 1, 0)


def evaluate_torso(ka: KeyArrays, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The spline torso (n, 5, 2) and head centre (n, 2) at `frames`: the fast path for an
    edit that touched only the torso (limbs hang from it and move with it rigidly). Every key
    must be complete."""
    frames = np.asarray(frames, dtype=int).reshape(-1)
    t = PART_INDEX["torso"]
    _, channels = _spline_channels(ka, t, None)
    head = ka.head_center - ka.parts[:, t, 0]
    interp = eased(interp_pchip, ka.frames, ka.easing)
    v = interp(ka.frames.astype(float), np.concatenate([channels, head], axis=1), frames)
    ch = np.ascontiguousarray(v.T)
    torso = np.empty((2, N_POINTS, len(frames)))
    for c in (0, 1):
        pts = _cumulative(ch, c)
        torso[c] = pts - pts[PELVIS] + ch[c]
    torso = torso.transpose(2, 1, 0)
    return torso, v[:, 10:12] + torso[:, 0]


def evaluate(keys: Mapping[int, Pose] | KeyArrays, frames, mode: str = "spline") -> Frames2D:
    """The pose at each of `frames` (F,) int. Keys are exact in `spline` and `linear`; before
    the first key and after the last the pose holds; with no keys, the default head alone."""
    if mode not in _INTERPOLATORS:
        raise ValueError(f"interpolation must be one of {', '.join(MODES)}, got {mode!r}")
    ka = keys if isinstance(keys, KeyArrays) else KeyArrays.from_keys(keys)
    frames = np.asarray(frames, dtype=int).reshape(-1)
    count = len(frames)
    # points-major storage, (xy, part, point, frame); `parts` is its (F, 5, 5, 2) view
    xy = np.empty((2, N_PARTS, N_POINTS, count))
    parts = xy.transpose(3, 1, 2, 0)
    drawn = np.zeros((count, N_PARTS), bool)
    xy[:, ~ka.drawn.any(axis=0)] = np.nan  # parts no key has; the others are all written below
    if len(ka.frames) == 0:
        empty = Pose()
        return Frames2D(
            parts,
            np.broadcast_to(empty.head_center, (count, 2)).copy(),
            np.full(count, empty.head_radius),
            np.zeros((count, 2)),
            drawn,
        )
    interp = eased(_INTERPOLATORS[mode], ka.frames, ka.easing)
    x = ka.frames.astype(float)
    all_keys = np.ones(len(x), bool)
    present = [p for p in range(N_PARTS) if ka.drawn[:, p].any()]
    drawn[:, present] = True
    t = PART_INDEX["torso"]
    has_torso = t in present
    blocks: list[tuple[np.ndarray, np.ndarray]] = []
    if mode != "spline":
        # the points themselves, each part over the keys that have it
        for p in present:
            have = ka.drawn[:, p]
            blocks.append((have, ka.parts[have, p].reshape(int(have.sum()), -1)))
        head = ka.head_center
    else:
        torso_k = ka.parts[:, t]
        if has_torso and not ka.drawn[:, t].all():
            # keys without a torso: measure their limbs and head against the spline torso
            torso_k = np.where(
                ka.drawn[:, t, None, None], torso_k, _torso_at(ka, interp, ka.frames)
            )
        for p in present:
            blocks.append(_spline_channels(ka, p, torso_k if has_torso else None))
        head = ka.head_center - torso_k[:, 0] if has_torso else ka.head_center
    blocks.append((all_keys, np.column_stack([head, ka.head_radius, ka.eyes])))
    values = _interp_grouped(interp, x, blocks, frames)
    head_v = values.pop()
    if mode != "spline":
        for p, v in zip(present, values, strict=True):
            xy[:, p] = v.reshape(count, N_POINTS, 2).transpose(2, 1, 0)
        head_center = head_v[:, :2]
    else:
        # every part's shape from its angles and lengths, computed on rows of frames, then
        # placed: the torso by its pelvis, each limb at its torso joint plus its offset
        rows = {
            p: np.ascontiguousarray(v.T) for p, v in zip(present, values, strict=True)
        }  # (10, F)
        if has_torso:
            ch = rows[t]
            for c in (0, 1):
                pts = _cumulative(ch, c)
                xy[c, t] = pts - pts[PELVIS] + ch[c]
        for p in present:
            if p != t:
                ch = rows[p]
                attach = ATTACH_POINT[PART_NAMES[p]]
                for c in (0, 1):
                    anchor = xy[c, t, attach] if has_torso else 0.0
                    xy[c, p] = _cumulative(ch, c) + (anchor + ch[c])
        head_center = head_v[:, :2] + (parts[:, t, 0] if has_torso else 0.0)
    return Frames2D(parts, head_center, head_v[:, 2], np.clip(head_v[:, 3:5], -1.0, 1.0), drawn)
