"""Depth for a drawn figure from foreshortening (C. J. Taylor, "Reconstruction of articulated
objects from point correspondences in a single uncalibrated image", CVIU 80, 2000).

A bone of true length L drawn with length l has |dz| = sqrt(L² − l²) (0 where the drawing is
longer than L). Limbs have two bones, split at the elbow or knee: on a bent stroke where the
lines through its first and last segments meet (exact for a traced limb, wherever between the
five points the joint lies); a limb drawn straight is lifted as a whole, its shortfall from
its reach shared between its bones as the pose prior reads such strokes (`key_shares`; from
the front a bent knee draws straight), or as the stroke's slight bend measures where it has
one (`bent_shares`). True lengths are solved over the keys
(`lengths_from_longest`): each drawn length at most its true length, the same person in every
key, left equal to right unless each side is drawn at its own longest in two keys, a length
drawn the same in several keys taken as it is, and the proportions as a prior.

Depth signs come from the keys' flags (+1: the segment's far end comes toward the viewer) or
are guessed from the key's drawing by a pose prior fitted on motion capture
(`automatic_signs`, `core/pose_prior.py`), with the previous fixed rule (`rule_signs`) where
the prior has no data and for the torso, and a bent limb's two signs kept from bending its
elbow or knee backwards (`hinge_bends`); the torso's depths are the foreshortening's times
the share the mocap gives them (`PosePrior.torso_scale`); `readings` lists a part's alternatives, most likely first, for the
user to cycle through. Between two keys whose signs differ, the sign changes where |dz| is
smallest, i.e. where the bone is flattest, so depth never jumps. Method and figures:
docs/lifting.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .facing import side_votes, turned_signs
from .pose import N_SEGMENTS
from .pose_prior import (
    SHARES,
    SIGN_PAIRS,
    cells,
    choose,
    load_prior,
    probabilities,
    straight_costs,
    straight_depths,
)
from .proportions import BONE_NAMES, bone_ratios, upper_fraction

#: Default sign of each bone's depth along its part (+1 far end toward the viewer), for an
#: upright figure facing the viewer, in BONE_NAMES order. The original StickAnimator sank the
#: arms into the screen and brought the legs out; we keep that for the upper arms and thighs
#: (the hip flexes far more than it extends), bend elbows and knees the way they bend (forearms
#: come forward, shins go back), keep the head forward of the shoulders, and stand the trunk
#: upright with the hips a little forward of the shoulders, as in a standing posture (the
#: plumb line through the shoulder passes just behind the hip joint). Measured on CMU mocap in
#: docs/lifting.md.
DEFAULT_SIGNS = np.array([-1, 1, -1, 1, -1, 1, 1, -1, 1, -1], dtype=np.int8)

#: How far the trunk can lean back (thoracolumbar extension, about 25–30°): a trunk tilted
#: further out of the picture plane than this leans forward.
TRUNK_EXTENSION_DEG = 30.0

#: A limb whose points stray less than this fraction of its length from its chord is straight
#: (exact strokes: a traced limb's slightest bend gives its elbow or knee away)...
STRAIGHT_TOLERANCE = 0.005
#: ... or, for a hand's noisy strokes (`drawing_noise`), this times the cube root of the noise
#: over the limb's length, if more (docs/lifting.md, "Sixth round").
STRAIGHT_NOISE = 0.3

N_BONES = len(BONE_NAMES)


@dataclass(frozen=True)
class Measure:
    """The drawing measured per frame: lengths (F, 10) drawn bone lengths in BONE_NAMES order;
    split (F, 4) the arc-length position of each limb's elbow/knee; arc (F, 5, 5) cumulative
    arc length of each part's points. A limb drawn straight has no elbow/knee of its own: its
    split is minus the proportions' position (used only to assign its segments' flags), its
    upper length holds its length along the stroke and its lower length minus that
    (`bone_depths` lifts it whole; `limb_rows` tells the two kinds apart). `noise` is the
    strokes' noise it was measured with (`drawing_noise`: how bent a limb must be to have its
    own elbow or knee, `straight_tolerance`)."""

    lengths: np.ndarray
    split: np.ndarray
    arc: np.ndarray
    noise: float = 0.0


#: A bent limb's end segments closer to parallel than this (the sine of the angle between
#: them) do not give its elbow or knee where their lines meet.
PARALLEL_SINE = 1e-6


def straight_tolerance(total: np.ndarray, noise: float) -> np.ndarray:
    """How far (canvas units) a limb `total` long along its stroke may stray from its chord
    and still read straight, for strokes with the keys' `noise` (`drawing_noise`):
    STRAIGHT_TOLERANCE of its length, or STRAIGHT_NOISE (noise / length)^(1/3) of it if more.
    Where a noisy bent stroke's lines through its end segments meet moves by about the noise
    over the sine of the bend, so a slight bend places the elbow worse than reading the limb
    straight does; on exact strokes the slightest bend places it exactly."""
    total = np.maximum(total, 1e-12)
    if noise <= 0.0:
        return STRAIGHT_TOLERANCE * total
    return np.maximum(STRAIGHT_TOLERANCE, STRAIGHT_NOISE * np.cbrt(noise / total)) * total


def _limb_rows(
    x: np.ndarray,
    y: np.ndarray,
    upper_share: np.ndarray,
    noise: float = 0.0,
    tolerance: float | None = None,
) -> tuple[np.ndarray, ...]:
    """The limb measure on points-major rows: x, y (L, 5, F) -> arc (L, 5, F), split (L, F),
    upper and lower drawn bone lengths (L, F) each, a limb read straight within
    `straight_tolerance` of the strokes' `noise` (or a `tolerance` share of its length). Every
    step works on whole rows of frames, several times faster than on the small trailing axes
    of (F, L, 5, 2)."""
    dx, dy = x[:, 1:] - x[:, :-1], y[:, 1:] - y[:, :-1]
    seg = _norm(dx, dy)  # (L, 4, F)
    arc = _cumulative_rows(seg)
    cx, cy = x[:, 4] - x[:, 0], y[:, 4] - y[:, 0]
    chord = np.maximum(_norm(cx, cy), 1e-12)
    # each inner point's distance from the chord (L, 3, F), with few temporaries
    dist = x[:, 1:4] - x[:, :1]
    dist *= cy[:, None]
    other = y[:, 1:4] - y[:, :1]
    other *= cx[:, None]
    dist -= other
    np.abs(dist, out=dist)
    dist /= chord[:, None]
    # the farthest inner point, by explicit comparisons (reductions over a middle axis of
    # three are slow); ties go to the first, as argmax would
    d1, d2, d3 = dist[:, 0], dist[:, 1], dist[:, 2]
    far = np.maximum(np.maximum(d1, d2), d3)
    total = arc[:, 4]
    bent = far > (straight_tolerance(total, noise) if tolerance is None else tolerance * total)
    # the elbow/knee of a bent limb: where the lines through the stroke's first and last
    # segments meet (exact for a two-bone limb traced and resampled, wherever between the
    # points the joint lies): p0 + a (p1 - p0) = p4 - b (p4 - p3)
    ux, uy = dx[:, 0], dy[:, 0]
    wx, wy = dx[:, 3], dy[:, 3]
    det = ux * wy - uy * wx
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (cx * wy - cy * wx) / det
        b = (ux * cy - uy * cx) / det
        # the lines must meet ahead of both end segments and not far off the stroke; end
        # segments on one line (a straight stroke with its middle point dragged aside) meet
        # nowhere, though rounding gives their a and b any value
        crossing = np.abs(det) > PARALLEL_SINE * seg[:, 0] * seg[:, 3]
        good = bent & crossing & (a >= 1.0 - 1e-9) & (b >= 1.0 - 1e-9)
        good &= a * seg[:, 0] + b * seg[:, 3] <= 1.5 * total
        # a is inf where the end segments are parallel; those products are not picked
        kx = np.where(good, x[:, 0] + a * ux, np.nan)
        ky = np.where(good, y[:, 0] + a * uy, np.nan)
    # otherwise the stroke point farthest from the chord (ties to the first, as argmax)
    for k, d in ((3, d3), (2, d2), (1, d1)):
        pick = bent & ~good & (d >= far)
        kx = np.where(pick, x[:, k], kx)
        ky = np.where(pick, y[:, k], ky)
    upper = _norm(kx - x[:, 0], ky - y[:, 0])
    lower = _norm(x[:, 4] - kx, y[:, 4] - ky)
    # its arc position, between points 1 and 3 in proportion to the distances to them
    to1 = _norm(kx - x[:, 1], ky - y[:, 1])
    to3 = _norm(x[:, 3] - kx, y[:, 3] - ky)
    with np.errstate(invalid="ignore", divide="ignore"):
        between = arc[:, 1] + (arc[:, 3] - arc[:, 1]) * to1 / (to1 + to3)
    at_joint = np.where(
        good, between, np.where(d1 >= far, arc[:, 1], np.where(d2 >= far, arc[:, 2], arc[:, 3]))
    )
    # a limb drawn straight says nothing about where its elbow/knee is: it is marked by a
    # negative split (the proportions' position, for the flags) and a negative lower length
    # (minus its length along the stroke, which a bend just past STRAIGHT_TOLERANCE keeps,
    # so the depth does not jump there), and lifted as a whole (`bone_depths`, `limb_depths`)
    split = np.where(bent, at_joint, -total * np.asarray(upper_share)[:, None])
    upper = np.where(bent, upper, total)
    lower = np.where(bent, lower, -total)
    return arc, split, upper, lower


def _norm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """sqrt(a² + b²) with one temporary (np.hypot is several times slower here)."""
    out = a * a
    out += b * b
    return np.sqrt(out, out=out)


def _cumulative_rows(seg: np.ndarray) -> np.ndarray:
    """(..., 4, F) segment lengths -> (..., 5, F) arc lengths from 0, by explicit row adds
    (a cumsum over a middle axis is several times slower)."""
    arc = np.empty(seg.shape[:-2] + (seg.shape[-2] + 1, seg.shape[-1]))
    arc[..., 0, :] = 0.0
    for k in range(seg.shape[-2]):
        np.add(arc[..., k, :], seg[..., k, :], out=arc[..., k + 1, :])
    return arc


def _rows(parts: np.ndarray) -> np.ndarray:
    """(C, P, N, F) view of parts (F, P, N, C): free (and contiguous per row) for arrays made
    points-major by interpolate.evaluate and lift_parts, a strided view otherwise."""
    return parts.transpose(3, 1, 2, 0)


def measure_limbs(
    limbs: np.ndarray, upper_share: np.ndarray, noise: float = 0.0
) -> tuple[np.ndarray, ...]:
    """Limbs (F, L, 5, 2) and each limb's upper-bone share (L,) -> arc (F, L, 5), split (F, L)
    the elbow/knee's arc position, lengths (F, L, 2) drawn upper and lower bone lengths, for
    strokes with the keys' `noise` (`drawing_noise`)."""
    xy = _rows(np.asarray(limbs, dtype=float))
    arc, split, upper, lower = _limb_rows(xy[0], xy[1], upper_share, noise)
    return arc.transpose(2, 0, 1), split.T, np.stack([upper, lower], -1).transpose(1, 0, 2)


def torso_rows(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The torso measured from its points' rows x, y (5, F): arc (5, F), and the drawn
    lengths (F,) of the neck (points 0..1) and the trunk (1..4, shoulder to pelvis)."""
    tx, ty = x[1:] - x[:-1], y[1:] - y[:-1]
    seg = np.sqrt(tx * tx + ty * ty)
    bx, by = x[4] - x[1], y[4] - y[1]
    return _cumulative_rows(seg), seg[0], np.sqrt(bx * bx + by * by)


def measure(
    parts: np.ndarray,
    proportions: str = "adult",
    noise: float = 0.0,
    tolerance: float | None = None,
) -> Measure:
    """Measure parts (F, 5, 5, 2): drawn bone lengths and elbow/knee positions, for strokes
    with the keys' `noise` (`drawing_noise`; it decides how bent a limb must be to have its
    own elbow or knee), or with a limb read straight within a `tolerance` share of its length.
    The arrays of the result are points-major underneath, like the engine's."""
    xy = _rows(np.asarray(parts, dtype=float))
    x, y = xy[0], xy[1]  # (5 parts, 5 points, F)
    f = x.shape[-1]
    limb_arc, split, upper, lower = _limb_rows(
        x[1:], y[1:], upper_fraction(proportions), noise, tolerance
    )
    arc = np.empty(x.shape)
    arc[1:] = limb_arc
    lengths = np.empty((len(BONE_NAMES), f))
    arc[0], lengths[0], lengths[1] = torso_rows(x[0], y[0])
    lengths[2::2], lengths[3::2] = upper, lower
    return Measure(lengths.T, split.T, arc.transpose(2, 0, 1), noise)


def true_lengths(
    drawn_lengths: np.ndarray,
    proportions: str = "adult",
    key_lengths: np.ndarray | None = None,
    noise: float = 0.0,
    key_frames: np.ndarray | None = None,
) -> np.ndarray:
    """(10,) true bone lengths in canvas units from drawn lengths (F, 10) (NaN where undrawn)
    and the drawn lengths at the keys (K, 10) (default: every row is a key, one frame apart),
    the strokes' `noise` and the keys' frames as in `lengths_from_longest`."""
    # NaN only where a bone is never drawn
    longest = np.fmax.reduce(drawn_lengths, axis=0)
    if key_lengths is None:
        key_lengths, key_frames = drawn_lengths, np.arange(len(drawn_lengths))
    return lengths_from_longest(longest, proportions, key_lengths, noise, key_frames)


#: A bone whose drawn length varies less than this between keys is taken to be drawn flat.
STEADY_SPREAD = 0.02
#: ... and a limb whose reach varies less than that plus this many times the strokes' noise
#: (`drawing_noise`): a hand's strokes jitter the length along a stroke by about the noise
#: (chosen on the inner figure and the jittered flat test figure, docs/lifting.md, "Sixth
#: round: magnitudes"). Such a bone lies flat where drawn at its length (`depth_noise`).
STEADY_NOISE = 5.0
#: Keys in a row drawing a bone at its longest are one look at it when they are less than this
#: many frames apart (a third of a second): every frame a key, as traced video makes them,
#: draws the same moment many times.
SEPARATE_FRAMES = 10

#: A limb bone's length for lifting is lowered by this many times the drawing's noise
#: (`drawing_noise`), so that a bone drawn within noise of its length lies flat
#: (docs/lifting.md, "Drawing noise"; chosen on the inner figure at noise 0.3 %, 1 % and 2 %).
NOISE_MARGIN = 4.0
#: ... but never below this share of its solved length.
NOISE_FLOOR = 0.5
#: `drawing_noise` is rounded to this many steps a doubling (2^(1/4) = 1.19 apart).
NOISE_STEPS = 4


def _median(values: np.ndarray) -> float:
    """np.median of a 1-D array without NaN, to the bit, at a fraction of its cost on the few
    values an edit asks about (np.median's partition and mean are most of an edit's length
    solve)."""
    ordered = np.sort(values)
    mid = len(ordered) // 2
    if len(ordered) % 2:
        return float(ordered[mid])
    return float((ordered[mid - 1] + ordered[mid]) / 2.0)


def drawing_noise(key_parts: np.ndarray) -> float:
    """How far the keys' limb strokes (K, 5, 5, 2) stray from two straight bones, in canvas
    units: the median over the keys' drawn limbs of the middle point's distance from the nearer
    of the lines through the stroke's first and last segments. It is exactly 0 for a two-bone
    limb traced and resampled (wherever its elbow or knee lies, the middle point is on one of
    those lines) and about 0.9 times the points' jitter for a hand's (docs/lifting.md),
    rounded to NOISE_STEPS a doubling."""
    limbs = np.asarray(key_parts, dtype=float)[:, 1:]
    x, y = limbs[..., 0], limbs[..., 1]  # (K, 4, 5)

    def off_line(a: int, b: int) -> np.ndarray:
        dx, dy = x[..., b] - x[..., a], y[..., b] - y[..., a]
        cross = np.abs(dx * (y[..., 2] - y[..., a]) - dy * (x[..., 2] - x[..., a]))
        span = dx * dx + dy * dy
        # off by rounding only (a traced limb's middle point is on the line): 0
        return np.where(cross <= 1e-9 * span, 0.0, cross / np.sqrt(span))

    with np.errstate(invalid="ignore", divide="ignore"):
        stray = np.fmin(off_line(0, 1), off_line(3, 4))
    stray = stray[np.isfinite(stray)]
    noise = _median(stray) if stray.size else 0.0
    if noise <= 0.0:
        return 0.0
    # on a grid of NOISE_STEPS a doubling: the estimate is no surer than that, and an edit
    # that moves it a little then leaves every limb's length (and every frame's depth) as is
    return float(2.0 ** (np.round(NOISE_STEPS * np.log2(noise)) / NOISE_STEPS))


def limb_rows(key_lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each limb's drawings at the keys from their bone lengths (K, 10) (`Measure.lengths`):
    upper and lower bone lengths (K, 4) where the limb is drawn bent (NaN elsewhere), and the
    chord (K, 4) where it is drawn straight (NaN elsewhere)."""
    rows = np.asarray(key_lengths, dtype=float)
    up, lo = rows[:, 2::2], rows[:, 3::2]
    straight = lo < 0
    with np.errstate(invalid="ignore"):
        bent = lo >= 0
    return np.where(bent, up, np.nan), np.where(bent, lo, np.nan), np.where(straight, up, np.nan)


def lengths_from_longest(
    longest: np.ndarray,
    proportions: str = "adult",
    key_lengths: np.ndarray | None = None,
    noise: float = 0.0,
    key_frames: np.ndarray | None = None,
) -> np.ndarray:
    """(10,) true bone lengths: `solve_lengths`'s, without which bones it found steady."""
    return solve_lengths(longest, proportions, key_lengths, noise, key_frames)[0]


def depth_noise(noise: float, steady: np.ndarray) -> np.ndarray:
    """(10,) the noise each bone's depth is read with (`bone_depths`): the strokes' `noise`
    for the limbs' bones, 0 for a bone `steady` (10,) bool (`solve_lengths`: drawn the same in
    several keys, so taken at that length and lying flat where drawn so, noise or not) and
    for the torso's (its noise is not measured)."""
    out = np.where(np.asarray(steady, dtype=bool), 0.0, float(noise))
    out[:2] = 0.0
    return out


def solve_lengths(
    longest: np.ndarray,
    proportions: str = "adult",
    key_lengths: np.ndarray | None = None,
    noise: float = 0.0,
    key_frames: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(10,) true bone lengths, and (10,) bool the bones taken at their drawn length because
    they are drawn the same in several keys (steady: `depth_noise` lays them flat where drawn
    so), from the drawn bone lengths at the keys (K, 10) (`Measure.lengths`;
    without keys, from each bone's longest drawing (10,) taken as one key), solved jointly.

    The same person is in every key. Each drawn length is at most its true length: a limb
    drawn bent bounds its upper and lower bones, one drawn straight bounds their sum (where its
    elbow or knee lies it does not tell). Left and right share their lengths (each takes the
    longer side's bound), except a bone drawn bent at its longest (within STEADY_SPREAD) in two
    keys, or whose limb reaches its longest in two: it keeps its own, since a bone drawn at the
    same length twice is seen at its length, and the other side's longer bound would give it
    depth wherever it is drawn so. A bone, or a
    limb, drawn at the same length in two or more keys is taken at that length: a bone turning
    in depth would change its drawn length, and |dz| = sqrt(L² − l²) is so steep near l = L
    that a 1 % overestimate gives a bone drawn flat a depth of 14 % of its length. Otherwise
    the proportions (one scale for the animation, the median over bones, so one odd stroke
    does not inflate every depth) may lengthen a bone beyond its bound by at most 1 + 1/K² for
    K keys: a bone seen in one key may be foreshortened by up to 60 degrees there, and the
    more keys show it, the surer its longest drawing is its length (docs/lifting.md).

    `noise` (canvas units, `drawing_noise` of the keys): a hand's strokes jitter each drawn
    length, so the longest drawing overshoots the length and a bone drawn flat reads a little
    short, which |dz| turns into a large depth. With noise and several keys, a limb's reach
    is its longest drawing in one key (`_limb_bounds`), and the limbs' lengths are lowered by
    NOISE_MARGIN times the noise (at most to NOISE_FLOOR of them): a bone drawn within that of
    its length lies flat. Not with a single key: there the proportions give the lengths, no
    longest of several drawings overshoots, and the margin would flatten every limb drawn a
    little short of them. The torso's are kept (its noise is not measured). A limb drawn the
    same by such strokes has its reach within STEADY_NOISE times the noise more of its
    longest: it is steady, and lies flat where drawn at its length (`depth_noise`: the plain
    sqrt(L² − l²) instead of the mean over the lengths a noisy drawing allows, which is never
    0). 0 for exact strokes.

    `key_frames` (K,), the keys' frames: keys in a row that draw a bone at its longest less
    than SEPARATE_FRAMES apart are one look at it (every frame a key, as traced video makes
    them, draws the same moment again and again); without them every key is a look of its
    own."""
    if key_lengths is None or len(key_lengths) == 0:
        key_lengths = np.asarray(longest, dtype=float)[None]
    rows = np.asarray(key_lengths, dtype=float)
    views = len(rows)
    ratios = bone_ratios(proportions)
    share = upper_fraction(proportions)
    with np.errstate(all="ignore"):
        up, lo, chord = limb_rows(rows)
        total = np.where(np.isnan(chord), up + lo, chord)  # (K, 4) each limb's drawn reach
        # every column asked about below, reduced over the keys at once: the limbs' upper,
        # lower, chord and reach (4 each), then the neck and the trunk
        drawn = np.concatenate([up, lo, chord, total, rows[:, :2]], axis=1)  # (K, 18)
        top = np.fmax.reduce(drawn, axis=0)
        near = (1.0 - STEADY_SPREAD) * top
        # drawn at its longest at two separate times: keys in a row at it less than
        # SEPARATE_FRAMES apart (every frame a key) draw the same moment, one look
        high = drawn >= near
        new_look = high.copy()
        if key_frames is not None and len(rows) > 1:
            close = (np.diff(np.asarray(key_frames, dtype=float)) < SEPARATE_FRAMES)[:, None]
            new_look[1:] &= ~(high[:-1] & close)
        at_top = new_look.sum(axis=0) >= 2
        # drawn the same (within STEADY_SPREAD) in two or more keys; a limb's reach by a
        # hand's strokes within STEADY_NOISE times their noise more
        same = near.copy()
        same[12:16] -= STEADY_NOISE * noise
        alike = (np.isfinite(drawn).sum(axis=0) >= 2) & (np.fmin.reduce(drawn, axis=0) >= same)
        # each limb's own bounds, and the pair's (left and right are the same person)
        longest = top[:16]
        paired = np.fmax(longest[_LEFT], longest[_RIGHT])
        own = np.empty(N_BONES)
        own[:2] = top[16:]
        both = own.copy()
        noisy = noise > 0.0 and views > 1  # one key: the proportions give the lengths
        own[2::2], own[3::2] = _limb_bounds(longest.reshape(4, 4), share, noisy)
        both[2::2], both[3::2] = _limb_bounds(paired.reshape(4, 4), share, noisy)
        # a bone's own length where two of its keys draw it (or its limb, straight or bent)
        # at its longest (within STEADY_SPREAD), the pair's otherwise
        sure = np.zeros(N_BONES, dtype=bool)
        sure[2::2], sure[3::2] = at_top[0:4] | at_top[12:16], at_top[4:8] | at_top[12:16]
        own = np.where(sure & np.isfinite(own), own, both)
        # drawn the same in two or more keys: taken at that length
        steady = np.empty(N_BONES, dtype=bool)
        steady[:2] = alike[16:]
        steady[2::2] = alike[12:16] | alike[0:4]
        steady[3::2] = alike[12:16] | alike[4:8]
        scale_votes = both / ratios
        scale_votes = scale_votes[np.isfinite(scale_votes) & (scale_votes > 0)]
        scale = _median(scale_votes) if scale_votes.size else 1.0
        candidate = np.fmax(scale * ratios, both)
        cap = np.where(steady, own, own * (1.0 + 1.0 / views**2))
        solved = np.fmax(np.fmin(candidate, cap), own)
    if noisy:
        limbs = solved[2:]
        solved[2:] = np.fmax(limbs - NOISE_MARGIN * noise, NOISE_FLOOR * limbs)
    return solved, steady


#: Columns of the four limbs' longest drawings (upper, lower, chord, reach; 4 limbs each) and
#: of the same for the other limb of each pair.
_LEFT = np.arange(16)
_RIGHT = (_LEFT // 4) * 4 + [1, 0, 3, 2] * 4


def _limb_bounds(
    longest: np.ndarray, share: np.ndarray, noisy: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(4,) each limb's upper and lower bone lengths from its longest drawings at the keys
    (4, 4): bent upper and lower bones, straight chord and reach per limb (`limb_rows`; NaN
    where never drawn so): each bone at least its longest bent drawing, both grown alike to
    the longest reach; a limb never drawn bent split by `share` (4,). A `noisy` drawing's
    reach is the limb's longest drawing in one key (its two bones' longest drawings, from
    different keys, each overshoot by the noise: where the elbow lies is the noisiest thing a
    stroke gives), and its bones are scaled to it, shorter as well as longer."""
    bound_up, bound_lo, chord, total = longest
    reach = total if noisy else np.fmax(chord, bound_up + bound_lo)
    reach = np.where(np.isnan(reach), total, reach)
    bent_sum = bound_up + bound_lo
    grow = np.where(bent_sum > 0, reach / bent_sum, np.nan)
    limb_up = np.where(np.isfinite(grow), bound_up * grow, reach * share)
    limb_lo = np.where(np.isfinite(grow), bound_lo * grow, reach * (1.0 - share))
    return limb_up, limb_lo


def facing_at_keys(key_parts: np.ndarray) -> np.ndarray:
    """(K,) int8: +1 where the figure faces the viewer, -1 where it turns its back, from the
    keys' parts (K, 5, 5, 2). A figure facing the viewer has its left limbs on the screen's
    right (which is how drawn strokes are named); the arms and the legs each vote by which
    side their left limb lies on (its points after the root, on average), and the figure
    turns its back only when the votes say so, so one crossed pair (folded arms, crossed legs)
    next to an uncrossed one does not turn it round. Undrawn limbs do not vote."""
    return np.where(side_votes(key_parts) < 0, -1, 1).astype(np.int8)


def rule_signs(
    key_parts: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    facing: np.ndarray | None = None,
) -> np.ndarray:
    """(K, 10) the fixed rule's guess at the keys, used where the pose prior has no data:
    DEFAULT_SIGNS, with the trunk leaning forward where it is tilted out of the picture
    plane by more than it can lean back (TRUNK_EXTENSION_DEG), all reversed where the figure
    turns its back (`facing`, by default `facing_at_keys`)."""
    k = len(key_parts)
    signs = np.broadcast_to(DEFAULT_SIGNS, (k, N_BONES)).copy()
    trunk = np.asarray(key_lengths, dtype=float)[:, 1]
    length = float(np.asarray(lengths)[1])
    upright = np.cos(np.radians(TRUNK_EXTENSION_DEG)) * length
    with np.errstate(invalid="ignore"):
        signs[:, 1] = np.where(trunk < upright, -DEFAULT_SIGNS[1], DEFAULT_SIGNS[1])
    signs *= (facing_at_keys(key_parts) if facing is None else facing)[:, None]
    return signs


def sign_probabilities(
    key_parts: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    facing: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The pose prior's view of keys' parts (K, 5, 5, 2), drawn bone lengths (K, 10) and true
    lengths (10,), in the keys' own frame: P(toward) of the torso's bones (K, 2), of each
    limb's upper bone (K, 4) and of its lower bone given the upper away or toward (K, 4, 2)
    (NaN where the prior has no data), the rule's signs (K, 10) to fall back on, and the mean
    depth error (K, 4, len(SHARES), len(SIGN_PAIRS)) of each reading of each limb were it
    drawn straight (`pose_prior.straight_costs`).
    `facing` (K,) +1/-1: whether each key faces the viewer or turns its back (by default
    `facing_at_keys`; the evaluator passes the keys' facing, set or guessed over the keys)."""
    facing = facing_at_keys(key_parts) if facing is None else np.asarray(facing)
    c = cells(key_parts, key_lengths, lengths, facing)
    prior = load_prior()
    torso, upper, lower = probabilities(prior, c)
    rule = rule_signs(key_parts, key_lengths, lengths, facing)
    back = (c.zflip < 0)[:, None]
    # back to the keys' frame: a figure turned round has its depths reversed
    torso = np.where(back, 1.0 - torso, torso)
    upper = np.where(back, 1.0 - upper, upper)
    lower = np.where(back[..., None], 1.0 - lower[..., ::-1], lower)
    return torso, upper, lower, rule, _own_frame(straight_costs(prior, c) + _TIES, c.zflip[None])


#: SIGN_PAIRS reversed (both signs flipped): a figure turned round reads them so.
_FLIPPED_PAIRS = [SIGN_PAIRS.index((-a, -b)) for a, b in SIGN_PAIRS]
_PAIR_SIGNS = np.array(SIGN_PAIRS, dtype=np.int8)
#: Readings that tie (a bone lying flat has either sign) are told apart in the canonical frame,
#: so that a figure turned round gets the turned-round reading.
_TIES = 1e-9 * (
    np.arange(len(SIGN_PAIRS))[None] + len(SIGN_PAIRS) * np.arange(len(SHARES))[:, None]
)


def _own_frame(costs: np.ndarray, zflip: np.ndarray) -> np.ndarray:
    """Straight readings' costs (..., K, 4, shares, sign pairs) from the canonical frame to
    the keys' own (`zflip` (..., K)): a figure turned round has both signs of every pair
    reversed."""
    return np.where((zflip < 0)[..., None, None, None], costs[..., _FLIPPED_PAIRS], costs)


def automatic_signs(
    key_parts: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    facing: np.ndarray | None = None,
) -> np.ndarray:
    """(K, 10) the guessed sign of each bone at the keys, from their drawing: parts
    (K, 5, 5, 2), drawn bone lengths (K, 10) and true lengths (10,). Each limb bone takes the
    side on which the pose prior (`pose_prior`, fitted on CMU mocap) puts more depth for a
    bone drawn like it, a lower bone given its upper bone's sign; where the prior has no data,
    the fixed rule (`rule_signs`). A bent limb whose two signs would bend its elbow or knee
    backwards (`hinge_bends`, from both bones' foreshortening) takes the likeliest pair that
    flexes it instead. The torso's two bones take the fixed rule's signs. A limb's
    guess depends on its own drawing, its lengths and the figure's facing only, the torso's on
    the torso only."""
    return _automatic(key_parts, key_lengths, lengths, facing)[0]


def _automatic(
    key_parts: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    facing: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """`automatic_signs`, and the straight readings' costs it looked at (`sign_probabilities`)."""
    facing = facing_at_keys(key_parts) if facing is None else np.asarray(facing)
    _, upper, lower, rule, costs = sign_probabilities(key_parts, key_lengths, lengths, facing)
    # the torso keeps the rule's signs (head forward of the shoulders, the trunk upright with
    # the hips a little forward, leaning forward past TRUNK_EXTENSION_DEG), not the prior's
    # torso cells: with each fitted performer left out in turn and the prior fitted on the
    # other two, the cells put the neck's and the trunk's depth on the wrong side more often
    # than the rule (the lift erred 0.770 of flat with them, 0.753 with the rule;
    # docs/lifting.md). `readings` still orders a torso's other readings by the prior.
    signs = rule.copy()
    up = choose(upper, rule[:, 2::2])
    lo_p = np.where(up > 0, lower[..., 1], lower[..., 0])
    signs[:, 2::2] = up
    signs[:, 3::2] = choose(lo_p, rule[:, 3::2])
    signs[:, 2:] = _hinged(
        signs[:, 2:], upper, lower, rule, key_parts, key_lengths, lengths, facing
    )
    # a limb drawn straight: the reading that errs least on motion drawn like it
    best = _PAIR_SIGNS[np.argmin(costs[0].min(axis=2), axis=-1)]  # (K, 4, 2)
    straight = (np.asarray(key_lengths, dtype=float)[:, 3::2] < 0)[..., None]
    limbs = signs[:, 2:].reshape(-1, 4, 2)
    signs[:, 2:] = np.where(straight, best, limbs).reshape(-1, 8)
    return signs, costs


#: How likely the fixed rule's sign is taken to be where the pose prior has no data (for
#: ordering the readings of `readings`, and a bent limb's pairs in `_hinged`).
RULE_CONFIDENCE = 0.6


#: Which way each limb's elbow or knee flexes about the screen's left-right axis, for a figure
#: facing the viewer (+z toward it, y up): a knee takes the shin back from the thigh, an elbow
#: the forearm forward from the upper arm (`hinge_bends`).
FLEXION = np.array([-1.0, -1.0, 1.0, 1.0])


def _hinge_terms(
    key_parts: np.ndarray, key_lengths: np.ndarray, lengths: np.ndarray, facing: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each limb's (K, 4) upper and lower bones' drawn vertical reach ty, sy, and their depths
    toward the viewer z_up, z_lo: the foreshortening's sqrt(L² − l²) times `facing` (the
    canonical frame) and FLEXION over the product of the bones' lengths, so that the elbow or
    knee's bend is ty (b z_lo) − (a z_up) sy for signs a, b (`hinge_bends`). The elbow or
    knee is where the drawn bone lengths put it: the triangle on the stroke's chord, on the
    side the stroke bends (a two-bone stroke lies on one side of its chord)."""
    parts = key_parts[:, 1:]  # (K, 4, 5, 2)
    l1, l2 = key_lengths[:, 2::2], key_lengths[:, 3::2]
    chord = parts[:, :, 4] - parts[:, :, 0]
    cx, cy = chord[..., 0], chord[..., 1]
    inner = (parts[:, :, 1:4] - parts[:, :, :1]).sum(2)  # the inner points' crosses, summed
    side = cx * inner[..., 1] - cy * inner[..., 0]
    # no errstate (it costs more than the rest): floors keep the divisions finite, and NaN
    # (a limb not drawn) passes through without a warning
    chord2 = np.maximum(cx * cx + cy * cy, 1e-300)
    l1s, l2s = l1 * l1, l2 * l2
    along = 0.5 * (l1s - l2s + chord2)  # times the chord's length
    off = np.copysign(np.sqrt(np.maximum(l1s * chord2 - along * along, 0.0)), side)
    # the elbow's height above the shoulder: along the chord, then off it to the bend's side
    ty = (along * cy + off * cx) / chord2
    sy = cy - ty
    up, lo = lengths[2::2], lengths[3::2]
    scale = facing[:, None] * (FLEXION / np.maximum(up * lo, 1e-300))
    z_up = np.sqrt(np.maximum(up * up - l1s, 0.0)) * scale
    z_lo = np.sqrt(np.maximum(lo * lo - l2s, 0.0)) * scale
    return ty, sy, z_up, z_lo


def _bend(ty: np.ndarray, sy: np.ndarray, z_up: np.ndarray, z_lo: np.ndarray, a, b) -> np.ndarray:
    """The elbow or knee's bend for the bones' signs `a`, `b` (broadcast), from
    `_hinge_terms`: positive where the joint flexes the way it can (`hinge_bends`)."""
    return ty * (b * z_lo) - (a * z_up) * sy


def hinge_bends(
    key_parts: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    facing: np.ndarray,
) -> np.ndarray:
    """(K, 4 limbs, 4 sign pairs) how each bent limb's elbow or knee would bend about the
    screen's left-right axis for each of its bones' sign pairs (SIGN_PAIRS, in the keys' own
    frame; `facing` (K,) +1/-1): the cross product of the upper and lower bones' 3D directions
    from their drawn vertical reach and the foreshortening's |dz| = sqrt(L² − l²), in units
    of the bones' lengths, times FLEXION, so that it is positive where the joint flexes the
    way it can and negative where the pair bends it backwards (a knee or elbow straightened
    past straight). NaN for limbs drawn straight or not drawn."""
    rows = np.asarray(key_lengths, dtype=float)
    ty, sy, z_up, z_lo = _hinge_terms(
        np.asarray(key_parts, dtype=float),
        rows,
        np.asarray(lengths, dtype=float),
        np.asarray(facing, dtype=float),
    )
    a, b = _PAIR_SIGNS[:, 0], _PAIR_SIGNS[:, 1]
    bend = _bend(ty[..., None], sy[..., None], z_up[..., None], z_lo[..., None], a, b)
    return np.where((rows[:, 3::2] >= 0)[..., None], bend, np.nan)


def _hinged(
    limbs: np.ndarray,
    upper: np.ndarray,
    lower: np.ndarray,
    rule: np.ndarray,
    key_parts: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    facing: np.ndarray,
) -> np.ndarray:
    """The limbs' signs (K, 8) with each bent limb whose chosen pair bends its elbow or knee
    backwards (`hinge_bends` < 0) given the likeliest pair that does not (P(upper) times
    P(lower | upper), the rule's at RULE_CONFIDENCE where the prior has no data); kept where
    every pair does. `facing` (K,) +1/-1."""
    parts = np.asarray(key_parts, dtype=float)
    rows = np.asarray(key_lengths, dtype=float)
    ty, sy, z_up, z_lo = _hinge_terms(parts, rows, np.asarray(lengths, dtype=float), facing)
    a, b = limbs[:, 0::2], limbs[:, 1::2]
    backwards = (_bend(ty, sy, z_up, z_lo, a, b) < 0.0) & (rows[:, 3::2] >= 0)
    if not backwards.any():  # the usual case: every guess flexes its joints
        return limbs
    k = len(limbs)
    rule_p = np.where(rule[:, 2:] > 0, RULE_CONFIDENCE, 1.0 - RULE_CONFIDENCE)
    p_up = np.where(np.isnan(upper), rule_p[:, 0::2], upper)[..., None]
    p_lo = np.where(np.isnan(lower), rule_p[:, 1::2, None], lower)  # (K, 4, 2: given away/toward)
    pa, pb = _PAIR_SIGNS[:, 0], _PAIR_SIGNS[:, 1]
    lo_given = np.where(pa > 0, p_lo[..., 1, None], p_lo[..., 0, None])
    like = np.where(pa > 0, p_up, 1.0 - p_up) * np.where(pb > 0, lo_given, 1.0 - lo_given)
    # pairs that tie are told apart in the canonical frame, so that a figure turned round
    # gets the turned-round pair
    canonical = np.where((facing < 0)[:, None], _FLIPPED_PAIRS, np.arange(len(SIGN_PAIRS)))
    like = like - 1e-12 * canonical[:, None, :]
    bends = _bend(ty[..., None], sy[..., None], z_up[..., None], z_lo[..., None], pa, pb)
    ok = bends >= 0.0
    best = _PAIR_SIGNS[np.argmax(np.where(ok, like, -1.0), axis=-1)]  # (K, 4, 2)
    swap = (backwards & ok.any(-1))[..., None]
    return np.where(swap, best, limbs.reshape(k, 4, 2)).reshape(k, 8).astype(limbs.dtype)


def key_shares(
    key_signs: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    costs: np.ndarray,
) -> np.ndarray:
    """(K, 5) for each bone pair (neck and trunk, then each limb's), the share of a limb drawn
    straight's shortfall its upper bone takes at each key, for its bones' signs (K, 10),
    guessed or flagged alike (so a reading's flags lift as the guess did): the share that errs
    least on the motion drawn like it whose bones point that way (`costs[1]`,
    `sign_probabilities`). Where the limb is drawn bent, and for the torso, the share that
    foreshortens both bones alike."""
    lengths = np.asarray(lengths, dtype=float)
    alike = np.concatenate([[np.nan], lengths[2::2] / (lengths[2::2] + lengths[3::2])])
    pair = ((key_signs[:, 2::2] < 0) * 2 + (key_signs[:, 3::2] < 0)).astype(int)  # SIGN_PAIRS
    k = np.arange(len(key_signs))[:, None]
    best = np.asarray(SHARES)[np.argmin(costs[1][k, np.arange(4)[None, :], :, pair], axis=-1)]
    straight = np.asarray(key_lengths, dtype=float)[:, 3::2] < 0
    out = np.broadcast_to(alike, (len(key_signs), 5)).copy()
    out[:, 1:] = np.where(straight, best, out[:, 1:])
    return out


def readings(
    parts: np.ndarray,
    lengths: np.ndarray,
    part: int,
    proportions: str = "adult",
    noise: float = 0.0,
    turn: int | None = None,
    bone_noise: np.ndarray | None = None,
) -> list[np.ndarray]:
    """The readings of one part of a key, most likely first: each is that part's per-segment
    depth flags (4,) int8 (+1 toward, -1 away), one per way its two bones (neck and trunk,
    or upper and lower bone) can point. `parts` (5, 5, 2) is the key's drawing, `lengths`
    (10,) the animation's true lengths (`Evaluator.true_lengths`), `noise` its keys'
    `drawing_noise` (how bent a stroke must be to have its own elbow or knee). The first is
    the automatic guess; readings that differ only in the sign of a bone lying flat look the
    same in 3D and are given once. After the first, a bent limb's pairs that flex its elbow or
    knee (`hinge_bends`) come before those that bend it backwards, each by likelihood: the pose
    prior's (a lower bone given its upper bone's sign),
    the fixed rule's at RULE_CONFIDENCE where it has no data; a limb drawn straight has its
    readings ordered by the depth error each makes on motion drawn like it (its bones' share
    of the shortfall as `key_shares` gives it). `turn` +1/-1: whether the key faces the viewer
    or turns its back, as the animation reads it (`Evaluator.key_turn`; by default from the
    key's own limbs, `facing_at_keys`), so that reading 1 is what the view shows.
    `bone_noise` (10,): the noise each bone's depth is read with (`Evaluator.depth_noise`,
    `depth_noise`: none for a bone drawn the same in several keys, which lies flat where drawn
    so); by default `noise` for every bone."""
    parts = np.asarray(parts, dtype=float)[None]
    m = measure(parts, proportions, noise)
    facing = facing_at_keys(parts) if turn is None else np.array([turn], np.int8)
    torso, upper, lower, rule, costs = sign_probabilities(parts, m.lengths, lengths, facing)
    rule_p = np.where(rule[0] > 0, RULE_CONFIDENCE, 1.0 - RULE_CONFIDENCE)
    first, second = (0, 1) if part == 0 else (2 * part, 2 * part + 1)
    abs_dz = bone_depths(m.lengths, lengths, noise=noise if bone_noise is None else bone_noise)[0]
    flat = ~(abs_dz > 1e-6 * np.asarray(lengths, dtype=float))
    choices: list[tuple[float, int, int]] = []
    straight = part > 0 and m.lengths[0, second] < 0
    for s_a in (1, -1):
        for s_b in (1, -1):
            if part == 0:
                p_a, p_b = torso[0, 0], torso[0, 1]
            else:
                p_a = upper[0, part - 1]
                p_b = lower[0, part - 1, 1 if s_a > 0 else 0]
            p_a = rule_p[first] if np.isnan(p_a) else p_a
            p_b = rule_p[second] if np.isnan(p_b) else p_b
            like = (p_a if s_a > 0 else 1 - p_a) * (p_b if s_b > 0 else 1 - p_b)
            if straight:
                like = -float(costs[0][0, part - 1, :, SIGN_PAIRS.index((s_a, s_b))].min())
            choices.append((float(like), s_a, s_b))
    auto = automatic_signs(parts, m.lengths, lengths, facing)[0]
    # an elbow or knee bent backwards is unlikely whatever the cells say (`hinge_bends`)
    bends = hinge_bends(parts, m.lengths, lengths, facing)
    backwards = {
        pair: part > 0 and bool(bends[0, part - 1, i] < 0.0) for i, pair in enumerate(SIGN_PAIRS)
    }
    # the automatic guess first (it may differ from the likeliest product where probabilities
    # tie or its hinge says otherwise), then the pairs that bend the joint as it bends, then
    # by likelihood
    choices.sort(
        key=lambda c: (
            not (c[1] == auto[first] and c[2] == auto[second]),
            backwards[(c[1], c[2])],
            -c[0],
        )
    )
    out: list[np.ndarray] = []
    seen: set[tuple[int, int]] = set()
    for _, s_a, s_b in choices:
        look = (0 if flat[first] else s_a, 0 if flat[second] else s_b)
        if look in seen:
            continue
        seen.add(look)
        out.append(_part_flags(m, part, s_a, s_b))
    return out


def _part_flags(m: Measure, part: int, s_a: int, s_b: int) -> np.ndarray:
    """Per-segment flags (4,) of `part` of the single frame measured by `m` for its two
    bones' signs: the neck is segment 0 of the torso, a limb's segments belong to the bone
    their middle lies in."""
    if part == 0:
        return np.array([s_a, s_b, s_b, s_b], dtype=np.int8)
    arc = m.arc[0, part]
    mids = 0.5 * (arc[:-1] + arc[1:])
    split = abs(float(m.split[0, part - 1]))
    return np.where(mids < split, s_a, s_b).astype(np.int8)


def bone_signs_at_keys(
    key_depth: np.ndarray,
    key_split: np.ndarray,
    key_arc: np.ndarray,
    key_parts: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    facing: np.ndarray | None = None,
    yaw: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(K, 10) sign of each bone at the keys from their per-segment flags (K, 5, 4): a bone
    takes the sign of the flags of the segments whose middle lies in it, else the guess from
    the key's drawing (`automatic_signs` of its parts (K, 5, 5, 2), drawn bone lengths (K, 10)
    and the true lengths (10,)), a factor in [-1, 1] for keys turned sideways (`yaw` (K,)
    degrees, `facing.turned_signs`); and (K, 5) each bone pair's share of a straight limb's
    shortfall for those signs (`key_shares`). `key_split` (K, 4) and `key_arc` (K, 5, 5) are
    the keys' Measure."""
    key_depth = np.asarray(key_depth, dtype=np.int8)
    k = len(key_depth)
    signs, costs = _automatic(key_parts, key_lengths, lengths, facing)
    if yaw is not None:
        signs = turned_signs(signs, yaw)
    # torso: segment 0 is the neck, segments 1..3 the trunk
    neck = key_depth[:, 0, 0]
    trunk = key_depth[:, 0, 1:].sum(-1)
    signs[:, 0] = np.where(neck != 0, np.sign(neck), signs[:, 0])
    signs[:, 1] = np.where(trunk != 0, np.sign(trunk), signs[:, 1])
    mids = 0.5 * (key_arc[:, 1:, :-1] + key_arc[:, 1:, 1:])  # (K, 4 limbs, 4 segments)
    in_upper = mids < np.abs(key_split)[..., None]
    flags = key_depth[:, 1:].astype(int)
    upper = np.where(in_upper, flags, 0).sum(-1)
    lower = np.where(~in_upper, flags, 0).sum(-1)
    limb = signs[:, 2:].reshape(k, 4, 2)
    limb[..., 0] = np.where(upper != 0, np.sign(upper), limb[..., 0])
    limb[..., 1] = np.where(lower != 0, np.sign(lower), limb[..., 1])
    signs[:, 2:] = limb.reshape(k, 8)
    return signs, key_shares(signs, key_lengths, lengths, costs)


#: A limb drawn straight whose stroke still bends a little takes the share of its shortfall
#: that bend measures, weighted by stray² / (stray² + (BEND_NOISE × noise)²) (`bent_shares`):
#: a stray of a few times the strokes' noise is a real bend. Chosen on the inner figure
#: (docs/lifting.md, "Seventh round").
BEND_NOISE = 2.0


def bent_shares(
    shares: np.ndarray,
    key_parts: np.ndarray,
    key_lengths: np.ndarray,
    lengths: np.ndarray,
    noise: float = 0.0,
) -> np.ndarray:
    """(K, 5) each bone pair's share of a straight limb's shortfall at the keys (`shares`,
    `key_shares`: the pose prior's for the bones' signs), moved towards the share the
    stroke's own bend measures: the keys' limbs (`key_parts` (K, 5, 5, 2)) read bent however
    slightly (`_limb_rows` with no tolerance) give each bone a drawn length, and each bone's
    shortfall from its true length (`lengths` (10,)) is its part of the whole. The weight is
    stray² / (stray² + (BEND_NOISE × noise)²) of the stroke's farthest inner point's stray
    from its chord: 1 on exact strokes (a traced limb's slightest bend gives its knee away),
    less where the strokes' `noise` (`drawing_noise`) could make that bend. Limbs drawn bent
    (`key_lengths` (K, 10), `Measure.lengths`), drawn at their full reach, or with no bend at
    all (or one of rounding only) keep `shares`."""
    shares = np.array(shares, dtype=float)
    rows = np.asarray(key_lengths, dtype=float)
    if len(rows) == 0:
        return shares
    limbs = np.asarray(key_parts, dtype=float)[:, 1:]
    x, y = limbs[..., 0], limbs[..., 1]  # (K, 4, 5)
    cx, cy = x[..., 4] - x[..., 0], y[..., 4] - y[..., 0]
    span = cx * cx + cy * cy  # the chord squared
    # the inner points' distances from the chord, times the chord
    off = (x[..., 1:4] - x[..., :1]) * cy[..., None] - (y[..., 1:4] - y[..., :1]) * cx[..., None]
    np.abs(off, out=off)
    far = np.maximum(np.maximum(off[..., 0], off[..., 1]), off[..., 2])
    with np.errstate(invalid="ignore"):
        # read straight, and bent by more than rounding (1e-9 of the chord: drawing_noise)
        pick = (rows[:, 3::2] < 0) & (far > 1e-9 * span)
    if not pick.any():
        return shares
    k, limb = np.nonzero(pick)
    # those limbs read bent however slightly: where their end segments' lines meet
    _, _, up, lo = _limb_rows(x[k, limb].T[None], y[k, limb].T[None], np.ones(1), tolerance=0.0)
    stray = far[k, limb] / np.sqrt(span[k, limb])
    lengths = np.asarray(lengths, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        d_up = np.maximum(lengths[2 + 2 * limb] - up[0], 0.0)
        d_lo = np.maximum(lengths[3 + 2 * limb] - lo[0], 0.0)
        measured = d_up / (d_up + d_lo)
        weight = stray * stray / (stray * stray + (BEND_NOISE * noise) ** 2)
        ok = (lo[0] >= 0) & (d_up + d_lo > 0) & np.isfinite(measured)
    k, col = k[ok], limb[ok] + 1
    shares[k, col] += weight[ok] * (measured[ok] - shares[k, col])
    return shares


#: Between two keys whose signs differ, a bone that comes within this fraction of its length
#: of lying flat changes side there; one that never does turns over gradually instead.
FLAT_FRACTION = 0.05


def signs_over_time(
    frames: np.ndarray,
    key_frames: np.ndarray,
    key_signs: np.ndarray,
    abs_dz: np.ndarray,
    lengths: np.ndarray,
) -> np.ndarray:
    """(F, 10) sign factors in [-1, 1] at `frames` (F,), consistent between keys: where two
    consecutive keys agree their sign holds; where they differ, the bone changes side at its
    flattest frame between them when it comes near flat there (|dz| <= FLAT_FRACTION of its
    length, so z hardly moves), and otherwise turns over linearly in time, so depth never
    jumps. `abs_dz` (F, 10) is |dz| at `frames`, which must cover every key interval they
    touch; `lengths` (10,) the true lengths."""
    if len(key_frames) == 0:
        return np.broadcast_to(DEFAULT_SIGNS, abs_dz.shape).astype(float)
    nxt = np.clip(np.searchsorted(key_frames, frames, side="left"), 0, len(key_frames) - 1)
    prev = np.clip(np.searchsorted(key_frames, frames, side="right") - 1, 0, len(key_frames) - 1)
    signs_f = np.where(
        (frames >= key_frames[prev])[:, None], key_signs[prev], key_signs[nxt]
    ).astype(float)
    differ = np.nonzero((key_signs[:-1] != key_signs[1:]).any(axis=1))[0]
    for j in differ:  # only intervals whose keys disagree; there are few
        inside = np.nonzero((frames > key_frames[j]) & (frames < key_frames[j + 1]))[0]
        if inside.size == 0:
            continue
        sa, sb = key_signs[j].astype(float), key_signs[j + 1].astype(float)
        dz = np.where(np.isfinite(abs_dz[inside]), abs_dz[inside], np.inf)
        flattest = np.argmin(dz, axis=0)
        near_flat = dz[flattest, np.arange(dz.shape[1])] <= FLAT_FRACTION * lengths
        after = np.arange(inside.size)[:, None] >= flattest[None, :]
        t = ((frames[inside] - key_frames[j]) / (key_frames[j + 1] - key_frames[j]))[:, None]
        switched = np.where(after, sb, sa)
        blended = sa + (sb - sa) * t
        signs_f[inside] = np.where(sa == sb, sa, np.where(near_flat, switched, blended))
    return signs_f


#: A bent limb's drawn bone lengths stray by about this many times the strokes' noise
#: (`drawing_noise`): where the lines through a stroke's end segments meet moves by more than
#: its points do (2.4–2.7 times, measured in the fifth round: docs/lifting.md). A straight
#: limb's drawn length is taken to stray as much (its chord strays less, but its reach is
#: the longest of several noisy drawings).
BENT_LENGTH_NOISE = 2.5
#: The grids of `_expected_depths`: |dz| / L, and the drawn length over L.
_DEPTH_GRID = np.linspace(0.0, 1.0, 257)
_DRAWN_GRID = np.linspace(0.0, 2.0, 401)


@lru_cache(maxsize=64)
def _expected_depths(spread: float) -> np.ndarray:
    """E[|dz| / L] on _DRAWN_GRID (drawn length over L) for a bone drawn with a Gaussian error
    of `spread` L, pointing any way (|dz| / L uniform in [0, 1], as for directions uniform on
    the sphere): the mean of sqrt(1 − r²) over the true drawn share r the drawing allows."""
    r = np.sqrt(1.0 - _DEPTH_GRID**2)
    weight = np.exp(-0.5 * ((_DRAWN_GRID[:, None] - r[None, :]) / spread) ** 2)
    total = weight.sum(axis=1)
    return np.where(total > 0, weight @ _DEPTH_GRID / np.where(total > 0, total, 1.0), 0.0)


def expected_depths(drawn: np.ndarray, length: float, noise: float) -> np.ndarray:
    """|dz| of a bone `length` long drawn bent `drawn` long (any shape) by strokes with
    `noise` (> 0): the mean over the lengths the drawing allows (`_expected_depths`, its
    spread BENT_LENGTH_NOISE times the noise), looked up in a table made once per spread."""
    table = _expected_depths(BENT_LENGTH_NOISE * noise / length)
    return length * np.interp(np.asarray(drawn, dtype=float) / length, _DRAWN_GRID, table)


def bone_depths(
    drawn: np.ndarray,
    lengths: np.ndarray,
    shares: np.ndarray | None = None,
    noise: float | np.ndarray = 0.0,
) -> np.ndarray:
    """|dz| (n, B) of B bones from their drawn lengths (n, B) (`Measure.lengths` columns) and
    true lengths (B,): sqrt(L² − l²); for a limb drawn straight (its lower column holds minus
    its chord, its upper the chord) its shortfall from its reach is shared between its bones,
    the upper taking `shares` (n, B / 2) of it (`pose_prior.straight_depths`; by default both
    bones foreshortened alike). Columns come in pairs (neck/trunk, upper/lower) from column 0.
    With the strokes' `noise` (`Measure.noise`), a limb drawn bent has each bone's |dz| the
    mean over the lengths its noisy drawing allows (`expected_depths`: sqrt(L² − l²) is so
    steep near l = L that its value at a noisy l overstates the depth), and one drawn straight
    is shortened as a whole alike, for its reach, before its bones share it; it applies to
    the limbs' columns of all ten bones (the torso's noise is not measured), else to every
    pair (one limb's). `noise` may be per bone (B,) (`depth_noise`): a bone with none keeps
    sqrt(L² − l²), and a straight limb is shortened whole only if both its bones have some."""
    drawn = np.asarray(drawn, dtype=float)
    lengths = np.asarray(lengths, dtype=float)
    per_bone = np.broadcast_to(np.asarray(noise, dtype=float), drawn.shape[-1:])
    with np.errstate(invalid="ignore"):
        abs_dz = np.sqrt(np.maximum(lengths**2 - drawn**2, 0.0))
        chord = drawn[:, 0::2]  # a straight limb's length along its stroke
        if drawn.shape[-1] >= 2 and (per_bone > 0.0).any():
            chord = chord.copy()
            first = 2 if drawn.shape[-1] == N_BONES else 0
            for col in range(first, drawn.shape[-1], 2):
                l_up, l_lo = float(lengths[col]), float(lengths[col + 1])
                if not (l_up > 0 and l_lo > 0):
                    continue
                bent = drawn[:, col + 1] >= 0
                n_up, n_lo = float(per_bone[col]), float(per_bone[col + 1])
                for c, length, n in ((col, l_up, n_up), (col + 1, l_lo, n_lo)):
                    if n > 0.0:
                        expected = expected_depths(drawn[:, c], length, n)
                        abs_dz[:, c] = np.where(bent, expected, abs_dz[:, c])
                if n_up > 0.0 and n_lo > 0.0:
                    reach = l_up + l_lo
                    whole = expected_depths(chord[:, col // 2], reach, max(n_up, n_lo))
                    chord[:, col // 2] = np.sqrt(np.maximum(reach * reach - whole * whole, 0.0))
        abs_dz[np.isnan(drawn)] = np.nan
        if drawn.shape[-1] >= 2:
            lo = drawn[:, 1::2]
            straight = lo < 0
            if straight.any():
                up_len, lo_len = lengths[0::2], lengths[1::2]
                if shares is None:
                    shares = up_len / (up_len + lo_len)
                dz_up, dz_lo, _ = straight_depths(chord, up_len, lo_len, shares)
                abs_dz[:, 0::2] = np.where(straight, dz_up, abs_dz[:, 0::2])
                abs_dz[:, 1::2] = np.where(straight, dz_lo, abs_dz[:, 1::2])
    return abs_dz


def signed_depths(
    drawn: np.ndarray,
    lengths: np.ndarray,
    frames: np.ndarray,
    key_frames: np.ndarray,
    key_signs: np.ndarray,
    key_shares: np.ndarray | None = None,
    noise: float | np.ndarray = 0.0,
) -> np.ndarray:
    """Signed depths dz (n, B) of B bones (`bone_depths` of their drawn lengths (n, B) and true
    lengths (B,), the limbs' strokes' `noise`, or each bone's: `depth_noise`), at `frames` (n,), with signs made consistent
    over time from the keys' signs (K, B) by `signs_over_time`, and a straight limb's shares
    (K, B / 2) (`key_shares`) linear in time between the keys."""
    shares = None
    if key_shares is not None and len(key_frames):
        frames_f = np.asarray(frames, dtype=float)
        shares = np.stack(
            [np.interp(frames_f, key_frames, col) for col in np.asarray(key_shares).T], axis=1
        )
    abs_dz = bone_depths(drawn, lengths, shares, noise)
    return abs_dz * signs_over_time(frames, key_frames, key_signs, abs_dz, lengths)


def _effective_split(
    split: np.ndarray,
    total: np.ndarray,
    dz_up: np.ndarray,
    dz_lo: np.ndarray,
    up_len: np.ndarray,
    lo_len: np.ndarray,
) -> np.ndarray:
    """The elbow/knee's arc position: `split` where the limb is drawn bent; where it is drawn
    straight (negative split) where its bones' depths and lengths put it (each bone drawn
    sqrt(L² − dz²) long)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.sqrt(np.maximum(up_len**2 - dz_up**2, 0.0))
        b = np.sqrt(np.maximum(lo_len**2 - dz_lo**2, 0.0))
        both = a + b
        straight = np.where(both > 0, total * a / np.where(both > 0, both, 1.0), -split)
        return np.where(split < 0, straight, split)


def lift_parts(parts: np.ndarray, m: Measure, dz: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """3D parts (F, 5, 5, 3) from 2D parts (F, 5, 5, 2), their measure, the bones' signed
    depths dz (F, 10) (`signed_depths`) and true lengths (10,). The pelvis is at z = 0; x and
    y are the drawing's.
    Computed points-major; z is NaN wherever the drawing is (the arcs carry undrawn parts'
    NaN)."""
    dz = np.ascontiguousarray(dz.T)  # (10, F)
    arc = m.arc.transpose(1, 2, 0)  # (5 parts, 5 points, F)
    out = np.empty((3,) + arc.shape)
    out[:2] = _rows(parts)
    z = out[2]
    z[0] = torso_depths(arc[0], dz[0], dz[1])
    # limbs: piecewise linear in arc length through the elbow or knee, from the torso joint
    limb_arc = arc[1:]
    lengths = np.asarray(lengths, dtype=float)
    sp = _effective_split(
        m.split.T[:, None],
        limb_arc[:, 4:5],
        dz[2::2, None],
        dz[3::2, None],
        lengths[2::2, None, None],
        lengths[3::2, None, None],
    )
    rest = limb_arc[:, 4:5] - sp
    with np.errstate(invalid="ignore", divide="ignore"):
        t_up = limb_arc / np.where(sp > 0, sp, 1.0)
        t_lo = limb_arc - sp
        t_lo /= np.where(rest > 0, rest, 1.0)
    np.clip(t_up, 0, 1, out=t_up)
    np.clip(t_lo, 0, 1, out=t_lo)
    t_up *= dz[2::2, None]
    t_lo *= dz[3::2, None]
    t_up += t_lo
    t_up += z[0, [1, 1, 4, 4]][:, None]  # from the shoulder, shoulder, pelvis, pelvis
    z[1:] = t_up
    return out.transpose(3, 1, 2, 0)


def torso_depths(arc: np.ndarray, dz_neck: np.ndarray, dz_trunk: np.ndarray) -> np.ndarray:
    """z of the torso's points (5, F) from their arc lengths (5, F) and the signed depths of
    the neck (points 0..1) and trunk (1..4, by arc length) bones (F,): the pelvis at z = 0.
    Each bone takes the share of its depth the pose prior's mocap gives it
    (`PosePrior.torso_scale`: a back that rounds shortens the trunk as a lean does)."""
    trunk = arc - arc[1]
    span = trunk[4]
    neck_scale, trunk_scale = load_prior().torso_scale
    with np.errstate(invalid="ignore", divide="ignore"):
        trunk_t = np.clip(trunk / np.where(span > 0, span, 1.0), 0, 1)
    trunk_t *= trunk_scale * dz_trunk
    z = neck_scale * dz_neck + trunk_t
    z[0] = 0.0
    z -= z[4].copy()
    return z


def limb_depths(
    arc: np.ndarray, split: np.ndarray, dz: np.ndarray, attach_z: np.ndarray, lengths: np.ndarray
) -> np.ndarray:
    """z of limb points (F, L, 5): piecewise linear in arc length (F, L, 5) through the elbow or
    knee at `split` (F, L), with signed bone depths dz (F, L, 2) and true lengths (L, 2), from
    the torso joint's z (F, L)."""
    total = arc[..., -1:]
    lengths = np.asarray(lengths, dtype=float)
    sp = _effective_split(
        split[..., None], total, dz[..., :1], dz[..., 1:], lengths[:, :1], lengths[:, 1:]
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        t_up = np.clip(arc / np.where(sp > 0, sp, 1.0), 0, 1)
        t_lo = np.clip((arc - sp) / np.where(total - sp > 0, total - sp, 1.0), 0, 1)
    return attach_z[..., None] + t_up * dz[..., :1] + t_lo * dz[..., 1:]


def segment_directions(stick3d: np.ndarray) -> np.ndarray:
    """(..., 5, 4) int8: +1 where a segment's far end is toward the viewer, -1 away, 0 flat."""
    dz = np.diff(stick3d[..., 2], axis=-1)
    with np.errstate(invalid="ignore"):
        return np.sign(np.where(np.abs(dz) > 1e-9, dz, 0.0)).astype(np.int8)


def lift(
    parts: np.ndarray,
    frames: np.ndarray,
    key_frames: np.ndarray,
    key_depth: np.ndarray,
    proportions: str = "adult",
) -> np.ndarray:
    """Every frame in 3D: parts (F, 5, 5, 2) at `frames` (F,), keys' frames (K,) and depth
    flags (K, 5, 4). Returns (F, 5, 5, 3) in canvas units, +z toward the viewer."""
    frames = np.asarray(frames)
    key_frames = np.asarray(key_frames)
    at = np.clip(np.searchsorted(frames, key_frames), 0, len(frames) - 1)
    noise = drawing_noise(np.asarray(parts)[at])
    m = measure(parts, proportions, noise)
    longest = np.fmax.reduce(m.lengths, axis=0)
    lengths, steady = solve_lengths(longest, proportions, m.lengths[at], noise, key_frames)
    key_signs, shares = bone_signs_at_keys(
        key_depth, m.split[at], m.arc[at], np.asarray(parts)[at], m.lengths[at], lengths
    )
    shares = bent_shares(shares, np.asarray(parts)[at], m.lengths[at], lengths, noise)
    per_bone = depth_noise(noise, steady)
    dz = signed_depths(m.lengths, lengths, frames, key_frames, key_signs, shares, per_bone)
    return lift_parts(parts, m, dz, lengths)


assert N_SEGMENTS == 4
