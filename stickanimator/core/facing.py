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
  side, the one its keys' evidence adds up to (`turned_back`). Turned part way, the limbs'
  order on screen is their reach forward and back as much as their spread across the body,
  so a three-quarter key counts in its run by how little it is turned.
- **A stride seen from the side.** In profile the limbs lie on screen by their reach forward
  and back, so a walk's arms and legs pass each other between strides (a drawing's names,
  given by the limb each stroke continues, swap sides with them): both pairs passing in keys
  that all bend the same way read as profile, however gently they bend (`_swinging`).
- **The eyes**: pushed to one side, the head turns that way; pushed all the way, the body
  turns a three-quarter way too.
- **The keys either side**: a key with no evidence of its own takes the nearest confident key's
  facing; keys between two profile keys facing the same side that say next to nothing stay
  in profile; a key seen in profile between two keys facing the viewer (or both away)
  turned only a three-quarter way and back; and the profile key at either end of a turn,
  next to a key facing the viewer (or away), is part way round.

The depth guesses use the facing too (`turned_signs`): turned sideways, a bone's drawn
shortening is less its reach forward and more its reach across the body. They read each key
as its yaw shows it (facing the viewer or away by the yaw's side), except that a key guessed
in profile between keys not both in profile is lifted only part way round (`_depth_yaw`).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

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
#: A run of keys between two profile keys facing the same side stays in profile (its keys take
#: the profile keys' facing) when its limbs' sides say less than this on average (a twentieth
#: of the limbs' length apart: next to nothing). Chosen on subjects 01 and 02: 0.1 and more
#: held real turns to the viewer and back in profile.
HELD_SPREAD = 0.05
#: Weights of a knee's and an elbow's bend: knees bend one way only, elbows are freer.
KNEE_WEIGHT, ELBOW_WEIGHT = 1.0, 0.5
#: Turned sideways, a limb's depth is its reach across the body, not forward: each upper bone
#: (upper arm, thigh) points out from the body's midline more often than in, its lower bone
#: back in (CMU subjects 01 and 02 seen in profile: 72-83 % of the upper arms' depth outward,
#: 61-78 % of the forearms' inward; 63-69 % of the thighs' outward). The share of a bone's
#: drawn shortening given that way, by the sine of the yaw (`turned_signs`); chosen on
#: subjects 01 and 02 seen in profile (0.5 erred least of 0.3-1).
ACROSS_DEPTH = 0.5
#: `turned_signs` turns the guesses only for keys turned further than this from facing the
#: viewer (or away), fully at profile: a three-quarter key's guesses for a figure facing the
#: viewer suit it better than turned ones (each fitted performer left out in turn,
#: docs/lifting.md: 0.72 of flat turned from 0 degrees, 0.71 from 45, as with no turning;
#: the profile views' depth the same either way).
TURNED_FROM = 45.0
#: +1 where a bone points to the figure's left (+x facing the viewer) when it points out
#: from the midline, in BONE_NAMES order (neck and trunk: 0): upper bones out, lower bones in.
_ACROSS = np.array([0, 0, 1, -1, -1, 1, 1, -1, -1, 1], dtype=float) * ACROSS_DEPTH


class Features(NamedTuple):
    """Per-key quantities of the drawing that depend on that key alone (so an edit of one key
    recomputes only its row, `FacingTrack`), from limbs (K, 4, 5, 2): `drawn` (K, 4) each
    limb's drawn length; `cross` (K, 4) its signed bend at its middle joint, the cross product
    of root→middle and middle→end (the middle joint is the interior point furthest from the
    root-to-end chord); `reach` (K, 4) the mean x of its points after the root, from the
    root. NaN where a limb is undrawn."""

    drawn: np.ndarray
    cross: np.ndarray
    reach: np.ndarray


def features(limbs: np.ndarray) -> Features:
    """`Features` of limbs (K, 4, 5, 2)."""
    limbs = np.asarray(limbs, dtype=float)
    root = limbs[:, :, 0]
    seg = limbs[:, :, 1:] - limbs[:, :, :-1]
    drawn = np.sqrt(seg[..., 0] ** 2 + seg[..., 1] ** 2).sum(axis=-1)
    chord = limbs[:, :, -1] - root
    rel = limbs[:, :, 1:-1] - root[:, :, None]  # (K, 4, 3, 2)
    off = np.abs(rel[..., 0] * chord[..., None, 1] - rel[..., 1] * chord[..., None, 0])
    off[np.isnan(off)] = -1.0
    # the inner point farthest from the chord (np.take_along_axis costs an edit 50 us here)
    k, n = off.shape[:2]
    a = rel[np.arange(k)[:, None], np.arange(n)[None, :], off.argmax(axis=-1)]
    b = chord - a
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    reach = rel[..., 0].sum(axis=-1) + chord[..., 0]
    return Features(drawn, cross, reach / (limbs.shape[2] - 1))


def _full_lengths(drawn: np.ndarray) -> np.ndarray:
    """(4,) each limb's full length from the drawn lengths (K, 4) over the keys: the 90th
    percentile of its pair's (NaN for a pair never drawn)."""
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


def _finite(a: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(a), a, 0.0)


_BEND_WEIGHTS = np.array([ELBOW_WEIGHT, ELBOW_WEIGHT, -KNEE_WEIGHT, -KNEE_WEIGHT])


def bend_areas(limbs: np.ndarray, pair: np.ndarray | None = None) -> np.ndarray:
    """(K, 4) each limb's signed bend at its middle joint, from limbs (K, 4, 5, 2): the cross
    product of root→middle and middle→end (`Features`) over the square of half the limb's
    full length (the 90th percentile over the keys of its pair's drawn length). 1 is a
    right-angle bend of a limb drawn at full length; a bend whose outer bone points at the
    viewer (short on screen) counts little, as it should: seen from the front a bend
    foreshortens. 0 where a limb is undrawn. `pair`: the full lengths (4,) if known."""
    f = features(limbs)
    pair = _full_lengths(f.drawn) if pair is None else pair
    with np.errstate(invalid="ignore", divide="ignore"):
        return _finite(f.cross / (pair / 2) ** 2)


def sideways_evidence(parts: np.ndarray, pair: np.ndarray | None = None) -> np.ndarray:
    """(K,) how strongly each key's bends say the figure faces the screen's right (> 0) or
    left (< 0), from parts (K, 5, 5, 2) in canvas units (+y up). A knee bent forward turns the
    shank clockwise from the thigh when the figure faces right; an elbow bent the natural way
    turns the forearm anticlockwise from the upper arm. `pair` as for `bend_areas`."""
    return _reading(np.asarray(parts, dtype=float), None, pair=pair).side


def in_plane_evidence(parts: np.ndarray) -> np.ndarray:
    """(K,) `sideways_evidence` with each limb's bend weighted by the square of its drawn
    share of its full length. A profile figure's knees and elbows bend in the picture plane,
    so its bent limbs are drawn at full length; a figure turned only part way shows a deep
    bend as strongly, but with the thigh or the upper arm pointing at the viewer, short on
    screen."""
    return _reading(np.asarray(parts, dtype=float), None).in_plane


def side_votes(parts: np.ndarray) -> np.ndarray:
    """(K,) in -2..2: +1 for each pair (arms, legs) whose left limb lies on the screen's right
    of its right limb (its points after the root, on average), -1 for each on the left.
    Undrawn limbs do not vote. A figure facing the viewer has its left limbs at larger x."""
    x = np.asarray(parts, dtype=float)[:, 1:, 1:, 0].mean(axis=-1)  # (K, 4 limbs)
    return np.nan_to_num(np.sign(x[:, [0, 2]] - x[:, [1, 3]])).sum(axis=-1)


def side_spread(parts: np.ndarray, pair: np.ndarray | None = None) -> np.ndarray:
    """How far each key's left limbs lie on the screen's right of its right limbs, from parts
    (K, 5, 5, 2): (K, 2) for the arms and the legs, the difference of the limbs' points after
    the root (on average, from the root) over the pair's full length; 0 where a limb is
    undrawn. > 0 says the figure faces the viewer, < 0 that it turns its back. `pair` as for
    `bend_areas`."""
    return _reading(np.asarray(parts, dtype=float), None, pair=pair).spread


def front_evidence(
    parts: np.ndarray, pair: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(K,) how much each key's limbs' sides say it faces the viewer (> 0) or turns its back
    (< 0): the arms' spread plus the legs' beyond the hips' width (`side_spread`,
    LEG_SPREAD); and (K,) bool, the keys decisive on their own (both pairs spread wider than
    the body, ARM_SPREAD and LEG_SPREAD, the same way round). `pair` as for `bend_areas`."""
    r = _reading(np.asarray(parts, dtype=float), None, pair=pair)
    return r.evidence, r.decisive


class Reading(NamedTuple):
    """What the drawings of an animation's keys say about its facing, key by key (K,):
    `side` the bends' sideways evidence, `in_plane` the same for bends drawn at full length,
    `spread` (K, 2) the arms' and legs' sides, `evidence` the sides' say (front > 0),
    `decisive` keys whose sides decide alone, `profile` keys the bends turn sideways,
    `breaks` keys that bound a run (set by the user, or seen in profile), `back` turned away,
    `said` whether anything in the key's run says front or back, `held` keys in a run
    between two profile keys on the same side whose sides say too little to have turned,
    `carried` the yaw a key takes from the user's sideways key bounding its run (NaN where
    none does, `_carried`), `swing` keys of a stride seen from the side (`_swinging`: seen in
    profile, with `profile` and `breaks`)."""

    side: np.ndarray
    in_plane: np.ndarray
    spread: np.ndarray
    evidence: np.ndarray
    decisive: np.ndarray
    profile: np.ndarray
    breaks: np.ndarray
    back: np.ndarray
    said: np.ndarray
    held: np.ndarray
    carried: np.ndarray
    swing: np.ndarray


def _reading(
    parts: np.ndarray,
    explicit: np.ndarray | None,
    feats: Features | None = None,
    pair: np.ndarray | None = None,
    profile: np.ndarray | None = None,
    turns_only: bool = False,
) -> Reading:
    """The `Reading` of parts (K, 5, 5, 2) with the user's yaw `explicit` (K,) (NaN where not
    set); `feats` the keys' `Features` if known; `profile` (K,) bool to override which keys
    the bends turn sideways; `turns_only`: leave out `said` and `held` (empty), asked on
    every edit."""
    k = len(parts)
    f = features(parts[:, 1:]) if feats is None else feats
    pair = _full_lengths(f.drawn) if pair is None else pair
    with np.errstate(invalid="ignore", divide="ignore"):
        areas = _finite(f.cross / (pair / 2) ** 2) * _BEND_WEIGHTS
        share = _finite(np.clip(f.drawn / pair, 0.0, 1.0))
        rel = _finite(f.reach / pair)
    side = areas.sum(axis=-1)
    in_plane = (areas * share**2).sum(axis=-1)
    spread = rel[:, [0, 2]] - rel[:, [1, 3]]
    arms, legs = spread[:, 0], spread[:, 1]
    evidence = arms + np.sign(legs) * np.maximum(np.abs(legs) - LEG_SPREAD, 0.0)
    decisive = (np.abs(arms) > ARM_SPREAD) & (np.abs(legs) > LEG_SPREAD) & (arms * legs > 0)
    swing = _swinging(side, spread)
    if profile is None:
        # both pairs spread wider than the body the same way round: seen from the front or
        # behind, whatever the bends say (a wave's L-shaped arm), unless a stride's
        profile = ((np.abs(side) >= PROFILE_EVIDENCE) & ~decisive) | swing
    own = np.full(k, np.nan) if explicit is None else np.asarray(explicit, dtype=float)
    set_ = np.isfinite(own)
    flat = profile & ((np.abs(in_plane) >= PROFILE_EVIDENCE) | swing)
    breaks = set_ | flat
    # turned toward a side, the limbs' order on screen is their reach forward and back
    # (by the sine of the yaw) as much as their spread across the body (by its cosine): the
    # sides count less the more the bends say the figure is turned, and not at all once the
    # bends read it as turned sideways (PROFILE_EVIDENCE, about 45 degrees)
    weighed = evidence * np.maximum(1.0 - (side / PROFILE_EVIDENCE) ** 2, 0.0)
    run = np.cumsum(breaks)  # keys between two breaks share a run number
    inner = ~breaks
    pooled = np.bincount(run[inner], weighed[inner], minlength=k + 1)[run]
    # a run of turned keys only goes by their sides, weak as they are
    bare = np.bincount(run[inner], evidence[inner], minlength=k + 1)[run]
    pooled = np.where(pooled != 0.0, pooled, bare)
    back = np.where(breaks | decisive, evidence < 0, pooled < 0)
    carried = np.full(k, np.nan)
    if set_.any():
        back = np.where(set_, np.abs(wrap_degrees(np.where(set_, own, 0.0))) > 90.0, back)
        carried = _carried(own, breaks, decisive | profile)
        back = np.where(np.isfinite(carried), np.abs(carried) > 90.0, back)
    empty = np.zeros(0, bool)
    reading = Reading(
        side,
        in_plane,
        spread,
        evidence,
        decisive,
        profile,
        breaks,
        back,
        empty,
        empty,
        carried,
        swing,
    )
    if turns_only:
        return reading
    said_run = np.bincount(run[inner], (evidence != 0.0)[inner], minlength=k + 1)[run] > 0
    said = np.where(breaks, evidence != 0.0, said_run)
    count = np.bincount(run[inner], minlength=k + 1)[run]
    held = _held(breaks, flat, side, run, pooled / np.maximum(count, 1), inner)
    return reading._replace(said=said, held=held)


#: A stride seen from the side (`_swinging`): keys in a row whose bends all point the same way
#: (each at least SWING_FLOOR, on average SWING_EVIDENCE), whose arms and legs pass each other
#: (both pairs spread beyond SWING_SPREAD one way round at one key, the other way at another).
#: Chosen on the drawn tuning set (benchmarks/drawn_poses_tuning.py) and CMU subjects 01 and
#: 02. The subjects' keys that went wrong with looser values were turns through profile (true
#: names swap sides there too), which no key of a stride may show (`_swinging`); with that,
#: floors of 0-0.1, means of 0.1-0.3 and spreads of 0.1-0.2 all leave them as they were and
#: score the same on the drawings. Either pair passing alone turned 9 % of their front keys.
SWING_FLOOR, SWING_EVIDENCE, SWING_SPREAD = 0.1, 0.2, 0.2


def _swinging(side: np.ndarray, spread: np.ndarray) -> np.ndarray:
    """(K,) bool: the keys of a stride seen from the side. In profile a figure's limbs lie on
    screen by their reach forward and back, so a walk's or a run's arms and legs pass each
    other from stride to stride (the sketch names a drawn stroke by the limb it continues, so
    its names swap sides with them), while seen from the front or behind they keep their
    sides: both pairs swapping sides together, in keys whose bends (`side`, K) all point the
    same way, is a figure in profile facing that way, even with bends too gentle to say so
    key by key (PROFILE_EVIDENCE), unless a key of them reads profile on its own: a figure
    turning from the viewer to its back passes through profile, and its true names swap
    sides the same way. `spread` (K, 2) the arms' and the legs' sides."""
    k = len(side)
    ahead = (spread > SWING_SPREAD).all(axis=-1)
    behind = (spread < -SWING_SPREAD).all(axis=-1)
    if not (ahead.any() and behind.any()):  # the usual case: no pair passes the other
        return np.zeros(k, bool)
    sign = np.where(np.abs(side) >= SWING_FLOOR, np.sign(side), 0.0)
    start = np.ones(k, bool)
    start[1:] = (sign[1:] != sign[:-1]) | (sign[1:] == 0.0)
    seg = np.cumsum(start)
    n = k + 1
    both = (np.bincount(seg, ahead, minlength=n) > 0) & (np.bincount(seg, behind, minlength=n) > 0)
    count = np.bincount(seg, minlength=n)
    mean = np.bincount(seg, np.abs(side), minlength=n) / np.maximum(count, 1)
    # a figure turning round passes through profile, its limbs swapping sides as a stride's
    # do, but its middle keys show it in their bends: a stride is keys none of which read
    # as profile on their own
    quiet = np.bincount(seg, np.abs(side) >= PROFILE_EVIDENCE, minlength=n) == 0
    return (sign != 0.0) & both[seg] & quiet[seg] & (mean[seg] >= SWING_EVIDENCE)


#: A yaw the user set this close to profile (degrees either side of ±90) turns the figure
#: sideways for `_carried`: three-quarter and profile keys, not front or back.
SIDEWAYS_SET = 45.0


def _carried(own: np.ndarray, breaks: np.ndarray, own_say: np.ndarray) -> np.ndarray:
    """(K,) the yaw each key takes from a key the user turned sideways (`own` (K,), the user's
    yaw, NaN where not set) that bounds its run of keys (the keys between two `breaks` (K,)),
    the one before it first; NaN where none does or the key says something of
    its own (`own_say` (K,): it is seen in profile, or both its pairs are spread across the
    body the same way). Turned sideways, a figure's limbs lie on screen by their reach forward
    and back, which changes with every stride, so their order says nothing of front or back:
    the user's profile key holds until the drawing says the figure turned."""
    k = len(own)
    sideways = np.isfinite(own) & (
        np.abs(np.abs(wrap_degrees(np.nan_to_num(own))) - 90.0) < SIDEWAYS_SET
    )
    at = np.nonzero(breaks)[0]
    if not sideways.any() or at.size == 0:
        return np.full(k, np.nan)
    keys = np.arange(k)
    before_at = np.searchsorted(at, keys, side="left") - 1  # the last break before the key
    after_at = np.searchsorted(at, keys, side="right")  # the first break after it
    before = at[np.clip(before_at, 0, at.size - 1)]
    after = at[np.clip(after_at, 0, at.size - 1)]
    from_before = (before_at >= 0) & sideways[before]
    from_after = (after_at < at.size) & sideways[after]
    source = np.where(from_before, before, after)
    yaw = np.where(from_before | from_after, own[source], np.nan)
    return np.where(breaks | own_say, np.nan, yaw)


def _held(
    breaks: np.ndarray,
    flat: np.ndarray,
    side: np.ndarray,
    run: np.ndarray,
    pooled: np.ndarray,
    inner: np.ndarray,
) -> np.ndarray:
    """(K,) bool: keys of a run bounded on both sides by profile keys facing the same way
    whose sides say next to nothing (`pooled`, the run's mean, under HELD_SPREAD): a figure
    seen in profile before and after stayed in profile, unless its limbs say it turned."""
    k = len(breaks)
    at = np.nonzero(breaks)[0]
    if at.size < 2:
        return np.zeros(k, bool)
    sign = np.where(flat, np.sign(side), 0.0)
    before_at = np.searchsorted(at, np.arange(k), side="right") - 1  # last break <= key
    before = at[np.clip(before_at, 0, at.size - 1)]
    after = at[np.clip(before_at + 1, 0, at.size - 1)]
    bounded = (before_at >= 0) & (before_at + 1 < at.size) & inner
    same = (sign[before] != 0) & (sign[before] == sign[after])
    return bounded & same & (np.abs(pooled) < HELD_SPREAD)


def turned_back(
    parts: np.ndarray,
    explicit: np.ndarray | None = None,
    profile: np.ndarray | None = None,
    feats: Features | None = None,
) -> np.ndarray:
    """(K,) bool: where each key, in key order, turns its back. A key the user set (`explicit`
    (K,) yaw, NaN where not) is as set; a key seen in profile (the bends lying in the picture
    plane, `sideways_evidence` and `in_plane_evidence`; `profile` (K,) bool overrides which
    keys the bends turn sideways) or one whose limbs are decisive (`front_evidence`) goes by
    its own limbs; every other key by the sum of the evidence over its run, the keys between
    two set or profile keys: a figure cannot turn from front to back without passing through
    profile, and pooled over a run, a few keys with arms crossed or legs near the midline no
    longer turn it round. In the pool, a key turned sideways (three-quarter) counts less, the
    more its bends say it is turned: its limbs' order on screen is then mostly their reach
    forward and back. `feats`: the keys' `Features` if known."""
    parts = np.asarray(parts, dtype=float)
    if len(parts) == 0:
        return np.zeros(0, bool)
    return _reading(parts, explicit, feats, profile=profile, turns_only=True).back


def guess_facing(
    parts: np.ndarray,
    eyes: np.ndarray | None = None,
    explicit: np.ndarray | None = None,
    feats: Features | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The facing of each key, in key order, from the drawings: yaw (K,) in degrees and
    confidence (K,) in [0, 1] (0: nothing in the drawing says anything, the answer is front
    by default).

    parts: (K, 5, 5, 2) canvas units, NaN for undrawn parts. eyes: (K, 2) in [-1, 1] or None.
    explicit: (K,) the user's yaw, NaN where not set (it bounds the runs of `turned_back`).
    Turned sideways when the bends agree on a side (`sideways_evidence`) and the limbs do not
    lie wider than the body the same way round (`front_evidence`'s decisive keys): profile when the
    bent limbs are drawn at full length (`in_plane_evidence`), else three-quarter; otherwise
    the eyes; otherwise front or back, by the limbs' sides pooled over the run of keys
    (`turned_back`). A run between two profile keys facing the same side whose sides say
    little is unsure (it takes the profile keys' facing, `facing_over_keys`); a profile key
    between two keys facing the viewer (or both away), or at the end of a run of profile
    keys next to one, is three-quarter (`_turning`).
    `feats`: the keys' `Features` if known."""
    yaw, confidence, _ = _guess(parts, eyes, explicit, feats)
    return yaw, confidence


def _guess(
    parts: np.ndarray,
    eyes: np.ndarray | None = None,
    explicit: np.ndarray | None = None,
    feats: Features | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`guess_facing`'s yaw and confidence, and (K,) bool `turned_back` (the same reading)."""
    parts = np.asarray(parts, dtype=float)
    k = len(parts)
    if k == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0, bool)
    ex = np.zeros(k) if eyes is None else np.asarray(eyes, dtype=float).reshape(k, 2)[:, 0]
    r = _reading(parts, explicit, feats)
    back, side, profile = r.back, r.side, r.profile
    yaw = np.where(back, BACK, FRONT)
    confidence = np.where(r.said & ~r.held, SIDES_CONFIDENCE, 0.0)
    eyes_side = np.abs(ex) >= EYES_TURN_BODY
    yaw = np.where(eyes_side, np.sign(ex) * np.where(back, 135.0, 45.0), yaw)
    confidence = np.where(eyes_side, np.abs(ex), confidence)
    # sideways; in profile where the bends lie in the picture plane, else a three-quarter way
    # (toward the viewer or away, as the limbs' sides say)
    in_plane = (np.abs(r.in_plane) >= PROFILE_EVIDENCE) | r.swing
    turned = np.sign(side) * np.where(in_plane, RIGHT, np.where(back, 135.0, 45.0))
    yaw = np.where(profile, turned, yaw)
    confidence = np.where(profile, np.clip(np.abs(side), 0.0, 1.0), confidence)
    # a key seen in profile next to a key facing the viewer (or away) is turning, part way
    # round (`_turning`)
    if k >= 2:
        frontal = ~eyes_side & (confidence >= 0.3) & ~(profile & in_plane)
        flat = profile & in_plane
        if explicit is not None:
            set_ = np.isfinite(np.asarray(explicit, dtype=float))
            frontal &= ~set_
            flat &= ~set_
        turning, back_n = _turning(flat, frontal, back, r.evidence)
        yaw = np.where(turning, np.sign(side) * np.where(back_n, 135.0, 45.0), yaw)
    carried = np.isfinite(r.carried)
    yaw = np.where(carried, r.carried, yaw)
    confidence = np.where(carried, SIDES_CONFIDENCE, confidence)
    return yaw, confidence, back


def _turning(
    flat: np.ndarray, frontal: np.ndarray, back: np.ndarray, evidence: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(K,) bool: the keys seen in profile (`flat`) that are turning a three-quarter way, and
    (K,) bool whether toward the back. Keys 15 frames apart, a person seen in profile next to
    a key facing the viewer (or away; `frontal`, its front or back from `back`) is likelier
    part way round than all the way (chosen on subjects 01 and 02: the profile keys of a turn
    that misread were the ones at the end of their run). So a profile key turns part way:
    - between two frontal keys both facing the viewer or both away (a punch's twist, a step:
      from the front to the front in a second);
    - at the end of a run of profile keys (the animation's end or a profile key on its other
      side) next to a frontal key, toward that key's front or back, unless its own limbs'
      sides (`evidence`) say the other way round (more than next to nothing, HELD_SPREAD).
    Between a frontal key facing the viewer and one facing away it stays in profile: that turn
    passes through it."""
    k = len(flat)
    left_f = np.zeros(k, bool)
    right_f = np.zeros(k, bool)
    left_f[1:], right_f[:-1] = frontal[:-1], frontal[1:]
    left_b = np.zeros(k, bool)
    right_b = np.zeros(k, bool)
    left_b[1:], right_b[:-1] = back[:-1], back[1:]
    # the other side is open: the animation's end or another profile key
    left_open = np.ones(k, bool)
    right_open = np.ones(k, bool)
    left_open[1:], right_open[:-1] = flat[:-1], flat[1:]
    both = left_f & right_f & (left_b == right_b)
    toward = np.where(left_f, left_b, right_b)
    agrees = (back == toward) | (np.abs(evidence) < HELD_SPREAD)
    edge = ((left_f & right_open) | (right_f & left_open)) & agrees
    turning = flat & (both | edge)
    return turning, toward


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
    parts: np.ndarray,
    eyes: np.ndarray | None,
    explicit: np.ndarray | None,
    feats: Features | None = None,
) -> np.ndarray:
    """(K,) each key's yaw in degrees: the user's where set (`explicit` (K,), NaN where not),
    else the guess from the drawing (`guess_facing`), with keys the guess is unsure of taking
    the nearest key's that is sure, a key the user set counting as sure."""
    return _key_facings(parts, eyes, explicit, feats)[0]


def _key_facings(
    parts: np.ndarray,
    eyes: np.ndarray | None,
    explicit: np.ndarray | None,
    feats: Features | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """`key_facings`, and (K,) bool whether each key turns its back, for the depth guesses:
    the side of its yaw, except in profile (exactly ±90 degrees), where it is `turned_back`'s
    (one reading for both). A key whose yaw the rules turned part way round toward a
    neighbour's front or back (`_turning`), or took from the nearest sure key
    (`facing_over_keys`), is lifted as it is shown: a key at 45 degrees read with its own
    limbs' sides as turned away had every guess reversed (docs/lifting.md, "Sixth round")."""
    parts = np.asarray(parts, dtype=float)
    k = len(parts)
    yaw, confidence, back = _guess(parts, eyes, explicit, feats)
    if explicit is not None:
        set_ = np.isfinite(np.asarray(explicit, dtype=float))
        yaw = np.where(set_, explicit, yaw)
        confidence = np.where(set_, 1.0, confidence)
    if not k:
        return yaw, back
    yaw = facing_over_keys(yaw, confidence)
    off = np.abs(wrap_degrees(yaw))
    return yaw, np.where(off != RIGHT, off > RIGHT, back)


#: The yaw (degrees from facing the viewer) the depth guesses take for a key guessed in
#: profile between keys not both in profile toward its side (`_depth_yaw`): half way from
#: three-quarter to profile, so that `turned_signs` turns its guesses half way (forward by
#: cos 45 degrees, across by sin 45). Such keys were truly 38-70 degrees round on the fitted
#: performers' clips; chosen on them (each left out in turn, docs/lifting.md, "Sixth round":
#: 45, 56, 67.5 and 79 tried).
LONE_PROFILE_YAW = 67.5


def depth_facings(
    parts: np.ndarray,
    eyes: np.ndarray | None,
    explicit: np.ndarray | None,
    feats: Features | None = None,
) -> np.ndarray:
    """(K,) the yaw each key's depth guesses are turned by (`turned_signs`), in degrees: the
    key's yaw (`key_facings`), except that a key guessed in profile between keys not both in
    profile toward its side is lifted part way round (`_depth_yaw`)."""
    yaw, back = _key_facings(parts, eyes, explicit, feats)
    return _depth_yaw(yaw, back, explicit)


def _depth_yaw(yaw: np.ndarray, back: np.ndarray, explicit: np.ndarray | None) -> np.ndarray:
    """(K,) the keys' yaw (K,) for the depth guesses, `back` (K,) bool their turns: a key
    guessed in profile (exactly ±90 degrees) whose neighbours are not both in profile toward
    the same side (the animation's ends count as such) is taken part way round,
    LONE_PROFILE_YAW from the viewer (or from the back where it turns its back). Such a key
    is most often part of a turn: of the fitted performers' front-view keys read in profile,
    those between two profile keys were truly 70 degrees round on average, the others 38-50
    (docs/lifting.md, "Sixth round"). The yaw itself stays in profile (turned 60-80 degrees,
    a key is within 45 degrees of it), and so does its turn (its own limbs' sides: its
    neighbours' measured worse). A key the user set is as set."""
    k = len(yaw)
    if k < 2:
        return yaw
    w = wrap_degrees(yaw)
    side = np.where(np.abs(w) == RIGHT, np.sign(w), 0.0)
    if not side.any():  # the usual case: no key guessed in profile
        return yaw
    before = np.concatenate([side[:1], side[:-1]])
    after = np.concatenate([side[1:], side[-1:]])
    lone = (side != 0.0) & ((before != side) | (after != side))
    if explicit is not None:
        lone &= ~np.isfinite(np.asarray(explicit, dtype=float))
    part_way = np.where(back, BACK - LONE_PROFILE_YAW, LONE_PROFILE_YAW)
    return np.where(lone, side * part_way, yaw)


def turned_signs(signs: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(K, 10) sign factors in [-1, 1] of the bones' automatic depth (their drawn shortening,
    in BONE_NAMES order) at keys turned `yaw` (K,) degrees, from the signs (K, 10) the lift
    guesses for a figure facing the viewer or turned away (its reading of forward and back,
    `lift.automatic_signs`). Turned by θ, a bone's forward reach shows in depth by cos θ and
    its reach across the body by sin θ: in profile the torso's shortening is a sideways lean
    (rare: read as none) and a limb's its spread across the body (`ACROSS_DEPTH`). So a
    profile walk's 3D is no worse than no depth (docs/lifting.md, "Facing")."""
    a = np.radians(np.asarray(yaw, dtype=float))[:, None]
    # how far the key is turned from facing the viewer or away (0..90 degrees), counted
    # from TURNED_FROM: a three-quarter key keeps its guesses as they are
    off_axis = np.degrees(np.arccos(np.clip(np.abs(np.cos(a)), 0.0, 1.0)))
    if not (off_axis > TURNED_FROM).any():  # the usual case: every key keeps its guesses
        return np.array(signs, dtype=float)
    turned = np.radians(np.clip((off_axis - TURNED_FROM) / (90.0 - TURNED_FROM), 0.0, 1.0) * 90.0)
    cos, sin = np.cos(turned), np.sin(turned) * np.sign(np.sin(a))
    # exact at the common facings (sin 180 degrees is 1e-16 in floating point)
    cos[np.abs(cos) < 1e-12], sin[np.abs(sin) < 1e-12] = 0.0, 0.0
    out = np.asarray(signs, dtype=float) * cos
    # the figure's left points away from the viewer when it faces the screen's right
    return np.clip(out - sin * _ACROSS[None], -1.0, 1.0)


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
    so it is redone over every key, but each key's `Features`, the costly part, are kept for
    the keys an edit did not touch). `ka` is the evaluator's `interpolate.KeyArrays` of every
    key."""

    def __init__(self) -> None:
        self._frames: np.ndarray | None = None
        self._key_frames: np.ndarray | None = None  # the keys `_turns` and `_yaw` are of
        self._turns: np.ndarray | None = None
        self._yaw: np.ndarray | None = None
        self._depth_yaw: np.ndarray | None = None
        self._feats: Features | None = None
        self._feat_frames: np.ndarray | None = None
        self._stale: set[int] = set()

    def clear(self, changed: Iterable[int] | None = None) -> None:
        """Forget everything derived from the keys; with `changed` (the frames of the keys
        edited, added or removed), keep the other keys' `Features`."""
        self._frames = None
        self._turns = None
        self._yaw = None
        self._depth_yaw = None
        if changed is None:
            self._feats = None
        else:
            self._stale.update(int(f) for f in changed)

    def copy(self) -> FacingTrack:
        other = FacingTrack()
        other._frames = None if self._frames is None else self._frames.copy()
        other._key_frames = self._key_frames
        other._turns = None if self._turns is None else self._turns.copy()
        other._yaw = None if self._yaw is None else self._yaw.copy()
        other._depth_yaw = None if self._depth_yaw is None else self._depth_yaw.copy()
        if self._feats is not None:
            other._feats = Features(*(a.copy() for a in self._feats))
            other._feat_frames = self._feat_frames
        other._stale = set(self._stale)
        return other

    def features(self, ka) -> Features:
        """The keys' `Features`, in key order: only the stale keys' recomputed when the same
        keys are there as when they were last computed."""
        frames = np.asarray(ka.frames)
        old, stale = self._feats, self._stale
        self._stale = set()
        if (
            old is None
            or self._feat_frames is None
            or len(self._feat_frames) != len(frames)
            or (self._feat_frames is not frames and not np.array_equal(self._feat_frames, frames))
        ):
            self._feats = features(np.asarray(ka.parts, dtype=float)[:, 1:])
        elif stale:
            wanted = np.array(sorted(stale))
            at = np.minimum(np.searchsorted(frames, wanted), len(frames) - 1)
            at = at[frames[at] == wanted]  # frames removed since are gone
            fresh = features(np.asarray(ka.parts, dtype=float)[at, 1:])
            feats = Features(*(a.copy() for a in old))
            for whole, part in zip(feats, fresh, strict=True):
                whole[at] = part
            self._feats = feats
        self._feat_frames = frames
        assert self._feats is not None
        return self._feats

    def _read(self, ka) -> None:
        """Each key's yaw, turn and yaw for the depth guesses, from one reading of the keys."""
        if len(ka.frames):
            yaw, back = _key_facings(ka.parts, ka.eyes, ka.facing, self.features(ka))
            self._depth_yaw = _depth_yaw(yaw, back, ka.facing)
        else:
            yaw, back = np.zeros(0), np.zeros(0, bool)
            self._depth_yaw = yaw
        self._yaw = yaw
        self._turns = np.where(back, -1, 1).astype(np.int8)
        self._key_frames = np.asarray(ka.frames)

    def key_yaw(self, ka) -> np.ndarray:
        """(K,) each key's yaw, in key order: set by the user or guessed (`key_facings`)."""
        if self._yaw is None:
            self._read(ka)
        assert self._yaw is not None
        return self._yaw

    def depth_yaw(self, ka) -> np.ndarray:
        """(K,) the yaw each key's depth guesses are turned by, in key order (`_depth_yaw`)."""
        if self._depth_yaw is None:
            self._read(ka)
        assert self._depth_yaw is not None
        return self._depth_yaw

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

    def turns(self, ka) -> np.ndarray:
        """(K,) int8 per key, in key order: +1 where the figure faces the viewer there, -1
        where it turns its back, for the depth guesses: the key's own facing where the user
        set one, else its limbs' sides pooled over its run of keys (`turned_back`), so a
        key's turn can change with an edit of another key of its run (`moved`)."""
        if self._turns is None:
            self._read(ka)
        assert self._turns is not None
        return self._turns

    def turn_at(self, ka, frame: int) -> int | None:
        """+1 where the key at `frame` faces the viewer, -1 where it turns its back, as its
        depth is guessed (`turns`); None where no key is."""
        i = int(np.searchsorted(ka.frames, int(frame)))
        if i >= len(ka.frames) or int(ka.frames[i]) != int(frame):
            return None
        return int(self.turns(ka)[i])

    def known(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The key frames with each one's turn and yaw for the depth guesses (`depth_yaw`),
        if they were asked for since the keys last changed (what the keys were lifted with),
        else None."""
        if self._turns is None or self._depth_yaw is None or self._key_frames is None:
            return None
        return self._key_frames, self._turns, self._depth_yaw

    def moved(
        self, old: tuple[np.ndarray, np.ndarray, np.ndarray] | None, ka, changed: list[int]
    ) -> tuple[bool, bool]:
        """Whether the facing the depth guesses use (a key's turn, `turns`, or its yaw for
        them, `depth_yaw`, `turned_signs`) changed with an edit of the keys at `changed`: at
        a key other than those, and at one of those (keys added or removed do not count).
        `old` is `known` before the edit (None when nothing was lifted with it)."""
        old_frames, old_turns, old_yaw = old if old is not None else (np.zeros(0),) * 3
        frames = np.asarray(ka.frames)
        if len(old_frames) == 0 or len(frames) == 0:  # nothing lifted before, or no keys left
            return False, False
        turns, yaw = self.turns(ka), self.depth_yaw(ka)
        if old_frames is frames or np.array_equal(old_frames, frames):
            at, kept = np.arange(len(frames)), np.ones(len(frames), bool)
        else:  # keys added or removed: compare the keys there before and after
            at = np.minimum(np.searchsorted(frames, old_frames), len(frames) - 1)
            kept = frames[at] == old_frames
        differs = kept & ((turns[at] != old_turns) | (yaw[at] != old_yaw))
        edited = np.isin(old_frames, changed)
        return bool((differs & ~edited).any()), bool((differs & edited).any())
