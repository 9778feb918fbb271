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
from stickanimator.core.pose_prior import DATA_FILE, PosePrior, cells  # noqa: E402
from stickanimator.io.bvh import read_bvh  # noqa: E402
from tests.core.mocap import bone_depths_truth, mocap_sticks, subject  # noqa: E402

#: The performers the shipped prior is fitted on; 06, 07, 10 and 13 are held out.
FIT_SUBJECTS = ("01", "02", "05")
#: Drawn frames between keys when solving the lengths, as in the benchmark's sparse keys.
KEY_STEP = 15


def accumulate(prior: PosePrior, path: Path) -> None:
    motion = read_bvh(path)
    sticks, _ = mocap_sticks(motion, step=4)
    dz = bone_depths_truth(motion, step=4)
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
        (kind, c.lo_sector, c.lo_band, side[:, 2::2], side[:, 3::2]),
        weight[:, 3::2],
    )


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--assets", default=str(ROOT.parent / "shared" / "assets"))
    p.add_argument("--subjects", default=",".join(FIT_SUBJECTS))
    p.add_argument("-o", "--output", default=str(ROOT / "stickanimator" / "core" / DATA_FILE))
    args = p.parse_args()
    subjects = tuple(s.strip() for s in args.subjects.split(",") if s.strip())
    prior = PosePrior.empty(subjects)
    used = []
    for path in sorted((Path(args.assets) / "bvh").glob("*.bvh")):
        if subject(path) in subjects:
            accumulate(prior, path)
            used.append(path.name)
    if not used:
        sys.exit(f"no clips of subjects {', '.join(subjects)} in {args.assets}/bvh")
    Path(args.output).write_text(prior.to_json() + "\n", encoding="utf-8")
    print(f"fitted on {len(used)} clips ({', '.join(used)}) -> {args.output}")


if __name__ == "__main__":
    main()
