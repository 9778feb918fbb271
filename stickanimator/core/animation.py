"""Evaluation as a cached function of the keys: every frame in 2D and 3D.

`Evaluator` computes all frames once, vectorised, and after an edit re-evaluates only the frames
the changed keys can influence (PCHIP is local: a key moves the curve from two keys before it to
two keys after it); only the limb that changed when the edit touched one limb (unless it
turned the key, its facing or its turn round: `facing.FacingTrack.moved`), and only the
torso and head (carrying the limbs along rigidly) when it touched the torso. The true bone
lengths for lifting depend on every frame; they are kept as per-block maxima so a local edit
updates them without a pass over the whole animation, and when one changes only the bones it
touches are re-lifted. tests/core/test_interpolate.py checks every path against a fresh
evaluation.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from .anatomy import LIMB_ATTACH, LIMB_INDICES, TORSO, bone_columns
from .facing import FacingTrack
from .interpolate import (
    Frames2D,
    KeyArrays,
    cyclic_keys,
    evaluate,
    evaluate_limb,
    evaluate_torso,
)
from .lift import (
    Measure,
    bent_shares,
    bone_signs_at_keys,
    depth_noise,
    drawing_noise,
    lift_parts,
    limb_depths,
    measure,
    measure_limbs,
    signed_depths,
    solve_lengths,
    torso_depths,
    torso_rows,
)
from .pose import ATTACH_POINT, PART_INDEX, PART_NAMES, Pose
from .proportions import upper_fraction

#: Frames per block of the running maxima of drawn bone lengths.
_BLOCK = 256
#: True lengths (10,) and each bone's depth noise (10,) (lift.solve_lengths, lift.depth_noise).
_Solved = tuple[np.ndarray, np.ndarray]


def edit_kind(
    old: Mapping[int, Pose], new: Mapping[int, Pose], changed: list[int], mode: str
) -> int | None:
    """What an edit of existing keys at `changed` touched, when it allows a fast path:
    a limb's index when only that limb's points moved, 0 when only the torso moved in
    `spline` mode (limbs then move only with their torso joint, rigidly), else None. (An edit
    that turns its key, e.g. a limb moved to the other side turning the figure round, which
    flips every bone's guess, is sent off the fast paths before: `FacingTrack.moved`.)"""
    found: set[int] = set()
    for f in changed:
        a, b = old.get(f), new.get(f)
        if a is None or b is None:
            return None
        if not (
            np.array_equal(a.head_radius, b.head_radius)
            and np.array_equal(a.eyes, b.eyes)
            and np.array_equal(a.depth, b.depth)
        ):
            return None
        diff = ~np.all(a.parts == b.parts, axis=(1, 2))
        if diff[0]:
            # limbs that moved exactly with their torso joint count as unchanged
            move = b.parts[0] - a.parts[0]
            for limb, attach in ATTACH_POINT.items():
                i = PART_INDEX[limb]
                if diff[i] and np.allclose(
                    b.parts[i] - a.parts[i], move[attach], rtol=0, atol=1e-9
                ):
                    diff[i] = False
        found.update(np.nonzero(diff)[0].tolist())
        if not np.array_equal(a.head_center, b.head_center) and found != {0}:
            return None
    if len(found) != 1:
        return None
    kind = found.pop()
    return None if kind == 0 and mode != "spline" else kind


def _differ(new: np.ndarray, old: np.ndarray) -> np.ndarray:
    """~np.isclose(new, old, rtol=1e-12, atol=1e-12, equal_nan=True), without its cost on the
    ten lengths an edit compares."""
    with np.errstate(invalid="ignore"):
        same = (np.abs(new - old) <= 1e-12 + 1e-12 * np.abs(old)) | (new == old)
    return ~(same | (np.isnan(new) & np.isnan(old)))


def copied_measure(m: Measure) -> Measure:
    """A copy of a Measure in the same frames-last memory layout."""
    return Measure(
        np.array(m.lengths.T).T,
        np.array(m.split.T).T,
        np.array(m.arc.transpose(1, 2, 0)).transpose(2, 0, 1),
        m.noise,
    )


def noise_moved(m: Measure | None, ka: KeyArrays) -> bool:
    """Whether the keys' drawing noise is no longer the one frames were measured with (each
    frame's limbs then read straight or bent anew: lift.straight_tolerance)."""
    return m is not None and drawing_noise(ka.parts) != m.noise


def influence(all_frames: list[int], changed: list[int], frame_count: int) -> tuple[int, int]:
    """[lo, hi) frames of `frame_count` a change of the keys at `changed` (of `all_frames`, the
    keys' frames before and after it) can affect: two keys either side (PCHIP's slopes use
    each key's neighbours), or the whole held start/end."""
    lo_i = int(np.searchsorted(all_frames, changed[0])) - 2
    hi_i = int(np.searchsorted(all_frames, changed[-1])) + 2
    lo = all_frames[lo_i] if lo_i >= 0 else 0
    hi = all_frames[hi_i] + 1 if hi_i < len(all_frames) else frame_count
    return max(lo, 0), min(hi, frame_count)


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
        self._incomplete = {f for f, p in self._keys.items() if not p.is_complete}
        self._frame_count = max(int(frame_count), 1)
        self._mode = mode
        self._proportions = proportions
        self._cycle: tuple[int, int] | None = None
        self._invalidate()

    def copy(self) -> Evaluator:
        """An independent evaluator with the same keys and the same caches (copied, so edits
        of either leave the other alone): a scratch copy for a drag preview costs a few
        array copies instead of evaluating every frame again."""
        other = Evaluator.__new__(Evaluator)
        other.__dict__.update(self.__dict__)
        other._keys = dict(self._keys)
        other._incomplete = set(self._incomplete)
        other._frames2d = None if self._frames2d is None else self._frames2d.copy()
        if self._stick3d is not None:
            other._stick3d = np.array(self._stick3d.transpose(3, 1, 2, 0)).transpose(3, 1, 2, 0)
        other._measure = None if self._measure is None else copied_measure(self._measure)
        other._facings = self._facings.copy()
        for name in ("_lengths", "_block_max", "_depth_noise"):
            value = getattr(self, name)
            setattr(other, name, None if value is None else value.copy())
        return other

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
            self._frame_count = max(int(frame_count), 1)
        if mode is not None:
            self._mode = mode
        if proportions is not None:
            self._proportions = proportions
        self._invalidate()

    @property
    def cycle(self) -> tuple[int, int] | None:
        """The looped range [start, end] whose in-betweens are cyclic, or None."""
        return self._cycle

    def set_cycle(self, cycle: tuple[int, int] | None) -> None:
        """In-betweens of frames [start, end] cyclic (a looped range: `cyclic_keys`), or None."""
        if cycle is not None:
            start, end = int(cycle[0]), int(cycle[1])
            if not 0 <= start < end:
                raise ValueError(f"a looped range needs 0 <= start < end, got {cycle}")
            cycle = (start, end)
        if cycle != self._cycle:
            self._cycle = cycle
            self._invalidate()

    def _cycle_range(self) -> tuple[int, int] | None:
        """[lo, hi) frames the cycle rewrites, clipped to the animation; None without one."""
        if self._cycle is None:
            return None
        lo, hi = self._cycle[0], min(self._cycle[1] + 1, self._frame_count)
        return (lo, hi) if lo < hi else None

    def _invalidate(self) -> None:
        self._frames2d: Frames2D | None = None
        self._key_arrays: KeyArrays | None = None
        self._facings = FacingTrack()
        self._invalidate_3d()

    @property
    def key_arrays(self) -> KeyArrays:
        """The keys stacked as arrays (cached until the keys change)."""
        if self._key_arrays is None:
            self._key_arrays = KeyArrays.from_keys(self._keys)
        return self._key_arrays

    def _invalidate_3d(self) -> None:
        self._stick3d: np.ndarray | None = None
        self._measure: Measure | None = None
        self._lengths: np.ndarray | None = None
        self._block_max: np.ndarray | None = None
        self._depth_noise = np.zeros(10)  # each bone's, with the lengths (lift.depth_noise)

    def set_keys(
        self, keys: Mapping[int, Pose], changed_frames: Iterable[int] | None = None
    ) -> None:
        """Replace the keys. With `changed_frames` (the frames of keys added, removed or edited),
        only the frames they influence are re-evaluated."""
        old = self._keys
        self._keys = dict(keys)
        arrays = self._key_arrays
        self._key_arrays = None
        if arrays is not None and changed_frames is not None:
            changed_frames = list(changed_frames)
            self._key_arrays = arrays.replaced(self._keys, changed_frames)
        old_facing = self._facings.known()  # what the keys were lifted with
        self._facings.clear(changed_frames)  # keeps the untouched keys' features
        if changed_frames is None:
            self._incomplete = {f for f, p in self._keys.items() if not p.is_complete}
        else:  # only the named keys can have changed: keep the rest of the bookkeeping
            for f in changed_frames:
                pose = self._keys.get(int(f))
                if pose is None or pose.is_complete:
                    self._incomplete.discard(int(f))
                else:
                    self._incomplete.add(int(f))
        if (
            changed_frames is None
            or self._frames2d is None
            or self._mode == "bspline"  # global in its control points
            # a part missing from some keys has its own, sparser sequence of keys, which an
            # edit reaches further into: recompute, now or when the edit completes a key
            or self._incomplete
            or any(int(f) in old and not old[int(f)].is_complete for f in changed_frames)
            or noise_moved(self._measure, self.key_arrays)  # every frame reads its limbs anew
        ):
            self._invalidate()
            return
        changed = sorted({int(f) for f in changed_frames})
        if not changed:
            return
        others, own = self._facings.moved(old_facing, self.key_arrays, changed)
        if others:
            self._invalidate()  # another key (of the edited one's run) turned with it
            return
        all_frames = sorted(set(old) | set(self._keys))
        lo, hi = influence(all_frames, changed, self._frame_count)
        if hi <= lo:
            return
        window = self._window(lo, hi)
        # the edited key turned (its turn or yaw): every bone's guess there changes
        kind = None if own else edit_kind(old, self._keys, changed, self._mode)
        if kind == 0:
            self._update_torso(lo, hi, window)
        elif kind is not None:
            self._update_limb(kind, lo, hi, window)
        else:
            self._update_range(lo, hi, window)
        span = self._cycle_range()
        if span is not None and self._cycle is not None and lo < span[1] and hi > span[0]:
            # the keys inside a loop shape all of it (its ends see each other)
            looped = cyclic_keys(self.key_arrays, *self._cycle)
            self._update_range(*span, self.key_arrays, evaluate_from=looped)

    def _window(self, lo: int, hi: int) -> KeyArrays:
        """The keys that decide frames [lo, hi): those inside plus two either side (every key
        is complete here)."""
        ka = self.key_arrays
        a = max(int(np.searchsorted(ka.frames, lo, side="right")) - 2, 0)
        b = int(np.searchsorted(ka.frames, hi - 1, side="left")) + 2
        return ka.take(slice(a, b + 1))

    # -- evaluation --------------------------------------------------------------------------
    @property
    def frames2d(self) -> Frames2D:
        if self._frames2d is None:
            f2d = evaluate(self.key_arrays, np.arange(self._frame_count), self._mode)
            span, cycle = self._cycle_range(), self._cycle
            looped = None if cycle is None else cyclic_keys(self.key_arrays, *cycle)
            if span is not None and looped is not None:
                new = evaluate(looped, np.arange(*span), self._mode)
                for name in ("parts", "head_center", "head_radius", "eyes", "drawn"):
                    getattr(f2d, name)[span[0] : span[1]] = getattr(new, name)
            self._frames2d = f2d
        return self._frames2d

    @property
    def stick3d(self) -> np.ndarray:
        """(F, 5, 5, 3) every frame lifted to 3D, canvas units, +z toward the viewer."""
        if self._stick3d is None:
            f2d, frames, ka = self.frames2d, np.arange(self._frame_count), self.key_arrays
            self._measure = measure(f2d.parts, self._proportions, drawing_noise(ka.parts))
            self._lengths, self._depth_noise = self._lengths_from_blocks(full=True)
            self._stick3d = self._lift(f2d.parts, frames, self._measure, ka)
        return self._stick3d

    @property
    def true_lengths(self) -> np.ndarray:
        """(10,) the bone lengths used for lifting, in canvas units (proportions.BONE_NAMES)."""
        self.stick3d  # noqa: B018  (computes the lengths)
        assert self._lengths is not None
        return self._lengths

    @property
    def depth_noise(self) -> np.ndarray:
        """(10,) the noise each bone's depth is read with (lift.depth_noise, lift.readings)."""
        self.stick3d  # noqa: B018  (computes it with the lengths)
        return self._depth_noise

    def _lengths_from_blocks(self, full: bool = False, lo: int = 0, hi: int = 0) -> _Solved:
        """True lengths and each bone's depth noise (lift.depth_noise) from running maxima per
        block of frames; `full` rebuilds every block, else only the blocks overlapping [lo, hi)."""
        assert self._measure is not None
        lengths = self._measure.lengths
        n_blocks = -(-self._frame_count // _BLOCK)
        if full or self._block_max is None:
            padded = np.full((n_blocks * _BLOCK, lengths.shape[1]), np.nan)
            padded[: len(lengths)] = lengths
            self._block_max = np.fmax.reduce(padded.reshape(n_blocks, _BLOCK, -1), axis=1)
        else:
            for b in range(lo // _BLOCK, -(-hi // _BLOCK)):
                self._block_max[b] = np.fmax.reduce(lengths[b * _BLOCK : (b + 1) * _BLOCK], axis=0)
        ka, longest = self.key_arrays, np.fmax.reduce(self._block_max, axis=0)
        rows = lengths[np.clip(ka.frames, 0, self._frame_count - 1)]
        noise = self._measure.noise
        solved, steady = solve_lengths(longest, self._proportions, rows, noise, ka.frames)
        return solved, depth_noise(noise, steady)

    def _refresh_lengths(self, lo: int, hi: int) -> np.ndarray:
        """Update the true lengths after frames [lo, hi) were re-measured; (10,) bool: the
        bones whose length or depth noise changed (their depth changes in every frame)."""
        lengths, noise = self._lengths_from_blocks(lo=lo, hi=hi)
        assert self._lengths is not None  # set by the full evaluation before any update
        changed = _differ(lengths, self._lengths) | (noise != self._depth_noise)
        self._lengths, self._depth_noise = lengths, noise
        return changed

    def _relift_changed(self, changed: np.ndarray) -> None:
        """Re-lift every frame of what a change of true lengths touches, from the cached
        drawing and measure: everything when a torso bone changed (limbs hang from it), else
        only the limbs whose bones changed."""
        assert self._stick3d is not None and self._measure is not None
        frames = np.arange(self._frame_count)
        ka = self.key_arrays
        if changed[:2].any():
            self._stick3d = self._lift(self.frames2d.parts, frames, self._measure, ka)
            return
        for p in np.nonzero(changed[2:].reshape(4, 2).any(axis=1))[0] + 1:
            self._relift_limb(int(p), 0, self._frame_count, ka)

    def _update_range(
        self, lo: int, hi: int, ka: KeyArrays, evaluate_from: KeyArrays | None = None
    ) -> None:
        """Re-evaluate, re-measure and re-lift frames [lo, hi). `ka` holds the keys deciding
        them; `evaluate_from` replaces them for the 2D only (a loop's cyclic keys, whose
        repeated keys lie outside the animation and carry no measure of their own)."""
        frames = np.arange(lo, hi)
        new = evaluate(ka if evaluate_from is None else evaluate_from, frames, self._mode)
        f2d = self.frames2d
        for name in ("parts", "head_center", "head_radius", "eyes", "drawn"):
            getattr(f2d, name)[lo:hi] = getattr(new, name)
        if self._stick3d is None or self._measure is None:
            return
        m = self._measure
        m_new = measure(new.parts, self._proportions, m.noise)
        m.lengths[lo:hi], m.split[lo:hi], m.arc[lo:hi] = m_new.lengths, m_new.split, m_new.arc
        changed = self._refresh_lengths(lo, hi)
        self._stick3d[lo:hi] = self._lift(new.parts, frames, m_new, ka)
        if changed.any():
            self._relift_changed(changed)

    def _update_limb(self, p: int, lo: int, hi: int, ka: KeyArrays) -> None:
        """Only limb p changed: re-evaluate, re-measure and re-lift that limb on [lo, hi)."""
        f2d = self.frames2d
        attach = ATTACH_POINT[PART_NAMES[p]]
        frames = np.arange(lo, hi)
        limb = evaluate_limb(ka, p, frames, self._mode, f2d.parts[lo:hi, 0, attach])
        f2d.parts[lo:hi, p] = limb
        if self._stick3d is None or self._measure is None:
            return
        share = upper_fraction(self._proportions)[p - 1 : p]
        m = self._measure
        arc, split, lens = measure_limbs(limb[:, None], share, m.noise)
        m.lengths[lo:hi, bone_columns(p)] = lens[:, 0]
        m.split[lo:hi, p - 1], m.arc[lo:hi, p] = split[:, 0], arc[:, 0]
        changed = self._refresh_lengths(lo, hi)
        self._relift_limb(p, lo, hi, ka)
        if changed.any():
            self._relift_changed(changed)

    def _update_torso(self, lo: int, hi: int, ka: KeyArrays) -> None:
        """Only the torso changed (limbs moved with their joints): re-evaluate the torso and
        head on [lo, hi), carry the limbs along rigidly, re-measure and re-lift the torso, and
        shift the limbs' depth with their joints'."""
        f2d = self.frames2d
        torso, head = evaluate_torso(ka, np.arange(lo, hi))
        delta = torso - f2d.parts[lo:hi, 0]
        f2d.parts[lo:hi, 0] = torso
        f2d.head_center[lo:hi] = head
        for limb, attach in ATTACH_POINT.items():
            f2d.parts[lo:hi, PART_INDEX[limb]] += delta[:, attach, None, :]
        if self._stick3d is None or self._measure is None:
            return
        m = self._measure
        arc, neck, trunk = torso_rows(torso[..., 0].T, torso[..., 1].T)
        m.arc[lo:hi, 0] = arc.T
        m.lengths[lo:hi, 0], m.lengths[lo:hi, 1] = neck, trunk
        changed = self._refresh_lengths(lo, hi)
        if changed.any():
            self._relift_changed(changed)
            if changed[:2].any():
                return  # everything was re-lifted
        assert self._lengths is not None
        frames, torso_signs = np.arange(lo, hi), self._key_signs(ka)[0][:, :2]
        dz = signed_depths(m.lengths[lo:hi, :2], self._lengths[:2], frames, ka.frames, torso_signs)
        z = torso_depths(np.ascontiguousarray(m.arc[lo:hi, 0].T), dz[:, 0], dz[:, 1]).T
        s3 = self._stick3d
        joints = list(LIMB_ATTACH)
        dz_attach = z[:, joints] - s3[lo:hi, TORSO, joints, 2]
        s3[lo:hi, TORSO, :, :2] = torso
        s3[lo:hi, TORSO, :, 2] = z
        for i in LIMB_INDICES:
            s3[lo:hi, i, :, :2] = f2d.parts[lo:hi, i]
            s3[lo:hi, i, :, 2] += dz_attach[:, i - 1, None]

    def _relift_limb(self, p: int, lo: int, hi: int, ka: KeyArrays) -> None:
        """Depths of limb p on frames [lo, hi) from the cached drawing, measure and lengths;
        `ka` holds at least the keys deciding those frames."""
        assert self._stick3d is not None and self._measure is not None and self._lengths is not None
        m = self._measure
        cols = bone_columns(p)
        frames, (signs, shares) = np.arange(lo, hi), self._key_signs(ka)
        drawn, lengths, noise = m.lengths[lo:hi, cols], self._lengths[cols], self._depth_noise[cols]
        dz = signed_depths(drawn, lengths, frames, ka.frames, signs[:, cols], shares[:, [p]], noise)
        attach_z = self._stick3d[lo:hi, 0, ATTACH_POINT[PART_NAMES[p]], 2]
        arc, split = m.arc[lo:hi, p][:, None], m.split[lo:hi, p - 1][:, None]
        z = limb_depths(arc, split, dz[:, None], attach_z[:, None], lengths[None])
        self._stick3d[lo:hi, p, :, :2] = self.frames2d.parts[lo:hi, p]
        self._stick3d[lo:hi, p, :, 2] = z[:, 0]

    def _key_signs(self, ka: KeyArrays) -> tuple[np.ndarray, np.ndarray]:
        """(K, 10) the bones' signs at the keys in `ka`, from their flags, their drawing, the
        cached measure and the true lengths, and (K, 5) straight limbs' shares (`bent_shares`)."""
        assert self._measure is not None and self._lengths is not None
        m = self._measure
        at = np.clip(ka.frames, 0, self._frame_count - 1)
        every = self.key_arrays
        rows = np.searchsorted(every.frames, ka.frames)
        facing, yaw = self._facings.turns(every)[rows], self._facings.depth_yaw(every)[rows]
        signs, shares = bone_signs_at_keys(
            ka.depth, m.split[at], m.arc[at], ka.parts, m.lengths[at], self._lengths, facing, yaw
        )
        return signs, bent_shares(shares, ka.parts, m.lengths[at], self._lengths, m.noise)

    def _lift(self, parts: np.ndarray, frames: np.ndarray, m: Measure, ka: KeyArrays) -> np.ndarray:
        """Parts (n, 5, 5, 2) at `frames` with their measure `m` in 3D (n, 5, 5, 3)."""
        lengths = self._lengths
        assert lengths is not None
        signs = self._key_signs(ka)
        dz = signed_depths(m.lengths, lengths, frames, ka.frames, *signs, self._depth_noise)
        return lift_parts(parts, m, dz, lengths)

    @property
    def key_facing(self) -> np.ndarray:
        """(K,) each key's yaw in degrees, in key order: set or guessed (core.facing)."""
        return self._facings.key_yaw(self.key_arrays)

    @property
    def facing(self) -> np.ndarray:
        """(F,) the figure's yaw in degrees at every frame (0 faces the viewer, 90 the
        screen's right, 180 away), turning between keys the short way round."""
        return self._facings.frames(self.key_arrays, self._frame_count)

    def key_turn(self, frame: int) -> int | None:
        """The key at `frame`'s turn as its depth is guessed (`FacingTrack.turn_at`)."""
        return self._facings.turn_at(self.key_arrays, frame)

    def facing_at(self, frame: int) -> float:
        """The yaw at one frame (clamped), without every frame's (a drag asks per move)."""
        return self._facings.at(self.key_arrays, self._frame_count, frame)

    # -- single frames -------------------------------------------------------------------------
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
