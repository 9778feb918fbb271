"""How well lifting recovers depth from real motion, drawn as people draw it.

Every CMU clip in ../shared/assets/bvh is turned to face the viewer, projected onto the screen,
resampled to 30 fps and traced as a user traces (tests/core/mocap.py). Two ways of keying:
- **sparse**: a key every 15 frames (half a second), the in-betweens made by the engine's
  spline, as in the app;
- **every frame** a key.
No depth flags are set. Depths are compared relative to each part's first point (the torso's
to the pelvis), as a fraction of the figure's height, allowing one global mirror per clip and
method (z -> -z over the whole clip, which projects onto the same drawing).

Per clip it reports, at the keys: flat (z = 0), the app, the original's fixed rule (torso and
arms away, legs toward, with the app's magnitudes); the decomposition (the true signs with the
app's |dz|, and the app's signs with the true |dz|); the share of segments whose sign is right
(of those deeper than 2 % of the height); and the error at the in-between frames (the spline's
2D in-between against the true motion there). Subjects used to fit the pose prior
(`stickanimator/core/pose_prior.json`, `benchmarks/fit_pose_prior.py`) are marked; the others
are held out.

    python benchmarks/lifting_accuracy.py [--assets ../shared/assets]
        [--only sparse|every|cross|inner] [--noise 0,0.003,0.01,0.02] [--true-facing]

`cross` (also part of the default run) refits the prior with each performer left out in turn
and lifts that performer's clips with it, so every clip is measured held out. `inner` does
the same over the shipped prior's performers only (each left out in turn, the prior fitted
on the others): the figure new choices are judged on, without looking at the held-out
performers. `--noise` jitters the keys' limb points (not the torso's) by that fraction of the
figure's height (Gaussian, a fixed seed per clip), as a hand draws; the truth stays exact.
`--true-facing` sets each key's facing to the performer's true yaw there, as a user could: the
figures with the facing guess taken out.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stickanimator.core.animation import Evaluator  # noqa: E402
from stickanimator.core.lift import segment_directions  # noqa: E402
from stickanimator.core.pose import Pose  # noqa: E402
from stickanimator.core.pose_prior import load_prior  # noqa: E402
from stickanimator.io.bvh import read_bvh  # noqa: E402
from tests.core.mocap import facing_truth, mocap_sticks, relative_depth, subject  # noqa: E402

#: Mocap frames per drawn frame (120 fps -> 30 fps) and drawn frames between sparse keys.
STEP, SPARSE = 4, 15
#: Segments shallower than this fraction of the height do not count for the share of signs.
SIGN_DEPTH = 0.02
#: The original StickAnimator's rule per part: torso and arms away, legs toward.
FIXED_RULE = np.array([-1, -1, -1, 1, 1], dtype=np.int8)
#: `--noise`: the keys' limb points jittered by this fraction of the figure's height.
NOISE = {"sigma": 0.0}
#: `--true-facing`: each key's facing set to the performer's true yaw there (from the hip
#: line, `tests/core/mocap.py`), as if the user had set it: what the facing guess leaves.
TRUE_FACING = {"on": False}


def clip_truth(path: Path) -> tuple[np.ndarray, float]:
    """(F, 5, 5, 3) the traced truth at 30 fps and the figure's height."""
    return mocap_sticks(read_bvh(path), step=STEP)


def poses(
    truth: np.ndarray,
    frames: np.ndarray,
    height: float,
    flags: np.ndarray,
    yaw: np.ndarray | None = None,
) -> dict:
    """Keys at `frames` drawn from the truth's x, y, with depth flags (K, 5, 4), and each
    key's facing set to `yaw` (F,) at its frame where given (else guessed by the app)."""
    radius = 0.06 * height
    keys = {}
    rng = np.random.default_rng(len(truth))
    for k, f in enumerate(frames):
        parts = truth[f, :, :, :2].copy()
        if NOISE["sigma"]:
            parts[1:, 1:] += rng.normal(0.0, NOISE["sigma"] * height, parts[1:, 1:].shape)
        neck = parts[0, 0]
        keys[int(f)] = Pose(
            head_center=neck + (0.0, radius),
            head_radius=radius,
            parts=parts,
            depth=flags[k],
            facing=None if yaw is None else float(yaw[f]),
        )
    return keys


def lifted(
    truth: np.ndarray,
    key_frames: np.ndarray,
    height: float,
    flags: np.ndarray,
    yaw: np.ndarray | None = None,
):
    """The app's 3D at every frame (relative depths) and its true lengths."""
    ev = Evaluator(poses(truth, key_frames, height, flags, yaw), len(truth))
    return relative_depth(ev.stick3d), ev


@dataclass
class Row:
    clip: str
    subject: str
    frames: int
    keys: int
    flat: float
    app: float
    fixed: float
    true_signs: float
    true_mag: float
    signs: float
    fixed_signs: float
    between_flat: float
    between_app: float


def _err(z: np.ndarray, tz: np.ndarray, height: float) -> float:
    return float(np.nanmean(np.abs(z - tz)) / height)


def _mirror(z: np.ndarray, tz: np.ndarray, at: np.ndarray) -> float:
    """+1 or -1: the global mirror that suits z best at frames `at`."""
    return (
        1.0 if np.nanmean(np.abs(z[at] - tz[at])) <= np.nanmean(np.abs(-z[at] - tz[at])) else -1.0
    )


def _from_segments(dz: np.ndarray) -> np.ndarray:
    """Relative z (n, 5, 5) from per-segment dz (n, 5, 4): the torso ends at the pelvis."""
    z = np.concatenate([np.zeros(dz.shape[:-1] + (1,)), np.cumsum(dz, -1)], -1)
    z[:, 0] -= z[:, 0, 4:5]
    return z


def evaluate_clip(path: Path, key_step: int) -> Row:
    truth, height = clip_truth(path)
    yaw = facing_truth(read_bvh(path), step=STEP) if TRUE_FACING["on"] else None
    n = len(truth)
    frames = np.arange(n)
    key_frames = frames[::key_step]
    between = np.setdiff1d(frames, key_frames)
    tz = truth[..., 2]
    zero = np.zeros((len(key_frames), 5, 4), np.int8)
    app, _ = lifted(truth, key_frames, height, zero, yaw)
    s = _mirror(app, tz, key_frames)
    app *= s
    fixed_flags = np.broadcast_to(FIXED_RULE[:, None], zero.shape).astype(np.int8)
    fixed, _ = lifted(truth, key_frames, height, fixed_flags, yaw)
    fixed *= _mirror(fixed, tz, key_frames)
    true_flags = segment_directions(truth[key_frames])
    with_true_signs, _ = lifted(truth, key_frames, height, true_flags, yaw)
    k = key_frames
    seg_true = np.diff(tz[k], axis=-1)
    seg_app = np.diff(app[k], axis=-1)
    seg_fixed = np.diff(fixed[k], axis=-1)
    true_mag = _from_segments(np.sign(seg_app) * np.abs(seg_true))
    deep = np.abs(seg_true) > SIGN_DEPTH * height
    return Row(
        clip=path.stem.replace("cmu_", ""),
        subject=subject(path),
        frames=n,
        keys=len(key_frames),
        flat=_err(0.0, tz[k], height),
        app=_err(app[k], tz[k], height),
        fixed=_err(fixed[k], tz[k], height),
        true_signs=_err(with_true_signs[k], tz[k], height),
        true_mag=_err(true_mag, tz[k], height),
        signs=float((np.sign(seg_app) == np.sign(seg_true))[deep].mean()),
        fixed_signs=float((np.sign(seg_fixed) == np.sign(seg_true))[deep].mean()),
        between_flat=_err(0.0, tz[between], height) if between.size else float("nan"),
        between_app=_err(app[between], tz[between], height) if between.size else float("nan"),
    )


def clips(assets: Path) -> list[Path]:
    return sorted((assets / "bvh").glob("*.bvh"))


def table(rows: list[Row], fitted: set[str], title: str) -> str:
    head = (
        f"**{title}**\n\n"
        "| clip | subject | keys | flat | app | app / flat | fixed rule | true signs, app \\|dz\\| "
        "| app signs, true \\|dz\\| | signs right (fixed rule) | in-between flat / app |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]

    def line(name: str, subj: str, keys: str, rs: list[Row]) -> str:
        m = {
            f: float(np.mean([getattr(r, f) for r in rs]))
            for f in Row.__dataclass_fields__
            if f not in ("clip", "subject")
        }
        return (
            f"| {name} | {subj} | {keys} | {m['flat']:.1%} | {m['app']:.1%} | {m['app'] / m['flat']:.2f} "
            f"| {m['fixed']:.1%} | {m['true_signs']:.1%} | {m['true_mag']:.1%} "
            f"| {m['signs']:.0%} ({m['fixed_signs']:.0%}) | {_between(m)} |"
        )

    for r in rows:
        tag = r.subject + (" (fit)" if r.subject in fitted else " **held out**")
        lines.append(line(r.clip, tag, str(r.keys), [r]))
    held = [r for r in rows if r.subject not in fitted]
    fit = [r for r in rows if r.subject in fitted]
    if fit:
        lines.append(line("**mean, all clips**", "", "", rows))
        lines.append(line("mean, fitted subjects", "", "", fit))
    if held:
        lines.append(line("**mean, held-out subjects**", "", "", held))
    worst = max(rows, key=lambda r: r.app / r.flat)
    lines.append(f"\nWorst clip against flat: {worst.clip} ({worst.app / worst.flat:.2f} of flat).")
    group = held or rows  # the figure the choices are judged on, to four places
    ratio = np.mean([r.app for r in group]) / np.mean([r.flat for r in group])
    lines.append(f"Mean of the {'held-out' if held else 'all'} clips, app / flat: {ratio:.4f}.")
    return "\n".join(lines)


def _between(m: dict[str, float]) -> str:
    if np.isnan(m["between_flat"]):
        return "–"
    return f"{m['between_flat']:.1%} / {m['between_app']:.1%}"


def run(assets: Path, key_step: int) -> list[Row]:
    return [evaluate_clip(p, key_step) for p in clips(assets)]


def cross_validated(assets: Path, key_step: int, performers: tuple[str, ...] = ()) -> list[Row]:
    """Every clip lifted with a prior fitted on the other performers only (leave one
    performer out): how the method generalises, on every clip. With `performers`, only their
    clips, each lifted with a prior fitted on the others of them (the inner figure)."""
    from scripts.fit_pose_prior import fit
    from stickanimator.core import lift

    paths = [p for p in clips(assets) if not performers or subject(p) in performers]
    shipped = lift.load_prior
    rows = []
    try:
        for performer in sorted({subject(p) for p in paths}):
            prior = fit([p for p in paths if subject(p) != performer])
            lift.load_prior = lambda prior=prior: prior  # type: ignore[assignment]
            rows += [evaluate_clip(p, key_step) for p in paths if subject(p) == performer]
    finally:
        lift.load_prior = shipped
    return sorted(rows, key=lambda r: r.clip)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--assets", default=str(ROOT.parent / "shared" / "assets"))
    p.add_argument("--only", default="both", choices=("both", "sparse", "every", "cross", "inner"))
    p.add_argument(
        "--noise",
        default="0",
        help="jitter of the keys' limb points, a fraction of the height; a comma-separated "
        "list runs each level in turn (e.g. 0,0.003,0.01,0.02)",
    )
    p.add_argument(
        "--true-facing",
        action="store_true",
        help="set each key's facing to the performer's true yaw (what the facing guess leaves)",
    )
    args = p.parse_args()
    TRUE_FACING["on"] = args.true_facing
    for level in (float(v) for v in args.noise.split(",")):
        NOISE["sigma"] = level
        print(f"## Keys' limb points jittered by {level:.1%} of the height\n")
        report(args)


def report(args: argparse.Namespace) -> None:
    fitted = set(load_prior().subjects)
    if not clips(Path(args.assets)):
        sys.exit(f"no BVH clips in {Path(args.assets) / 'bvh'} (pass --assets)")
    if args.only in ("both", "cross"):
        rows = cross_validated(Path(args.assets), SPARSE)
        print(
            table(
                rows,
                set(),
                "Sparse keys, every performer held out in turn (prior fitted on the other six)",
            )
        )
        print()
    if args.only == "inner":
        rows = cross_validated(Path(args.assets), SPARSE, tuple(sorted(fitted)))
        title = "Sparse keys, each fitted performer held out in turn (prior fitted on the others)"
        print(table(rows, set(), title))
        print()
    if args.only in ("both", "sparse"):
        rows = run(Path(args.assets), SPARSE)
        print(table(rows, fitted, f"Sparse keys: one every {SPARSE} frames at 30 fps"))
        print()
    if args.only in ("both", "every"):
        rows = run(Path(args.assets), 1)
        print(table(rows, fitted, "Every frame a key (30 fps)"))


if __name__ == "__main__":
    main()
