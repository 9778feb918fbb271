"""Lifting drawn the way people draw: a key every half second, limbs bent anywhere along the
stroke, no depth flags (issue 9). Figures for real motion are in docs/lifting.md."""

import sys
from pathlib import Path

import numpy as np
import pytest

from stickanimator.core import lift
from stickanimator.core.animation import Evaluator
from stickanimator.core.lift import (
    NOISE_FLOOR,
    NOISE_MARGIN,
    NOISE_STEPS,
    automatic_signs,
    drawing_noise,
    lengths_from_longest,
    measure,
    readings,
)
from stickanimator.core.pose import PART_INDEX, PART_NAMES
from stickanimator.core.pose_prior import DATA_FILE, PosePrior, load_prior
from stickanimator.io.stickfile import read_project

from ..conftest import asset
from .figures import figure

SIX_POSES = Path(__file__).parent / "data" / "six-poses.stick"


def _six_poses():
    project = read_project(SIX_POSES)
    s = project.settings
    ev = Evaluator(project.keys, s.duration_frames, s.interpolation, s.proportions)
    return project, ev


def _figure_height(keys) -> float:
    tops = [p.head_center[1] + p.head_radius for p in keys.values()]
    feet = [np.nanmin(p.parts[3:, :, 1]) for p in keys.values()]
    return float(np.mean(tops) - np.mean(feet))


def test_six_poses_limbs_drawn_at_full_length_have_no_depth():
    """Every key draws every limb at the same length (arms 100, legs 124), bent at different
    points or straight: no limb is foreshortened, so none has depth."""
    project, ev = _six_poses()
    s3 = ev.stick3d
    for f, pose in project.keys.items():
        for p in range(1, 5):
            drawn = np.linalg.norm(np.diff(pose.parts[p], axis=0), axis=1).sum()
            lifted = np.linalg.norm(np.diff(s3[f, p], axis=0), axis=1).sum()
            assert lifted == pytest.approx(drawn, rel=0.02), (f, PART_NAMES[p])


def test_six_poses_arms_agree_and_parts_keep_their_length():
    _, ev = _six_poses()
    s3 = ev.stick3d
    length = np.linalg.norm(np.diff(s3, axis=2), axis=-1).sum(-1)  # (F, 5) along the points
    left, right = length[:, PART_INDEX["left_arm"]], length[:, PART_INDEX["right_arm"]]
    assert np.all(np.abs(left - right) <= 0.05 * np.maximum(left, right))
    assert np.all(length.max(axis=0) <= 1.05 * length.min(axis=0))


def test_six_poses_depth_does_not_jump_between_frames():
    """No frame-to-frame change of depth larger than 5 % of the figure's height, except
    between keys whose own depths change sign (none here: nothing is foreshortened)."""
    project, ev = _six_poses()
    z = ev.stick3d[..., 2]
    keys = sorted(project.keys)
    signs = np.sign(np.round(np.diff(z[keys], axis=-1), 6))
    height = _figure_height(project.keys)
    step = np.abs(np.diff(z, axis=0))  # (F-1, 5, 5)
    for a, b in zip(keys[:-1], keys[1:], strict=True):
        changes = np.any(signs[keys.index(a)] * signs[keys.index(b)] < 0, axis=-1)  # per part
        inside = step[a:b][:, ~changes]
        assert inside.size == 0 or inside.max() <= 0.05 * height, (a, b)


def _traced_arm(pose, upper: float, lower: float, bend_deg: float | None):
    """The pose with its left arm traced over a real arm (upper arm out to the screen's right,
    the forearm turned down by `bend_deg`, or straight) and resampled to 5 points, so that the
    elbow falls between two of them."""
    shoulder = pose.part("left_arm")[0]
    if bend_deg is None:
        poly = np.stack([shoulder, shoulder + [upper + lower, 0.0]])
    else:
        a = np.radians(bend_deg)
        elbow = shoulder + [upper, 0.0]
        poly = np.stack([shoulder, elbow, elbow + lower * np.array([np.cos(a), -np.sin(a)])])
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(poly, axis=0), axis=1))])
    t = np.linspace(0, s[-1], 5)
    pts = np.stack([np.interp(t, s, poly[:, k]) for k in range(2)], -1)
    for k in range(5):
        pose = pose.with_point("left_arm", k, pts[k])
    return pose


def test_upper_and_lower_bones_drawn_longest_in_different_keys_do_not_add_up_past_the_limb():
    """The issue's sparse-key failure: the elbow between two stroke points, at a different
    place in each key, and each bone's longest drawing from another key. An arm of 40 + 50
    drawn unforeshortened in every key, bent by different angles or straight: no depth."""
    bends = (30.0, 60.0, 90.0, 120.0, None)
    keys = {12 * i: _traced_arm(figure(), 40.0, 50.0, b) for i, b in enumerate(bends)}
    ev = Evaluator(keys, 50)
    arm = ev.stick3d[sorted(keys), PART_INDEX["left_arm"]]
    depth = np.abs(arm[..., 2] - arm[:, :1, 2])
    assert depth.max() < 0.02 * 90
    assert ev.true_lengths[2:4] == pytest.approx([40.0, 50.0], rel=0.01)


def test_the_elbow_between_two_stroke_points_is_found_where_the_bones_meet():
    pose = figure()
    shoulder = pose.part("left_arm")[0]
    elbow = shoulder + [30.0, -30.0]  # upper arm 42.4, forearm 45 straight down
    hand = elbow + [0.0, -45.0]
    poly = np.vstack([np.linspace(shoulder, elbow, 50), np.linspace(elbow, hand, 50)])
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(poly, axis=0), axis=1))])
    pts = np.stack([np.interp(np.linspace(0, s[-1], 5), s, poly[:, k]) for k in range(2)], -1)
    for k in range(5):
        pose = pose.with_point("left_arm", k, pts[k])
    m = measure(pose.parts[None])
    assert m.lengths[0, 2] == pytest.approx(np.hypot(30, 30), rel=1e-6)
    assert m.lengths[0, 3] == pytest.approx(45.0, rel=1e-6)


def test_a_straight_limb_with_its_middle_point_dragged_aside_bends_at_that_point():
    """Dragging the middle point of a limb drawn straight leaves its first and last segments
    on one line, which meet nowhere: the elbow is the dragged point, whatever the rounding
    (it used to land anywhere along the line for one limb in five), and an edit of the torso,
    which carries the limb along, lifts it as a fresh evaluation does."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        start = rng.uniform(-100, 100, 2)
        angle = rng.uniform(0, 2 * np.pi)
        along = np.array([np.cos(angle), np.sin(angle)])
        pts = start + np.outer(np.linspace(0, 1, 5), along * rng.uniform(60, 120))
        pts[2] += np.array([-along[1], along[0]]) * rng.uniform(8, 30)
        m = measure(figure().with_part("left_arm", pts).parts[None])
        assert m.lengths[0, 2] == pytest.approx(np.linalg.norm(pts[2] - pts[0]), rel=1e-9)
        assert m.lengths[0, 3] == pytest.approx(np.linalg.norm(pts[4] - pts[2]), rel=1e-9)
    # the torso moved at a key whose arm is drawn so: the fast path lifts it as a fresh one
    base = figure()
    shoulder = base.part("left_arm")[0]
    pts = shoulder + np.outer(np.linspace(0, 1, 5), [30.0, -60.0])
    pts[2] += [15.0, 7.5]
    keys = {0: base, 15: base.with_part("left_arm", pts), 30: base}
    ev = Evaluator(keys, 40)
    ev.stick3d  # noqa: B018
    current = ev.keys
    torso = current[15].part("torso")
    for shift in rng.normal(0, 2.0, (20, 2)):
        current[15] = current[15].with_point("torso", 1, torso[1] + shift)
        ev.set_keys(current, [15])
        fresh = Evaluator(current, 40)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6, equal_nan=True)


def test_the_pose_prior_ships_with_the_package_and_names_its_performers():
    prior = load_prior()
    assert prior.subjects and set(prior.subjects) <= {"01", "02", "05", "06", "07", "10", "13"}
    assert prior.upper.sum() > 0 and prior.lower.sum() > 0 and prior.torso.sum() > 0
    assert prior.straight_count.sum() > 0 and prior.given_count.sum() > 0
    assert np.all(prior.straight >= 0) and prior.straight.sum() > 0
    text = prior.to_json()
    assert PosePrior.from_json(text).subjects == prior.subjects
    with pytest.raises(ValueError, match="pose prior"):
        PosePrior.from_json('{"format": "something else", "version": 1}')
    assert DATA_FILE.endswith(".json")


def test_a_mirror_image_gets_the_mirror_image_of_its_depths():
    """Left and right share the prior: the figure mirrored (x -> -x, left and right
    swapped) is lifted to the mirror image of its 3D pose."""
    rng = np.random.default_rng(9)
    from .figures import random_figure

    keys = {15 * i: random_figure(rng, min_arm=55.0) for i in range(5)}

    def mirrored(pose):
        pose = pose.swapped("arms").swapped("legs")
        parts = pose.parts * [-1.0, 1.0]
        for p, name in enumerate(PART_NAMES):
            for k in range(5):
                pose = pose.with_point(name, k, parts[p, k])
        return pose

    a = Evaluator(keys, 61).stick3d
    b = Evaluator({f: mirrored(p) for f, p in keys.items()}, 61).stick3d
    # sqrt(L² - l²) turns rounding of 1e-14 in a bone lying flat into ~1e-6
    assert np.allclose(b[..., 2], a[:, [0, 2, 1, 4, 3]][..., 2], atol=1e-4)


def test_a_leg_drawn_straight_and_short_is_read_as_a_raised_knee():
    """From the front a raised knee looks like a short straight leg: the thigh points at the
    viewer, the shin hangs down. The prior reads such a stroke with the thigh taking most of
    the shortfall from the leg's reach, not both bones foreshortened alike (which would tilt
    the whole leg by the same angle)."""
    full = figure()
    short = figure(left_leg=(25.0 * 0.35, -100.0 * 0.55))
    ev = Evaluator({0: full, 15: short, 30: full}, 31)
    leg = ev.stick3d[15, PART_INDEX["left_leg"]]
    depth = leg[:, 2] - leg[0, 2]
    assert abs(depth[4]) > 0.5 * ev.true_lengths[6]  # deep: the leg is far from flat
    # alike, every quarter of the stroke would add a quarter of the depth; the thigh, seen
    # end on, puts most of it before the first quarter (measured: 60 % there)
    assert abs(depth[1]) > 0.45 * abs(depth[4])
    drawn = np.linalg.norm(np.diff(short.part("left_leg"), axis=0), axis=1).sum()
    bones = ev.true_lengths[6] + ev.true_lengths[7]
    assert np.linalg.norm(np.diff(leg, axis=0), axis=1).sum() <= bones + 1e-6
    assert drawn < 0.8 * bones


def test_readings_start_with_the_automatic_guess_and_each_lifts_differently():
    full = figure(left_arm_deg=-30)
    short = figure(left_arm_deg=-30, arm_length=48.0)
    keys = {0: full, 10: short}
    ev = Evaluator(keys, 11)
    p = PART_INDEX["left_arm"]
    options = readings(short.parts, ev.true_lengths, p)
    assert 2 <= len(options) <= 4
    m = measure(short.parts[None])
    auto = automatic_signs(short.parts[None], m.lengths, ev.true_lengths)[0, 2 * p : 2 * p + 2]
    lifted = []
    for flags in options:
        assert flags.shape == (4,) and set(flags.tolist()) <= {-1, 1}
        pose = short
        for seg in range(4):
            pose = pose.with_depth("left_arm", seg, int(flags[seg]))
        lifted.append(Evaluator({0: full, 10: pose}, 11).stick3d[10, p, :, 2])
    # the first reading is what the app shows with no flags set
    assert np.allclose(lifted[0], ev.stick3d[10, p, :, 2])
    assert auto[0] == options[0][0]
    for i in range(len(lifted)):
        for j in range(i):
            assert not np.allclose(lifted[i], lifted[j])


def test_a_part_lying_flat_has_a_single_reading():
    pose = figure()
    ev = Evaluator({0: pose, 10: pose}, 11)
    assert len(readings(pose.parts, ev.true_lengths, PART_INDEX["right_leg"])) == 1


@pytest.mark.parametrize(
    ("clip", "ratio", "signs"),
    [
        ("01_01.bvh", 0.9, 0.85),  # fitted performer; measured 0.72 of flat, 94 % of signs
        # held out: 0.54, 79 % (89 % before keys read as profile left their torso's depth
        # out, core.facing.turned_signs: a bone left flat counts as a wrong sign here)
        ("cmu_06_14_basketball_dribble_shoot.bvh", 0.75, 0.75),
        ("cmu_10_01_soccer_kick_daz.bvh", 0.8, 0.8),  # held out: 0.52, 88 %
    ],
)
def test_sparse_keys_on_real_motion_beat_a_flat_answer(clip, ratio, signs):
    """CMU mocap traced as a user traces, a key every 15 frames at 30 fps, no flags."""
    from benchmarks.lifting_accuracy import SPARSE, evaluate_clip

    row = evaluate_clip(asset("bvh", clip), SPARSE)
    print(row)
    assert row.app < ratio * row.flat
    assert row.signs >= signs
    assert row.true_signs < 0.6 * row.flat  # magnitudes: measured 0.44, 0.34, 0.20 of flat


@pytest.mark.assets
def test_the_shipped_prior_is_what_the_fitting_script_makes(assets, tmp_path):
    """pose_prior.json is regenerated by scripts/fit_pose_prior.py, not edited by hand."""
    from scripts.fit_pose_prior import main

    out = tmp_path / "prior.json"
    argv = sys.argv
    sys.argv = ["fit_pose_prior", "--assets", str(assets), "-o", str(out)]
    try:
        main()
    finally:
        sys.argv = argv
    fitted = PosePrior.from_json(out.read_text(encoding="utf-8"))
    shipped = load_prior()
    assert fitted.subjects == shipped.subjects
    names = ("torso", "upper", "lower", "straight", "straight_count", "given", "given_count")
    for name in names + ("torso_depth",):
        assert np.allclose(getattr(fitted, name), getattr(shipped, name), atol=1e-3), name


def _torso_drawings(count: int = 80):
    """Keys (count, 5, 5, 2) of figure()'s limbs on torsos leaning every way, each bone drawn
    between 0.3 and 1 of its length, and the true lengths (10,)."""
    from stickanimator.core.lift import true_lengths

    rng = np.random.default_rng(7)
    base = figure().parts
    lengths = true_lengths(measure(base[None]).lengths)
    keys = np.repeat(base[None], count, axis=0)
    for k in range(count):
        up = lambda deg: np.array([np.sin(np.radians(deg)), np.cos(np.radians(deg))])  # noqa: E731
        shoulders = up(rng.uniform(-70, 70)) * lengths[1] * rng.uniform(0.3, 1.0)
        head = shoulders + up(rng.uniform(-70, 70)) * lengths[0] * rng.uniform(0.3, 1.0)
        keys[k, 0] = [head, shoulders, 2 / 3 * shoulders, 1 / 3 * shoulders, (0.0, 0.0)]
        keys[k, 1:3] += shoulders - base[1, 0]
    return keys, lengths


def test_the_torso_takes_the_fixed_rules_signs_where_the_prior_would_not():
    """Out of subject the prior's torso cells err more than the rule (docs/lifting.md): the
    neck and trunk take the rule's signs even where the prior's cell says otherwise."""
    from stickanimator.core.lift import rule_signs, sign_probabilities
    from stickanimator.core.pose_prior import choose

    keys, lengths = _torso_drawings()
    m = measure(keys)
    rule = rule_signs(keys, m.lengths, lengths)
    torso_p = sign_probabilities(keys, m.lengths, lengths)[0]
    assert (choose(torso_p, rule[:, :2]) != rule[:, :2]).any()  # the prior differs somewhere
    assert np.array_equal(automatic_signs(keys, m.lengths, lengths)[:, :2], rule[:, :2])


def test_a_trunk_drawn_short_takes_the_mocaps_share_of_its_foreshortening():
    """A back that rounds shortens the shoulders-to-hips line as a lean does: the trunk's
    depth is the foreshortening's times the share the fitted mocap gives it."""
    scale = load_prior().torso_scale
    assert 0.4 < scale[1] < 0.9 and 0.4 < scale[0] < 0.9
    upright = figure()
    torso = upright.part("torso")
    short = upright
    for i in range(4):
        short = short.with_point("torso", i, torso[4] + (torso[i] - torso[4]) * [1.0, 0.8])
    ev = Evaluator({0: upright, 10: short, 20: upright}, 21)
    m = measure(ev.key_arrays.parts)
    trunk, drawn = ev.true_lengths[1], m.lengths[1, 1]
    z = ev.stick3d[10, 0, :, 2]
    assert abs(z[1] - z[4]) == pytest.approx(scale[1] * np.sqrt(trunk**2 - drawn**2), rel=1e-6)


def _jittered(keys, sigma: float, seed: int = 0):
    """The keys with their limb points (after each limb's first) jittered by `sigma`, as a
    hand draws (the benchmark's `--noise`)."""
    rng = np.random.default_rng(seed)
    out = {}
    for f, pose in keys.items():
        for p in ("left_arm", "right_arm", "left_leg", "right_leg"):
            for k in range(1, 5):
                pose = pose.with_point(p, k, pose.part(p)[k] + rng.normal(0.0, sigma, 2))
        out[f] = pose
    return out


def test_drawing_noise_is_nil_on_traced_limbs_and_reads_a_hands_jitter():
    """A two-bone limb traced and resampled has its middle point on the line through its
    first or last segment, wherever the elbow lies (before point 1, between, past point 3)."""
    splits = ((10.0, 80.0), (30.0, 60.0), (45.0, 45.0), (60.0, 30.0), (80.0, 10.0))
    keys = {
        12 * i: _traced_arm(figure(), up, lo, bend)
        for i, ((up, lo), bend) in enumerate(
            zip(splits, (40.0, 90.0, 130.0, 60.0, None), strict=True)
        )
    }
    parts = np.stack([keys[f].parts for f in sorted(keys)])
    assert drawing_noise(parts) == pytest.approx(0.0, abs=1e-9)
    noisy = _jittered(keys, 1.5)
    parts = np.stack([noisy[f].parts for f in sorted(noisy)])
    assert 0.5 * 1.5 < drawing_noise(parts) < 1.5 * 1.5


def test_with_drawing_noise_a_limb_reaches_its_longest_drawing_in_one_key(monkeypatch):
    """Each limb's upper bone drawn longest in one key and its lower in another: exact
    strokes add the two (each bone at least its longest drawing), noisy ones take the limb's
    longest drawing in one key, less NOISE_MARGIN times the noise (at most down to
    NOISE_FLOOR); the torso's lengths do not move."""
    rows = np.array(
        [
            [20.0, 60.0, 42.0, 48.0, 42.0, 48.0, 55.0, 50.0, 55.0, 50.0],
            [20.0, 60.0, 40.0, 52.0, 40.0, 52.0, 52.0, 54.0, 52.0, 54.0],
        ]
    )
    longest = rows.max(axis=0)
    exact = lengths_from_longest(longest, "adult", rows)
    assert exact[2:6] == pytest.approx([42.0, 52.0] * 2)
    monkeypatch.setattr(lift, "NOISE_MARGIN", 0.0)
    reach = lengths_from_longest(longest, "adult", rows, noise=1.0)
    assert reach[2] + reach[3] == pytest.approx(92.0)  # 40 + 52, not 42 + 52
    assert reach[6] + reach[7] == pytest.approx(106.0)
    monkeypatch.undo()
    noisy = lengths_from_longest(longest, "adult", rows, noise=1.0)
    assert np.array_equal(noisy[:2], exact[:2])
    assert noisy[2:] == pytest.approx(reach[2:] - NOISE_MARGIN, rel=1e-12)
    rough = lengths_from_longest(longest, "adult", rows, noise=100.0)
    assert rough[2:] == pytest.approx(NOISE_FLOOR * reach[2:], rel=1e-12)


def test_a_limb_drawn_at_full_length_by_a_shaky_hand_has_little_depth():
    """The arm of 40 + 50 drawn unforeshortened in every key, bent or straight, its points
    jittered by 1 % of its length: the elbow's place, and so each bone's drawn length, is off
    by several times that, and |dz| is so steep near l = L that the longest drawing taken as
    the length gave the arm a mean depth of 14 % of its length (46 % at most). With the
    drawing's noise read from the strokes it has a third of that."""
    bends = (30.0, 60.0, 90.0, 120.0, None, 45.0, 100.0, None)
    keys = {12 * i: _traced_arm(figure(), 40.0, 50.0, b) for i, b in enumerate(bends)}
    noisy = _jittered(keys, 0.9)
    ev = Evaluator(noisy, 12 * len(bends))
    arm = ev.stick3d[sorted(noisy), PART_INDEX["left_arm"]]
    depth = np.abs(arm[..., 2] - arm[:, :1, 2])
    assert depth.mean() < 0.07 * 90  # measured 0.050 (0.14 with the longest drawings)
    assert depth.max() < 0.25 * 90  # 0.18 (0.46)


def _flat_by_a_shaky_hand(sigma: float, seed: int = 1, count: int = 3):
    """The test figure drawn flat (the same pose) in `count` keys 12 frames apart, its limb
    points jittered by `sigma` canvas units (the figure is about 250 high), and its engine."""
    keys = _jittered({12 * i: figure() for i in range(count)}, sigma, seed)
    return keys, Evaluator(keys, 12 * count)


@pytest.mark.parametrize("sigma", [1.0, 2.0, 4.0])
def test_a_figure_drawn_flat_by_a_shaky_hand_stays_flat(sigma):
    """The same pose in three keys, its limb points jittered by 1-4 units: each limb is drawn
    the same (within its strokes' noise) in every key, so it is taken at that length and lies
    flat where drawn at it (lift.depth_noise), noise or not; and each part offers one depth
    reading. With the mean depth over the lengths a noisy drawing allows (never 0) each limb
    reached 4-12 % of its length out of the picture plane and offered four readings. (Where
    the noise is read at under half the jitter, e.g. seed 0 at 2 and 4 units, a limb can still
    read deep: docs/lifting.md.)"""
    keys, ev = _flat_by_a_shaky_hand(sigma)
    noise = drawing_noise(ev.key_arrays.parts)
    assert noise > 0
    for f, pose in keys.items():
        lifted = ev.stick3d[f]
        for p in range(5):
            drawn = np.linalg.norm(np.diff(pose.parts[p], axis=0), axis=1).sum()
            length = np.linalg.norm(np.diff(lifted[p], axis=0), axis=1).sum()
            assert length == pytest.approx(drawn, rel=0.02)
            assert np.ptp(lifted[p, :, 2]) < 0.005 * drawn
            options = readings(pose.parts, ev.true_lengths, p, "adult", noise, None, ev.depth_noise)
            assert len(options) == 1, (f, PART_NAMES[p])
    # lift.lift (every frame given, the keys among them) alike
    frames = np.arange(len(ev.frames2d.parts))
    alone = lift.lift(ev.frames2d.parts, frames, np.array(sorted(keys)), ev.key_arrays.depth)
    assert np.ptp(alone[..., 2], axis=-1).max() < 0.005 * 80.0


def test_edits_of_a_figure_drawn_flat_by_a_shaky_hand_update_like_evaluating_everything():
    """Which bones are drawn the same in several keys (and so lie flat: lift.depth_noise) is
    solved with the lengths: every edit path (one limb, the torso) keeps it as a fresh
    evaluation has it, also when an edit makes a limb no longer drawn the same (shortened in
    one key) and when it is drawn the same again."""
    keys, ev = _flat_by_a_shaky_hand(1.0, count=4)
    ev.stick3d  # noqa: B018
    rng = np.random.default_rng(5)
    flats = set()
    for step in range(12):
        k = 12 * int(rng.integers(4))
        pose = ev.keys[k]
        part = ("left_arm", "torso", "right_leg", "left_arm")[step % 4]
        if step % 4 == 3:  # the left arm's hand drawn in to 0.85 of the arm, or back out
            root, hand = pose.part(part)[0], pose.part(part)[4]
            shrink = 0.85 if step % 8 == 3 else 1.0 / 0.85
            pose = pose.with_point(part, 4, root + shrink * (hand - root))
        else:
            for i in range(1, 5):
                pose = pose.with_point(part, i, pose.part(part)[i] + rng.normal(0, 0.5, 2))
        current = dict(ev.keys)
        current[k] = pose
        ev.set_keys(current, [k])
        fresh = Evaluator(current, 48)
        assert np.array_equal(ev.depth_noise, fresh.depth_noise)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6, equal_nan=True)
        flats.add(tuple(ev.depth_noise == 0))
    assert len(flats) > 1  # some edit changed which bones lie flat


def test_the_drawings_noise_is_rounded_so_that_small_edits_leave_the_lengths():
    """Moving points a little (here: the whole jitter 2 % larger) leaves the noise, and so
    every limb's length, as it was (NOISE_STEPS a doubling): a changed length re-lifts every
    frame of the animation."""
    rng = np.random.default_rng(3)
    exact = np.stack([figure(*rng.uniform((-170, 180, 60), (0, 350, 90))).parts for _ in range(10)])
    jitter = np.zeros_like(exact)
    jitter[:, 1:, 1:] = rng.normal(0.0, 1.0, jitter[:, 1:, 1:].shape)
    noise = drawing_noise(exact + jitter)
    assert noise > 0
    assert np.log2(noise) * NOISE_STEPS == pytest.approx(round(np.log2(noise) * NOISE_STEPS))
    assert drawing_noise(exact + 1.02 * jitter) == noise


def test_a_single_noisy_key_keeps_the_proportions_lengths():
    """With one key the proportions give the lengths and no longest of several drawings
    overshoots: the noise's margin is not applied (it would flatten every limb drawn a little
    short of the proportions, as a hand's single drawing is)."""
    row = np.array([[28.8, 86.3, 34.6, 66.4, 38.2, 66.2, 123.6, -123.6, 122.9, -122.9]])
    exact = lengths_from_longest(row[0], "adult", row)
    assert exact[2] > 38.2  # the upper arms lengthened by the proportions: depth
    assert np.array_equal(lengths_from_longest(row[0], "adult", row, noise=4.0), exact)
    two = np.concatenate([row, row])
    assert np.all(lengths_from_longest(row[0], "adult", two, noise=4.0)[2:] < exact[2:])


def _bent_limbs_key(limbs: dict[int, tuple]) -> tuple[np.ndarray, np.ndarray]:
    """One key's parts (1, 5, 5, 2) and true lengths (10,) for limbs given in 3D (part ->
    root, elbow or knee, end; y up, z toward the viewer), each traced as a user traces it: 5
    points equally spaced along its drawn line; the torso drawn straight, 95 long; the other
    limbs not drawn."""
    parts = np.full((1, 5, 5, 2), np.nan)
    parts[0, 0] = [(0.0, 95.0), (0.0, 71.25), (0.0, 47.5), (0.0, 23.75), (0.0, 0.0)]
    lengths = np.array([23.75, 71.25] + [np.nan] * 8)
    for p, joints in limbs.items():
        a, k, e = (np.asarray(j, dtype=float) for j in joints)
        l1, l2 = np.linalg.norm(k[:2] - a[:2]), np.linalg.norm(e[:2] - k[:2])
        for i, s in enumerate(np.linspace(0.0, l1 + l2, 5)):
            parts[0, p, i] = a[:2] + (k[:2] - a[:2]) * min(s / l1, 1.0)
            parts[0, p, i] += (e[:2] - k[:2]) * max((s - l1) / l2, 0.0)
        lengths[2 * p : 2 * p + 2] = np.linalg.norm(k - a), np.linalg.norm(e - k)
    return parts, lengths


def _leg(thigh_deg: float, shin_deg: float) -> tuple:
    """A left leg from the hip, its thigh and shin tilted toward the viewer by these angles
    from hanging straight down (negative: away), a little splayed so that it draws bent."""

    def bone(deg: float, across: float) -> np.ndarray:
        a = np.radians(deg)
        return 45.0 * np.array([across, -np.cos(a), np.sin(a)]) / np.hypot(1.0, across)

    hip = np.array([0.0, 0.0, 0.0])
    knee = hip + bone(thigh_deg, 0.3)
    return hip, knee, knee + bone(shin_deg, -0.2)


@pytest.mark.parametrize(
    ("thigh_deg", "shin_deg", "pair"),
    [(40.0, -30.0, (1, -1)), (40.0, 10.0, (1, 1)), (-10.0, -50.0, (-1, -1))],
)
def test_a_knee_flexes_one_way_and_its_depths_mirrored_bend_it_backwards(thigh_deg, shin_deg, pair):
    """`hinge_bends` reads the knee's bend from both bones' drawn reach and foreshortening:
    the true depths flex it (the shin back from the thigh), the same depths both reversed
    straighten it past straight; a figure turned round reads the turned-round pair alike."""
    from stickanimator.core.lift import hinge_bends
    from stickanimator.core.pose_prior import SIGN_PAIRS

    parts, lengths = _bent_limbs_key({3: _leg(thigh_deg, shin_deg)})
    m = measure(parts)
    assert m.lengths[0, 7] > 0  # drawn bent
    bends = hinge_bends(parts, m.lengths, lengths, np.array([1]))[0, 2]
    flipped = (-pair[0], -pair[1])
    assert bends[SIGN_PAIRS.index(pair)] > 0.05
    assert bends[SIGN_PAIRS.index(flipped)] == pytest.approx(-bends[SIGN_PAIRS.index(pair)])
    turned = parts * [-1.0, 1.0]
    back = hinge_bends(turned, m.lengths, lengths, np.array([-1]))[0, 2]
    assert back[SIGN_PAIRS.index(flipped)] == pytest.approx(bends[SIGN_PAIRS.index(pair)])
    # the left and right arms are not drawn: no bend to read
    assert np.isnan(hinge_bends(parts, m.lengths, lengths, np.array([1]))[0, :2]).all()


def _raised_arm() -> tuple:
    """A left arm raised overhead, the elbow bent so that the forearm goes behind the head
    (upper arm toward the viewer, forearm away), as elbows bend."""
    shoulder = np.array([0.0, 71.25, 0.0])
    elbow = shoulder + 30.0 * np.array([0.4, np.cos(0.5), np.sin(0.5)]) / np.hypot(1.0, 0.4)
    return shoulder, elbow, elbow + 28.0 * np.array([-0.3, np.cos(0.9), -np.sin(0.9)])


def test_without_the_priors_data_a_raised_arm_does_not_bend_its_elbow_backwards(monkeypatch):
    """With no mocap for a drawing the rule's signs apply (upper arm away, forearm forward):
    right for an arm hanging down, but for an arm raised overhead that bends the elbow
    backwards. The guess then takes the likeliest pair that flexes it, and Next Depth
    Reading offers the pairs that flex it before the ones that do not."""
    from stickanimator.core.lift import hinge_bends, rule_signs
    from stickanimator.core.pose_prior import SIGN_PAIRS

    monkeypatch.setattr(lift, "load_prior", lambda: PosePrior.empty())
    hanging = (
        np.array([0.0, 71.25, 0.0]),
        np.array([-8.0, 43.0, -9.0]),
        np.array([-12.0, 20.0, 9.0]),
    )
    parts, lengths = _bent_limbs_key({1: _raised_arm(), 2: hanging})
    m = measure(parts)
    assert (m.lengths[0, [3, 5]] > 0).all()  # both arms drawn bent
    rule = rule_signs(parts, m.lengths, lengths)[0]
    signs = automatic_signs(parts, m.lengths, lengths)[0]
    bends = hinge_bends(parts, m.lengths, lengths, np.array([1]))[0]
    assert tuple(rule[2:4]) == (-1, 1) and bends[0, SIGN_PAIRS.index((-1, 1))] < 0
    assert bends[0, SIGN_PAIRS.index((int(signs[2]), int(signs[3])))] > 0
    assert tuple(signs[4:6]) == tuple(rule[4:6])  # the hanging arm keeps the rule's pair
    options = readings(parts[0], lengths, PART_INDEX["left_arm"])
    pairs = [(int(o[0]), int(o[-1])) for o in options]
    assert pairs[0] == (int(signs[2]), int(signs[3])) and len(pairs) == 4
    assert [bends[0, SIGN_PAIRS.index(p)] > 0 for p in pairs] == [True, True, False, False]
