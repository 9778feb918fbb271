"""Which way each bone points in depth, learned from motion capture.

Foreshortening gives a bone's |dz|, not its sign. The prior says, for a bone drawn a given
way, how much depth real people put toward the viewer and how much away. It is a table of
depth mass (sum of true |dz| / bone length over the mocap frames that fall into a cell), so choosing the
heavier side of a cell minimises the expected depth error. A cell is, per bone:
- the torso's neck and trunk: the bone's drawn direction (8 sectors) and how foreshortened
  it is (drawn / true length, 4 bands);
- a limb's upper bone (arm or leg): its first segment's direction, its foreshortening, and
  how the limb bends in the drawing (the last segment's direction relative to the first's);
- a limb's lower bone: its last segment's direction relative to the first's (the bend) and
  the sign chosen for the upper bone (the elbow and knee are hinges); not its own
  foreshortening, which on the performers left out in turn decided worse than the bend alone
  (docs/lifting.md, "Sixth round: signs after the new measure").

Everything is looked up in a canonical frame, a figure facing the viewer with the limb on its
left: a right limb is mirrored (x -> -x), and a figure that turns its back
(`lift.facing_at_keys`) is turned round (x, z -> -x, -z, a half turn about the vertical), so
left and right, front and back share their data; the torso's directions are folded onto
the screen's right. A figure and its mirror image get mirrored depths. A cell with too little data falls back to
the same cell without the foreshortening (then, for an upper bone, without the bend), then
to the caller's default.

A limb drawn straight (its bones in line on the screen, as a bent knee or elbow looks from
the front) says neither which bone is foreshortened nor which way each points. For those the
prior holds, per cell (kind, the stroke's direction folded left-right, its drawn length over
its reach), the mean depth error of each reading: the share of the shortfall from its reach
the upper bone takes (SHARES) and the two bones' signs (SIGN_PAIRS). The app takes the
signs whose best reading errs least (`straight_costs`), then for those signs (guessed or
set by the user) the share that errs least on the motion whose bones point that way.

The neck and the trunk are not rigid (a back that rounds shortens the shoulders-to-hips line
as a lean does), so their depth is the foreshortening's times the share of it real people
show (`PosePrior.torso_scale`, the true over the foreshortening's |dz| summed over the mocap).

The tables are fitted offline by `scripts/fit_pose_prior.py` from CMU clips of some
performers (`subjects`; the benchmark reports on the others), each clip seen from the front
and turned by a few yaws, and shipped as `pose_prior.json`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

#: Sectors of direction and bands of foreshortening (drawn / true length).
N_SECTORS = 12
RATIO_EDGES = (0.5, 0.75, 0.9)
N_BANDS = len(RATIO_EDGES) + 1
#: A cell needs this much depth mass to be trusted (mass is |dz| in units of the bone's
#: true length, so 2 is two frames of a bone pointing straight at or away from the viewer).
MIN_MASS = 2.0
#: A limb drawn straight (its bones in line on the screen) is foreshortened by its drawn
#: length falling short of its reach; a reading of it gives the upper bone this share of the
#: shortfall (the lower bone the rest: `straight_depths`) and its bones these signs (upper,
#: lower; +1 toward the viewer).
SHARES = (0.0, 0.25, 0.5, 0.75, 1.0)
SIGN_PAIRS = ((1, 1), (1, -1), (-1, 1), (-1, -1))
#: A straight limb drawn within this fraction of its reach of it is drawn at full reach.
REACH_ROUNDING = 1e-9
#: A straight cell needs this many frames to be trusted, else it falls back to coarser cells.
MIN_FRAMES = 10
#: How much a coarser cell's answer weighs in a finer one's, in bone-lengths of depth mass.
SMOOTHING = 0.0
#: The file shipped next to this module.
DATA_FILE = "pose_prior.json"


@dataclass(frozen=True)
class PosePrior:
    """Depth mass per cell, last axis (away, toward): torso (2 bones, sectors, bands, 2),
    upper (2 kinds arm/leg, sectors, bands, bend sectors, 2), lower (2 kinds, bend sectors, 2
    upper signs away/toward, 2). For limbs drawn straight, `straight` (2 kinds, sectors, bands,
    len(SHARES), 4 sign pairs (`SIGN_PAIRS`)) the depth error each reading of such a drawing
    makes, summed over the mocap frames of the cell (in units of the limb's reach), and
    `straight_count` (2, sectors, bands) how many frames that is; `given` and `given_count`
    the same over the frames whose bones truly point as each sign pair says (which share
    errs least once the signs are chosen). `torso_depth` (2 bones neck/trunk, 2) the true
    |dz| and the foreshortening's |dz| = sqrt(L² − l²), each summed over the mocap frames (in
    units of the bone's length), for `torso_scale`. `subjects` are the CMU performers it was
    fitted on."""

    torso: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    straight: np.ndarray
    straight_count: np.ndarray
    given: np.ndarray
    given_count: np.ndarray
    torso_depth: np.ndarray
    subjects: tuple[str, ...]

    def coarse(self) -> tuple[np.ndarray, ...]:
        """The tables summed over what a cell may fall back from: the torso without its band,
        the upper bone without its band, and without its bend."""
        cached = self.__dict__.get("_coarse")
        if cached is None:
            cached = (
                self.torso.sum(2),
                self.upper.sum(2),
                self.upper.sum((2, 3)),
            )
            object.__setattr__(self, "_coarse", cached)
        return cached

    @property
    def torso_scale(self) -> np.ndarray:
        """(2,) how much of the foreshortening's |dz| the neck and the trunk take: the true
        depth over the foreshortening's, summed over the fitted frames (1 without data). The
        trunk is not rigid: a back that rounds shortens the shoulders-to-hips line as a lean
        does, so sqrt(L² − l²) overstates the trunk's depth."""
        true, taylor = self.torso_depth[:, 0], self.torso_depth[:, 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(taylor > 0, true / taylor, 1.0)

    def to_json(self) -> str:
        return json.dumps(
            {
                "format": "stickanimator-pose-prior",
                "version": 4,
                "subjects": list(self.subjects),
                "sectors": N_SECTORS,
                "ratio_edges": list(RATIO_EDGES),
                "torso": np.round(self.torso, 4).tolist(),
                "upper": np.round(self.upper, 4).tolist(),
                "lower": np.round(self.lower, 4).tolist(),
                "shares": list(SHARES),
                "straight": np.round(self.straight, 3).tolist(),
                "straight_count": self.straight_count.astype(int).tolist(),
                "given": np.round(self.given, 3).tolist(),
                "given_count": self.given_count.astype(int).tolist(),
                "torso_depth": np.round(self.torso_depth, 3).tolist(),
            },
            separators=(",", ":"),
        )

    @staticmethod
    def from_json(text: str) -> PosePrior:
        d = json.loads(text)
        if d.get("format") != "stickanimator-pose-prior" or d.get("version") != 4:
            raise ValueError("not a version 4 StickAnimator pose prior")
        prior = PosePrior(
            np.array(d["torso"], dtype=float),
            np.array(d["upper"], dtype=float),
            np.array(d["lower"], dtype=float),
            np.array(d["straight"], dtype=float),
            np.array(d["straight_count"], dtype=float),
            np.array(d["given"], dtype=float),
            np.array(d["given_count"], dtype=float),
            np.array(d["torso_depth"], dtype=float),
            tuple(d["subjects"]),
        )
        shapes = {
            "torso": (2, N_SECTORS, N_BANDS, 2),
            "upper": (2, N_SECTORS, N_BANDS, N_SECTORS, 2),
            "lower": (2, N_SECTORS, 2, 2),
            "straight": (2, N_SECTORS, N_BANDS, len(SHARES), len(SIGN_PAIRS)),
            "straight_count": (2, N_SECTORS, N_BANDS),
            "given": (2, N_SECTORS, N_BANDS, len(SHARES), len(SIGN_PAIRS)),
            "given_count": (2, N_SECTORS, N_BANDS, len(SIGN_PAIRS)),
            "torso_depth": (2, 2),
        }
        for name, shape in shapes.items():
            if getattr(prior, name).shape != shape:
                raise ValueError(f"pose prior table {name} must have shape {shape}")
        return prior

    @staticmethod
    def empty(subjects: tuple[str, ...] = ()) -> PosePrior:
        return PosePrior(
            np.zeros((2, N_SECTORS, N_BANDS, 2)),
            np.zeros((2, N_SECTORS, N_BANDS, N_SECTORS, 2)),
            np.zeros((2, N_SECTORS, 2, 2)),
            np.zeros((2, N_SECTORS, N_BANDS, len(SHARES), len(SIGN_PAIRS))),
            np.zeros((2, N_SECTORS, N_BANDS)),
            np.zeros((2, N_SECTORS, N_BANDS, len(SHARES), len(SIGN_PAIRS))),
            np.zeros((2, N_SECTORS, N_BANDS, len(SIGN_PAIRS))),
            np.zeros((2, 2)),
            subjects,
        )


@lru_cache(maxsize=1)
def load_prior() -> PosePrior:
    """The shipped prior (package data of stickanimator.core)."""
    text = resources.files(__package__).joinpath(DATA_FILE).read_text(encoding="utf-8")
    return PosePrior.from_json(text)


@dataclass(frozen=True)
class Cells:
    """Where each key's bones fall in the tables, and the canonical frame: torso sector and
    band (K, 2) each; per limb (K, 4) the upper's sector and band and the lower's relative
    sector (the bend); zflip (K,) +1 or -1 (canonical sign times zflip is the real sign)."""

    torso_sector: np.ndarray
    torso_band: np.ndarray
    up_sector: np.ndarray
    up_band: np.ndarray
    lo_sector: np.ndarray
    zflip: np.ndarray


def _sector_of(ang: np.ndarray) -> np.ndarray:
    """Directions' angles (arctan2(dx, -dy): 0 straight down, counter-clockwise positive;
    modified in place) -> sector 0..N_SECTORS-1, sector 0 centred on straight down."""
    ang[np.isnan(ang)] = 0.0  # undrawn: any sector (its depth is NaN anyway)
    s = np.floor(ang * (N_SECTORS / (2 * np.pi)) + 0.5).astype(int)
    return np.mod(s, N_SECTORS)


_EDGES = np.array(RATIO_EDGES)


def _band(ratio: np.ndarray) -> np.ndarray:
    """Foreshortening band 0..3 of drawn / true length (NaN, undrawn: the last)."""
    r = np.where(np.isnan(ratio), 1.0, ratio)
    return np.searchsorted(_EDGES, r)


def cells(
    key_parts: np.ndarray, key_lengths: np.ndarray, lengths: np.ndarray, facing: np.ndarray
) -> Cells:
    """Cells of keys' parts (K, 5, 5, 2) with their drawn bone lengths (K, 10)
    (`lift.Measure.lengths`), the true lengths (10,) and the facing (K,) +1/-1."""
    parts = np.asarray(key_parts, dtype=float)
    rows = np.asarray(key_lengths, dtype=float)
    lengths = np.asarray(lengths, dtype=float)
    back = np.asarray(facing) < 0
    k = len(parts)
    # every direction asked about, in one arctan2 (K, 14): the torso's two bones folded onto
    # the screen's right (a lean to either side is the same lean) and, for each limb (a right
    # limb mirrored, and so is any limb of a figure turned round), its first segment as a
    # sector, then its first and last segments' angles for the bend
    t = parts[:, 0]
    neck = t[:, 1] - t[:, 0]
    trunk = t[:, 4] - t[:, 1]
    right = np.array([False, True, False, True])
    mirror = np.where(right[None, :] ^ back[:, None], -1.0, 1.0)  # (K, 4)
    limbs = parts[:, 1:]
    first = limbs[:, :, 1] - limbs[:, :, 0]
    last = limbs[:, :, 4] - limbs[:, :, 3]
    across = np.empty((k, 14))
    along = np.empty((k, 14))
    across[:, 0], along[:, 0] = np.abs(neck[:, 0]), -neck[:, 1]
    across[:, 1], along[:, 1] = np.abs(trunk[:, 0]), -trunk[:, 1]
    across[:, 2:6] = across[:, 6:10] = mirror * first[..., 0]
    along[:, 2:6], along[:, 6:10] = -first[..., 1], first[..., 1]
    across[:, 10:14], along[:, 10:14] = mirror * last[..., 0], last[..., 1]
    angles = np.arctan2(across, along)
    sectors = _sector_of(angles[:, :6])
    torso_sector, up_sector = sectors[:, :2], sectors[:, 2:]
    with np.errstate(invalid="ignore", divide="ignore"):
        torso_band = _band(rows[:, :2] / lengths[:2])
        rel = np.mod(angles[:, 10:14] - angles[:, 6:10] + np.pi / N_SECTORS, 2 * np.pi)
        rel[np.isnan(rel)] = 0.0
        lo_sector = np.mod(np.floor(rel / (2 * np.pi) * N_SECTORS).astype(int), N_SECTORS)
        up, lo = rows[:, 2::2], rows[:, 3::2]
        straight = lo < 0
        reach = lengths[2::2] + lengths[3::2]
        up_ratio = np.where(straight, up / reach, up / lengths[2::2])
    zflip = np.where(back, -1, 1).astype(np.int8)
    return Cells(torso_sector, torso_band, up_sector, _band(up_ratio), lo_sector, zflip)


def _probability(*masses: np.ndarray) -> np.ndarray:
    """P(toward) from a cell's masses (..., 2), finest first: the coarsest cell with data
    gives it, and each finer cell refines it as SMOOTHING bone-lengths of mass of its
    coarser cell's kind would (so a cell seen a few times moves the answer a little, one seen
    often decides it); NaN where no cell has MIN_MASS."""
    out = np.full(masses[0].shape[:-1], np.nan)
    for mass in masses[::-1]:
        total = mass.sum(-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            plain = np.where(total >= MIN_MASS, mass[..., 1] / total, np.nan)
            blended = (mass[..., 1] + SMOOTHING * out) / (total + SMOOTHING)
        if SMOOTHING > 0:
            out = np.where(np.isnan(out), plain, blended)
        else:
            out = np.where(np.isnan(plain), out, plain)
    return out


def _cell_probabilities(prior: PosePrior) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """P(toward) of every cell, worked out once per prior (an edit looks a key's cells up in
    them): torso (2, sectors, bands), upper (2, sectors, bands, bend sectors), lower
    (2, bend sectors, 2). Each is `_probability` of the cell and the cells it falls
    back to, element by element, so a lookup gives exactly what the cell's own sum would."""
    cached = prior.__dict__.get("_cell_probabilities")
    if cached is None:
        torso_c, upper_c, upper_cc = prior.coarse()
        cached = (
            _probability(prior.torso, torso_c[:, :, None]),
            _probability(prior.upper, upper_c[:, :, None], upper_cc[:, :, None, None]),
            _probability(prior.lower),
        )
        object.__setattr__(prior, "_cell_probabilities", cached)
    return cached


#: Which table (arms 0, legs 1) each limb (left arm, right arm, left leg, right leg) reads.
_LIMB_KIND = np.array([0, 0, 1, 1])[None, :]


def probabilities(prior: PosePrior, c: Cells) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Canonical P(toward): torso (K, 2); upper (K, 4); lower (K, 4, 2) given the upper
    bone away or toward. NaN where the prior has too little data."""
    torso_p, upper_p, lower_p = _cell_probabilities(prior)
    tb = np.arange(2)[None, :]
    kind = _LIMB_KIND
    return (
        torso_p[tb, c.torso_sector, c.torso_band],
        upper_p[kind, c.up_sector, c.up_band, c.lo_sector],
        lower_p[kind, c.lo_sector],
    )


def choose(p: np.ndarray, default: np.ndarray) -> np.ndarray:
    """Signs (+1/-1) from P(toward) (...), `default` where it is NaN or one half."""
    return np.where(np.isnan(p) | (p == 0.5), default, np.where(p > 0.5, 1, -1)).astype(np.int8)


def straight_depths(
    drawn: np.ndarray, upper: np.ndarray, lower: np.ndarray, share: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A limb drawn straight, `drawn` long, with bones `upper` and `lower` long (broadcast
    together): the upper bone takes `share` of the shortfall drawn < upper + lower (as far as
    each bone can), the lower the rest. Returns each bone's |dz| and its drawn length. A limb
    drawn at its full reach to within rounding (`REACH_ROUNDING`) lies flat: |dz| is so steep
    there that a shortfall of 1e-14 would give it a depth of 1e-6."""
    reach = upper + lower
    deficit = reach - drawn
    deficit = np.where(deficit <= REACH_ROUNDING * reach, 0.0, deficit)  # NaN stays NaN
    du = np.clip(share * deficit, np.maximum(deficit - lower, 0.0), np.minimum(upper, deficit))
    a, b = upper - du, lower - (deficit - du)
    with np.errstate(invalid="ignore"):
        return (
            np.sqrt(np.maximum(upper**2 - a**2, 0.0)),
            np.sqrt(np.maximum(lower**2 - b**2, 0.0)),
            np.maximum(a, 0.0),
        )


def _cell_means(table: np.ndarray, count: np.ndarray) -> np.ndarray:
    """The mean per frame of `table` (2, sectors, bands, shares, pairs) over `count`
    (broadcast to it) in every cell, with each sector and its mirror image taken together:
    the cell's, or the same kind and band's, or the kind's alone, where the finer one has
    fewer than MIN_FRAMES frames."""
    count = np.broadcast_to(count, table.shape)
    # folded left-right: a stroke leaning out or across reads alike, so a figure and the same
    # drawing turned round (its left limbs on the other side) get turned-round depths
    mirror = (N_SECTORS - np.arange(N_SECTORS)) % N_SECTORS
    table, count = table + table[:, mirror], count + count[:, mirror]
    levels = (
        (table.sum((1, 2), keepdims=True), count.sum((1, 2), keepdims=True)),
        (table.sum(1, keepdims=True), count.sum(1, keepdims=True)),
        (table, count),
    )
    out = np.zeros(table.shape)
    for t, n in levels:
        out = np.where(n >= MIN_FRAMES, t / np.maximum(n, 1.0), out)
    return out


def straight_costs(prior: PosePrior, c: Cells) -> np.ndarray:
    """(2, K, 4, len(SHARES), 4) for each limb of each key were it drawn straight, the mean
    depth error of each reading (share, sign pair in the canonical frame) over the motion
    drawn like it (its cell: kind, direction, band; or the same kind and band, or the kind
    alone, where the cell has too few frames); then the same over the motion in the cell
    whose bones point as each pair says. The means are worked out once per prior."""
    means = prior.__dict__.get("_straight_means")
    if means is None:
        means = np.stack(
            [
                _cell_means(prior.straight, prior.straight_count[..., None, None]),
                _cell_means(prior.given, prior.given_count[..., None, :]),
            ]
        )
        object.__setattr__(prior, "_straight_means", means)
    kind = _LIMB_KIND
    return means[:, kind, c.up_sector, c.up_band]
