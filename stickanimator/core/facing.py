"""Which way a drawn figure faces: a yaw about +y, guessed from the drawing where the user has
not set one.

Yaw is in degrees: 0 faces the viewer (+z), +90 faces the screen's right (+x), -90 its left,
180 turns the back. The evidence a stick drawing holds (see docs/lifting.md, "Facing"):

- **Knees bend forward and elbows bend back.** In the picture plane, a bent knee or elbow can
  only be seen when the figure is turned sideways; the side the bend points to says which
  way. Seen from the front a bend points at the viewer and foreshortens instead.
- **Which side the left limbs are on.** Strokes are named by screen side at a first key, so a
  drawing names itself front-facing; traced or imported poses (mocap, video) carry their true
  names, and a left arm on the screen's left means the back is turned. A stick figure has no
  shoulder or hip width, so this is weak evidence: legs within the hips' width cross on screen
  as often as not (a walker's feet fall near the midline), and arms reaching forward cross.
  So the legs count only when spread wider than the hips, and a figure cannot turn from front
  to back without passing through profile: every run of keys between profile keys takes one
  side, the one its keys' evidence adds up to (`turned_back`).
- **The eyes**: pushed to one side, the head turns that way; pushed all the way, the body
  turns a three-quarter way too.
- **The keys either side**: a key with no evidence of its own takes the nearest confident key's
  facing.
"""

from __future__ import annotations

import numpy as np

FRONT, RIGHT, BACK, LEFT = 0.0, 90.0, 180.0, -90.0
#: Named facings for menus and shortcuts, in the order a user cycles through them.
COMMON_FACINGS: dict[str, float] = {
    "front": FRONT,
    "three-quarter right": 45.0,
    "profile right": RIGHT,
    "back": BACK,
    "profile left": LEFT,
    "three-quarter left": -45.0,
}

#: The bend evidence (see `sideways_evidence`) above which a key is read as profile; below
#: it the drawing says nothing sideways. Chosen on CMU subjects 01 and 02 only
#: (benchmarks/facing_accuracy.py reports the held-out subjects).
PROFILE_EVIDENCE = 0.7
#: Confidence of a front or back reading when the arms and the legs agree on which side their
#: left limb is.
SIDES_CONFIDENCE = 0.5
#: The hips' width (between the hip joints, about 17 cm) over a leg's length (hip to ankle,
#: about 85 cm): legs whose points lie further apart than this are spread wider than the
#: hips, and only then does their order on screen say front or back (anthropometry, not
#: fitted). Arms hang clear of the hips, so their order counts however close.
LEG_SPREAD = 0.2
#: The shoulders' width over an arm's length (about 36 cm over 55 cm): a key whose arms are
#: spread wider than this and legs wider than LEG_SPREAD, the two pairs agreeing, keeps its
#: own side whatever its neighbours say (a user's Swap of both pairs on one key turns it).
ARM_SPREAD = 0.65
#: Eyes pushed this far to one side (nearly all the way) turn the body a three-quarter way
#: too; less is a glance, which turns the head only (the head's turn adds to the body's, so
#: eyes pushed fully round a three-quarter body look about in profile).
EYES_TURN_BODY = 0.9
#: Weights of a knee's and an elbow's bend: knees bend one way only, elbows are freer.
KNEE_WEIGHT, ELBOW_WEIGHT = 1.0, 0.5


def bend_areas(limbs: np.ndarray, pair: np.ndarray | None = None) -> np.ndarray:
    """(K, 4) each limb's signed bend at its middle joint, from limbs (K, 4, 5, 2): the cross
    product of root→middle and middle→end over the square of half the limb's full length (the
    90th percentile over the keys of its pair's drawn length). 1 is a right-angle bend of a
    limb drawn at full length; a bend whose outer bone points at the viewer (short on screen)
    counts little, as it should: seen from the front a bend foreshortens. The middle joint is
    the interior point furthest from the root-to-end chord. 0 where a limb is undrawn.
    `pair`: the full lengths (4,) if known (`_limb_lengths`)."""
    limbs = np.asarray(limbs, dtype=float)
    root, end = limbs[:, :, 0], limbs[:, :, -1]
    chord = end - root
    rel = limbs[:, :, 1:-1] - root[:, :, None]
    off = np.abs(rel[..., 0] * chord[..., None, 1] - rel[..., 1] * chord[..., None, 0])
    mid_index = np.argmax(np.nan_to_num(off, nan=-1.0), axis=-1)
    mid = np.take_along_axis(limbs[:, :, 1:-1], mid_index[..., None, None], axis=2)[:, :, 0]
    a, b = mid - root, end - mid
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    pair = _limb_lengths(limbs) if pair is None else pair
    with np.errstate(invalid="ignore", divide="ignore"):
        areas = cross / (pair / 2) ** 2
    return np.where(np.isfinite(areas), areas, 0.0)


def sideways_evidence(parts: np.ndarray, pair: np.ndarray | None = None) -> np.ndarray:
    """(K,) how strongly each key's bends say the figure faces the screen's right (> 0) or
    left (< 0), from parts (K, 5, 5, 2) in canvas units (+y up). A knee bent forward turns the
    shank clockwise from the thigh when the figure faces right; an elbow bent the natural way
    turns the forearm anticlockwise from the upper arm. `pair` as for `bend_areas`."""
    areas = bend_areas(np.asarray(parts, dtype=float)[:, 1:], pair)  # (K, 4): arms then legs
    weights = np.array([ELBOW_WEIGHT, ELBOW_WEIGHT, -KNEE_WEIGHT, -KNEE_WEIGHT])
    return (areas * weights).sum(axis=-1)


def in_plane_evidence(parts: np.ndarray) -> np.ndarray:
    """(K,) `sideways_evidence` with each limb's bend weighted by the square of its drawn
    share of its full length (`_limb_lengths`). A profile figure's knees and elbows bend in
    the picture plane, so its bent limbs are drawn at full length; a figure turned only part
    way shows a deep bend as strongly, but with the thigh or the upper arm pointing at the
    viewer, short on screen."""
    limbs = np.asarray(parts, dtype=float)[:, 1:]
    if len(limbs) == 0:
        return np.zeros(0)
    drawn = np.linalg.norm(np.diff(limbs, axis=2), axis=-1).sum(axis=-1)  # (K, 4)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.nan_to_num(np.clip(drawn / _limb_lengths(limbs), 0.0, 1.0), nan=0.0)
    weights = np.array([ELBOW_WEIGHT, ELBOW_WEIGHT, -KNEE_WEIGHT, -KNEE_WEIGHT])
    return (bend_areas(limbs) * weights * share**2).sum(axis=-1)


def side_votes(parts: np.ndarray) -> np.ndarray:
    """(K,) in -2..2: +1 for each pair (arms, legs) whose left limb lies on the screen's right
    of its right limb (its points after the root, on average), -1 for each on the left.
    Undrawn limbs do not vote. A figure facing the viewer has its left limbs at larger x."""
    x = np.asarray(parts, dtype=float)[:, 1:, 1:, 0].mean(axis=-1)  # (K, 4 limbs)
    return np.nan_to_num(np.sign(x[:, [0, 2]] - x[:, [1, 3]])).sum(axis=-1)


def _limb_lengths(limbs: np.ndarray) -> np.ndarray:
    """(4,) each limb's full length as drawn over the keys (the 90th percentile of its pair's
    drawn lengths; NaN for a pair never drawn), from limbs (K, 4, 5, 2)."""
    drawn = np.linalg.norm(np.diff(limbs, axis=2), axis=-1).sum(axis=-1)  # (K, 4)
    if len(drawn) and np.isfinite(drawn).all():
        # the usual case, asked on every edit: np.percentile's linear rule, without its cost
        ordered = np.sort(drawn, axis=0)
        at = 0.9 * (len(drawn) - 1)
        lo = int(at)
        hi = min(lo + 1, len(drawn) - 1)
        full = ordered[lo] + (ordered[hi] - ordered[lo]) * (at - lo)
    else:
        full = np.full(drawn.shape[1], np.nan)
        for i, column in enumerate(drawn.T):  # 4 limbs
            if np.isfinite(column).any():
                full[i] = np.nanpercentile(column, 90)
    return np.fmax(full[[0, 0, 2, 2]], full[[1, 1, 3, 3]])


def side_spread(parts: np.ndarray, pair: np.ndarray | None = None) -> np.ndarray:
    """How far each key's left limbs lie on the screen's right of its right limbs, from parts
    (K, 5, 5, 2): (K, 2) for the arms and the legs, the difference of the limbs' points after
    the root (on average, from the root) over the pair's full length; 0 where a limb is
    undrawn. > 0 says the figure faces the viewer, < 0 that it turns its back. `pair` as for
    `bend_areas`."""
    limbs = np.asarray(parts, dtype=float)[:, 1:]
    if len(limbs) == 0:
        return np.zeros((0, 2))
    x = limbs[:, :, 1:, 0].mean(axis=-1) - limbs[:, :, 0, 0]  # (K, 4)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = x / (_limb_lengths(limbs) if pair is None else pair)
    return np.nan_to_num(rel[:, [0, 2]] - rel[:, [1, 3]], nan=0.0, posinf=0.0, neginf=0.0)


def front_evidence(
    parts: np.ndarray, pair: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(K,) how much each key's limbs' sides say it faces the viewer (> 0) or turns its back
    (< 0): the arms' spread plus the legs' beyond the hips' width (`side_spread`,
    LEG_SPREAD); and (K,) bool, the keys decisive on their own (both pairs spread wider than
    the body, ARM_SPREAD and LEG_SPREAD, the same way round). `pair` as for `bend_areas`."""
    spread = side_spread(parts, pair)
    arms, legs = spread[:, 0], spread[:, 1]
    beyond = np.sign(legs) * np.maximum(np.abs(legs) - LEG_SPREAD, 0.0)
    decisive = (np.abs(arms) > ARM_SPREAD) & (np.abs(legs) > LEG_SPREAD) & (arms * legs > 0)
    return arms + beyond, decisive


def turned_back(
    parts: np.ndarray, explicit: np.ndarray | None = None, profile: np.ndarray | None = None
) -> np.ndarray:
    """(K,) bool: where each key, in key order, turns its back. A key the user set (`explicit`
    (K,) yaw, NaN where not) is as set; a key turned sideways (`profile` (K,) bool, by
    default the bends' say, `sideways_evidence`: profile or three-quarter) or one whose limbs
    are decisive (`front_evidence`) goes by its own limbs; every other key by the sum of the
    evidence over its run, the keys between two set or sideways keys: a figure cannot turn
    from front to back without passing through profile, and pooled over a run, a few keys
    with arms crossed or legs near the midline no longer turn it round."""
    parts = np.asarray(parts, dtype=float)
    k = len(parts)
    if k == 0:
        return np.zeros(0, bool)
    pair = _limb_lengths(parts[:, 1:])
    evidence, decisive = front_evidence(parts, pair)
    if profile is None:
        profile = np.abs(sideways_evidence(parts, pair)) >= PROFILE_EVIDENCE
    own = np.full(k, np.nan) if explicit is None else np.asarray(explicit, dtype=float)
    set_ = np.isfinite(own)
    breaks = set_ | profile
    run = np.cumsum(breaks)  # keys between two breaks share a run number
    pooled = np.bincount(run[~breaks], evidence[~breaks], minlength=k + 1)[run]
    back = np.where(breaks | decisive, evidence < 0, pooled < 0)
    return np.where(set_, np.abs(wrap_degrees(np.nan_to_num(own))) > 90.0, back)


def guess_facing(
    parts: np.ndarray, eyes: np.ndarray | None = None, explicit: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The facing of each key, in key order, from the drawings: yaw (K,) in degrees and
    confidence (K,) in [0, 1] (0: nothing in the drawing says anything, the answer is front
    by default).

    parts: (K, 5, 5, 2) canvas units, NaN for undrawn parts. eyes: (K, 2) in [-1, 1] or None.
    explicit: (K,) the user's yaw, NaN where not set (it bounds the runs of `turned_back`).
    Turned sideways when the bends agree on a side (`sideways_evidence`): profile when the
    bent limbs are drawn at full length (`in_plane_evidence`), else three-quarter; otherwise
    the eyes; otherwise front or back, by the limbs' sides pooled over the run of keys
    (`turned_back`)."""
    parts = np.asarray(parts, dtype=float)
    k = len(parts)
    ex = np.zeros(k) if eyes is None else np.asarray(eyes, dtype=float).reshape(k, 2)[:, 0]
    side = sideways_evidence(parts)
    profile = np.abs(side) >= PROFILE_EVIDENCE
    evidence, _ = front_evidence(parts)
    back = turned_back(parts, explicit, profile)
    yaw = np.where(back, BACK, FRONT)
    said = evidence != 0.0
    if k:  # a run's keys share its evidence: one key that says something speaks for all
        breaks = profile | (np.zeros(k, bool) if explicit is None else np.isfinite(explicit))
        run = np.cumsum(breaks)
        said = np.where(breaks, said, np.bincount(run, said, minlength=k + 1)[run] > 0)
    confidence = np.where(said, SIDES_CONFIDENCE, 0.0)
    eyes_side = np.abs(ex) >= EYES_TURN_BODY
    yaw = np.where(eyes_side, np.sign(ex) * np.where(back, 135.0, 45.0), yaw)
    confidence = np.where(eyes_side, np.abs(ex), confidence)
    # sideways; in profile where the bends lie in the picture plane, else a three-quarter way
    # (toward the viewer or away, as the limbs' sides say)
    in_plane = np.abs(in_plane_evidence(parts)) >= PROFILE_EVIDENCE
    turned = np.sign(side) * np.where(in_plane, RIGHT, np.where(back, 135.0, 45.0))
    yaw = np.where(profile, turned, yaw)
    confidence = np.where(profile, np.clip(np.abs(side), 0.0, 1.0), confidence)
    return yaw, confidence


def facing_over_keys(yaw: np.ndarray, confidence: np.ndarray, threshold: float = 0.3) -> np.ndarray:
    """(K,) yaw where each key without confident evidence of its own (confidence below
    `threshold`) takes the facing of the nearest confident key (the earlier one on a tie):
    the keys either side count, as a person reads a sequence. With no confident key, the
    keys keep their own guesses."""
    yaw = np.asarray(yaw, dtype=float)
    sure = np.nonzero(np.asarray(confidence) >= threshold)[0]
    if sure.size == 0:
        return yaw.copy()
    index = np.arange(len(yaw))
    pos = np.searchsorted(sure, index)
    before = sure[np.clip(pos - 1, 0, sure.size - 1)]
    after = sure[np.clip(pos, 0, sure.size - 1)]
    nearest = np.where(np.abs(index - before) <= np.abs(after - index), before, after)
    return np.where(np.asarray(confidence) >= threshold, yaw, yaw[nearest])


def wrap_degrees(yaw: np.ndarray | float) -> np.ndarray:
    """Yaw wrapped to (-180, 180]."""
    y = np.mod(np.asarray(yaw, dtype=float) + 180.0, 360.0) - 180.0
    return np.where(y == -180.0, 180.0, y)


def yaw_between(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Interpolated yaw the short way round from a to b at t in [0, 1] (broadcasting)."""
    a = np.asarray(a, dtype=float)
    delta = wrap_degrees(np.asarray(b, dtype=float) - a)
    return wrap_degrees(a + np.asarray(t, dtype=float) * delta)


def key_facings(
    parts: np.ndarray, eyes: np.ndarray | None, explicit: np.ndarray | None
) -> np.ndarray:
    """(K,) each key's yaw in degrees: the user's where set (`explicit` (K,), NaN where not),
    else the guess from the drawing (`guess_facing`), with keys the guess is unsure of taking
    the nearest key's that is sure, a key the user set counting as sure."""
    parts = np.asarray(parts, dtype=float)
    k = len(parts)
    yaw, confidence = guess_facing(parts, eyes, explicit)
    if explicit is not None:
        set_ = np.isfinite(np.asarray(explicit, dtype=float))
        yaw = np.where(set_, explicit, yaw)
        confidence = np.where(set_, 1.0, confidence)
    return facing_over_keys(yaw, confidence) if k else yaw


def facing_at_frames(key_frames: np.ndarray, key_yaw: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """(F,) yaw in degrees at `frames` from the keys' yaw (K,) at key_frames (K,): each turn
    between keys taken the short way round (a PCHIP over the unwrapped angle, so a turn eases
    in and out and never overshoots), held before the first key and after the last."""
    frames = np.asarray(frames, dtype=float)
    key_frames = np.asarray(key_frames, dtype=float)
    if len(key_frames) == 0:
        return np.zeros(len(frames))
    unwrapped = np.degrees(np.unwrap(np.radians(np.asarray(key_yaw, dtype=float))))
    if len(key_frames) == 1:
        return np.full(len(frames), wrap_degrees(unwrapped[0]))
    f = np.clip(frames, key_frames[0], key_frames[-1])
    if len(key_frames) == 2:
        values = np.interp(f, key_frames, unwrapped)
    else:
        from scipy.interpolate import PchipInterpolator

        values = PchipInterpolator(key_frames, unwrapped)(f)
    return wrap_degrees(values)


class FacingTrack:
    """An animation's facing, per key and per frame, cached until the keys change (the
    evaluator keeps one and clears it on every key change: a guess reads the keys either side,
    and for a hundred keys it costs less than a millisecond to redo whole). `ka` is the
    evaluator's `interpolate.KeyArrays` of every key."""

    def __init__(self) -> None:
        self._frames: np.ndarray | None = None
        self._turns: dict[int, int] | None = None

    def clear(self) -> None:
        self._frames = None
        self._turns = None

    def copy(self) -> FacingTrack:
        other = FacingTrack()
        other._frames = None if self._frames is None else self._frames.copy()
        other._turns = None if self._turns is None else dict(self._turns)
        return other

    @staticmethod
    def key_yaw(ka) -> np.ndarray:
        """(K,) each key's yaw, in key order: set by the user or guessed (`key_facings`)."""
        return key_facings(ka.parts, ka.eyes, ka.facing)

    def frames(self, ka, frame_count: int) -> np.ndarray:
        """(F,) the yaw at every frame (`facing_at_frames`)."""
        if self._frames is None:
            self._frames = facing_at_frames(ka.frames, self.key_yaw(ka), np.arange(frame_count))
        return self._frames

    def at(self, ka, frame_count: int, frame: int) -> float:
        """The yaw at one frame (clamped), without every frame's (a drag asks per move)."""
        frame = int(np.clip(frame, 0, frame_count - 1))
        if self._frames is not None:
            return float(self._frames[frame])
        return float(facing_at_frames(ka.frames, self.key_yaw(ka), np.array([frame]))[0])

    def turns(self, ka) -> dict[int, int]:
        """Each key frame -> +1 where the figure faces the viewer there, -1 where it turns its
        back, for the depth guesses: the key's own facing where the user set one, else its
        limbs' sides pooled over its run of keys (`turned_back`), so a key's turn can change
        with an edit of another key of its run (`moved`)."""
        if self._turns is None:
            turn = np.where(turned_back(ka.parts, ka.facing), -1, 1) if len(ka.frames) else ()
            self._turns = {int(f): int(t) for f, t in zip(ka.frames, turn, strict=True)}
        return self._turns

    def moved(self, old: dict[int, int] | None, ka, changed: list[int]) -> bool:
        """Whether a key other than the `changed` ones turned round with an edit of those:
        `old` is the turns before (None when they were never asked for, and nothing was
        lifted with them)."""
        if old is None:
            return False
        new = self.turns(ka)
        edited = set(changed)
        return any(new.get(f, t) != t for f, t in old.items() if f not in edited)

    def known_turns(self) -> dict[int, int] | None:
        """The turns if they were asked for since the keys last changed, else None."""
        return self._turns
