"""Evaluation as a cached function of the keys: every frame in 2D and 3D.

`Evaluator` computes all frames once, vectorised, and after an edit re-evaluates only the frames
the changed keys can influence (PCHIP is local: a key moves the curve from two keys before it to
two keys after), re-lifting them with the same true lengths unless those changed.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from .interpolate import Frames2D, KeyArrays, evaluate
from .lift import Measure, bone_signs_at_keys, lift_parts, measure, signs_over_time, true_lengths
from .pose import Pose


class Evaluator:
    """Frames of an animation, cached. Keys are a mapping frame -> Pose."""

    def __init__(
        self,
        keys: Mapping[int, Pose],
        frame_count: int,
        mode: str = "spline",
        proportions: str = "adult",
    ) -> None:
        self._keys = dict(keys)
        self._frame_count = int(frame_count)
        self._mode = mode
        self._proportions = proportions
        self._frames2d: Frames2D | None = None
        self._stick3d: np.ndarray | None = None
        self._measure: Measure | None = None
        self._lengths: np.ndarray | None = None

    # -- options -----------------------------------------------------------------------------
    @property
    def frame_count(self) -> int:
        return self._frame_count

    @property
    def keys(self) -> dict[int, Pose]:
        return dict(self._keys)

    def set_options(
        self,
        frame_count: int | None = None,
        mode: str | None = None,
        proportions: str | None = None,
    ) -> None:
        if frame_count is not None:
            self._frame_count = int(frame_count)
        if mode is not None:
            self._mode = mode
        if proportions is not None:
            self._proportions = proportions
        self._invalidate()

    def _invalidate(self) -> None:
        self._frames2d = self._stick3d = self._measure = self._lengths = None

    def set_keys(
        self, keys: Mapping[int, Pose], changed_frames: Iterable[int] | None = None
    ) -> None:
        """Replace the keys. With `changed_frames` (the frames of keys added, removed or edited),
        only the frames they influence are re-evaluated."""
        old = self._keys
        self._keys = dict(keys)
        if changed_frames is None or self._frames2d is None or self._mode == "bspline":
            # the B-spline is global in its control points: recompute it all
            self._invalidate()
            return
        changed = sorted(set(int(f) for f in changed_frames))
        if not changed:
            return
        all_frames = sorted(set(old) | set(self._keys))
        lo, hi = self._influence(all_frames, changed)
        self._update_range(lo, hi, self._window(all_frames, lo, hi))

    def _influence(self, all_frames: list[int], changed: list[int]) -> tuple[int, int]:
        """[lo, hi) frames a change at `changed` can affect: two keys either side (PCHIP's
        slopes use each key's neighbours), or the whole held start/end."""
        idx = np.searchsorted(all_frames, changed)
        lo_i, hi_i = int(idx.min()) - 2, int(np.searchsorted(all_frames, changed[-1])) + 2
        lo = all_frames[lo_i] if lo_i >= 0 else 0
        hi = all_frames[hi_i] + 1 if hi_i < len(all_frames) else self._frame_count
        return max(lo, 0), min(hi, self._frame_count)

    def _window(self, all_frames: list[int], lo: int, hi: int) -> KeyArrays:
        """The keys that decide frames [lo, hi): those inside plus one either side (PCHIP's
        slope at a key uses its two neighbours). Only when every key is complete; a part
        missing from some keys has its own key sequence, so then all keys are used."""
        if not all(p.is_complete for p in self._keys.values()):
            return self._key_arrays()
        frames = [f for f in self._keys]
        frames.sort()
        a = max(int(np.searchsorted(frames, lo, side="right")) - 2, 0)
        b = int(np.searchsorted(frames, hi - 1, side="left")) + 2
        return KeyArrays.from_keys({f: self._keys[f] for f in frames[a : b + 1]})

    # -- evaluation --------------------------------------------------------------------------
    def _key_arrays(self) -> KeyArrays:
        return KeyArrays.from_keys(self._keys)

    @property
    def frames2d(self) -> Frames2D:
        if self._frames2d is None:
            self._frames2d = evaluate(self._key_arrays(), np.arange(self._frame_count), self._mode)
        return self._frames2d

    def _update_range(self, lo: int, hi: int, ka: KeyArrays) -> None:
        if hi <= lo:
            return
        frames = np.arange(lo, hi)
        new = evaluate(ka, frames, self._mode)
        f2d = self.frames2d
        for name in ("parts", "head_center", "head_radius", "eyes", "drawn"):
            getattr(f2d, name)[lo:hi] = getattr(new, name)
        if self._stick3d is None or self._measure is None:
            return
        m_new = measure(new.parts, self._proportions)
        m = self._measure
        m.lengths[lo:hi], m.split[lo:hi], m.arc[lo:hi] = m_new.lengths, m_new.split, m_new.arc
        lengths = true_lengths(m.lengths, self._proportions)
        if not np.allclose(lengths, self._lengths, rtol=1e-12, atol=1e-12, equal_nan=True):
            self._stick3d = None  # the scale moved: every depth changes
            return
        self._stick3d[lo:hi] = self._lift(new.parts, frames, m_new, ka)

    def _lift(self, parts: np.ndarray, frames: np.ndarray, m: Measure, ka: KeyArrays) -> np.ndarray:
        assert self._measure is not None and self._lengths is not None
        full = self._measure
        at = np.clip(ka.frames, 0, self._frame_count - 1)
        key_signs = bone_signs_at_keys(ka.depth, full.split[at], full.arc[at])
        with np.errstate(invalid="ignore"):
            abs_dz = np.sqrt(np.maximum(self._lengths**2 - m.lengths**2, 0.0))
        signs = signs_over_time(frames, ka.frames, key_signs, abs_dz)
        return lift_parts(parts, m, self._lengths, signs)

    @property
    def true_lengths(self) -> np.ndarray:
        """(10,) the bone lengths used for lifting, in canvas units (proportions.BONE_NAMES)."""
        self.stick3d  # noqa: B018  (computes the lengths)
        assert self._lengths is not None
        return self._lengths

    @property
    def stick3d(self) -> np.ndarray:
        """(F, 5, 5, 3) every frame lifted to 3D, canvas units, +z toward the viewer."""
        if self._stick3d is None:
            f2d = self.frames2d
            self._measure = measure(f2d.parts, self._proportions)
            self._lengths = true_lengths(self._measure.lengths, self._proportions)
            frames = np.arange(self._frame_count)
            self._stick3d = self._lift(f2d.parts, frames, self._measure, self._key_arrays())
        return self._stick3d

    def pose_at(self, frame: int) -> Pose:
        """The key at `frame`, else the in-between as a Pose (depth flags 0)."""
        frame = int(frame)
        if frame in self._keys:
            return self._keys[frame]
        f = self.frames2d
        i = int(np.clip(frame, 0, self._frame_count - 1))
        return Pose(
            head_center=f.head_center[i],
            head_radius=float(f.head_radius[i]),
            eyes=f.eyes[i],
            parts=f.parts[i],
        )

    def stick3d_at(self, frame: int) -> np.ndarray:
        """(5, 5, 3) the lifted pose at `frame` (clamped to the animation)."""
        return self.stick3d[int(np.clip(frame, 0, self._frame_count - 1))]
