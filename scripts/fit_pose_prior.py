"""Fit the pose prior (stickanimator/core/pose_prior.json) from CMU mocap clips.

Each clip of the fitted performers is traced as a user draws (tests/core/mocap.py: facing the
viewer, projected, 5 points a part, 30 fps), measured as the app measures it (true lengths
solved from a key every 15 frames), and every frame adds each bone's true |dz| / length to
the cell its drawing falls in (stickanimator/core/pose_prior.py), on the side its true depth
lies. The performers not listed are held out: benchmarks/lifting_accuracy.py reports on them.

    python scripts/fit_pose_prior.py [--assets ../shared/assets] [--subjects 01,02,05]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.lift import facing_at_keys, measure, true_lengths  # noqa: E402
from stickanimator.core.pose_prior import (  # noqa: E402
    DATA_FILE,
    SHARES,
    SIGN_PAIRS,
    PosePrior,
    cells,
    straight_depths,
)
from stickanimator.io.bvh import read_bvh  # noqa: E402
from tests.core.mocap import bone_depths_truth_turned, mocap_sticks, subject  # noqa: E402

#: The performers the shipped prior is fitted on; 06, 07, 10 and 13 are held out.
FIT_SUBJECTS = ("01", "02", "05")
#: Drawn frames between keys when solving the lengths, as in the benchmark's sparse keys.
KEY_STEP = 15


#: The straight-limb tables are fitted on the strokes within this share of their length of
#: straight: what a hand's strokes jittered by about 0.3 % of the height read as straight
#: (`lift.straight_tolerance`), a superset of the exact strokes the app reads straight
#: (docs/lifting.md, "Sixth round").
STRAIGHT_FIT_TOLERANCE = 0.06

#: Each clip is also seen turned by these yaws (degrees) from facing the viewer: nobody
#: faces the viewer exactly, and the turned views give the prior more drawings of each pose.
VIEW_YAWS = (0.0, -15.0, 15.0, -30.0, 30.0)


def accumulate(prior: PosePrior, path: Path) -> None:
    motion = read_bvh(path)
    for yaw in VIEW_YAWS:
        _accumulate_view(prior, motion, yaw)


def _accumulate_view(prior: PosePrior, motion, yaw: float) -> None:
    sticks, _ = mocap_sticks(motion, step=4, view_yaw=yaw)
    dz = bone_depths_truth_turned(motion, step=4, view_yaw=yaw)
    parts = sticks[..., :2]
    m = measure(parts)
    lengths = true_lengths(m.lengths, "adult", m.lengths[::KEY_STEP])
    c = cells(parts, m.lengths, lengths, facing_at_keys(parts))
    canon = np.sign(dz) * c.zflip[:, None]  # the sign in the canonical frame
    side = (canon > 0).astype(int)
    weight = np.abs(dz) / lengths
    tb = np.broadcast_to(np.arange(2), (len(parts), 2))
    np.add.at(prior.torso, (tb, c.torso_sector, c.torso_band, side[:, :2]), weight[:, :2])
    kind = np.broadcast_to(np.array([0, 0, 1, 1]), (len(parts), 4))
    np.add.at(
        prior.upper, (kind, c.up_sector, c.up_band, c.lo_sector, side[:, 2::2]), weight[:, 2::2]
    )
    np.add.at(
        prior.lower,
        (kind, c.lo_sector, side[:, 2::2], side[:, 3::2]),
        weight[:, 3::2],
    )
    # the neck's and the trunk's true depth against the foreshortening's (PosePrior.torso_scale)
    with np.errstate(invalid="ignore"):
        taylor = np.sqrt(np.maximum(lengths[:2] ** 2 - m.lengths[:, :2] ** 2, 0.0))
    prior.torso_depth[:, 0] += np.nansum(weight[:, :2], axis=0)
    prior.torso_depth[:, 1] += np.nansum(taylor / lengths[:2], axis=0)
    # limbs drawn straight: the depth error each reading makes (lift.straight_readings)
    m = measure(parts, tolerance=STRAIGHT_FIT_TOLERANCE)
    c = cells(parts, m.lengths, lengths, facing_at_keys(parts))
    for limb in range(4):
        cols = 2 + 2 * limb
        rows = np.nonzero(m.lengths[:, cols + 1] < 0)[0]
        if rows.size == 0:
            continue
        up, lo = lengths[cols], lengths[cols + 1]
        drawn = m.lengths[rows, cols]
        arc = m.arc[rows, limb + 1]  # (n, 5)
        truth = sticks[rows, limb + 1, :, 2] * c.zflip[rows, None]  # canonical frame
        errors = np.empty((rows.size, len(SHARES), len(SIGN_PAIRS)))
        for i, share in enumerate(SHARES):
            dz_up, dz_lo, a = straight_depths(drawn, up, lo, share)
            t_up = np.clip(arc / np.maximum(a, 1e-12)[:, None], 0, 1)
            t_lo = np.clip((arc - a[:, None]) / np.maximum(drawn - a, 1e-12)[:, None], 0, 1)
            for j, (s_up, s_lo) in enumerate(SIGN_PAIRS):
                z = s_up * t_up * dz_up[:, None] + s_lo * t_lo * dz_lo[:, None]
                errors[:, i, j] = np.abs(z - truth).mean(-1) / (up + lo)
        kind = limb // 2
        where = (kind, c.up_sector[rows, limb], c.up_band[rows, limb])
        np.add.at(prior.straight, where, errors)
        np.add.at(prior.straight_count, where, 1.0)
        # the frames whose bones point as each pair says: SIGN_PAIRS' index of the true signs
        true_pair = 2 * (canon[rows, cols] < 0) + (canon[rows, cols + 1] < 0)
        for i in range(len(SHARES)):
            np.add.at(
                prior.given, where + (i, true_pair), errors[np.arange(rows.size), i, true_pair]
            )
        np.add.at(prior.given_count, where + (true_pair,), 1.0)


def fit(paths: list[Path]) -> PosePrior:
    """The prior fitted on the clips `paths` (its subjects: theirs)."""
    prior = PosePrior.empty(tuple(sorted({subject(p) for p in paths})))
    for path in paths:
        accumulate(prior, path)
    return prior


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--assets", default=str(ROOT.parent / "shared" / "assets"))
    p.add_argument("--subjects", default=",".join(FIT_SUBJECTS))
    p.add_argument("-o", "--output", default=str(ROOT / "stickanimator" / "core" / DATA_FILE))
    args = p.parse_args()
    subjects = tuple(s.strip() for s in args.subjects.split(",") if s.strip())
    paths = [p for p in sorted((Path(args.assets) / "bvh").glob("*.bvh")) if subject(p) in subjects]
    if not paths:
        sys.exit(f"no clips of subjects {', '.join(subjects)} in {args.assets}/bvh")
    used = [p.name for p in paths]
    prior = fit(paths)
    Path(args.output).write_text(prior.to_json() + "\n", encoding="utf-8")
    print(f"fitted on {len(used)} clips ({', '.join(used)}) -> {args.output}")


if __name__ == "__main__":
    main()
