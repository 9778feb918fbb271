import numpy as np
import pytest

from stickanimator.core.animation import Evaluator
from stickanimator.core.lift import (
    DEFAULT_SIGNS,
    STRAIGHT_TOLERANCE,
    bent_shares,
    bone_depths,
    depth_noise,
    drawing_noise,
    facing_at_keys,
    lengths_from_longest,
    lift,
    measure,
    measure_limbs,
    readings,
    rule_signs,
    segment_directions,
    straight_tolerance,
    true_lengths,
)
from stickanimator.core.pose import PART_INDEX
from stickanimator.core.pose_prior import SHARES, straight_depths

from ..conftest import asset
from .figures import figure


def lifted(keys, count=None, mode="spline"):
    count = count or max(keys) + 1
    return Evaluator(keys, count, mode).stick3d


def test_the_3d_pose_projects_back_onto_the_drawing():
    rng = np.random.default_rng(2)
    keys = {
        int(f): figure(rng.uniform(-170, 0), rng.uniform(180, 350), rng.uniform(30, 90))
        for f in (0, 12, 30, 41)
    }
    ev = Evaluator(keys, 50)
    assert np.array_equal(ev.stick3d[..., :2], ev.frames2d.parts)


def _straight_readings(drawn: float, upper: float, lower: float) -> list[float]:
    """The hand's depth for each share of a straight stroke's shortfall (pose_prior.SHARES)."""
    out = []
    for share in SHARES:
        dz_up, dz_lo, _ = straight_depths(np.array(drawn), upper, lower, share)
        out.append(float(dz_up + dz_lo))
    return out


def test_a_foreshortened_arm_gets_the_depth_its_length_implies():
    # the same 80-unit arm drawn at full length in one key and straight at 48 units, pointing
    # at the viewer (the user said so), in another: its bones take the 32 units it falls
    # short of its reach between them as the prior's reading for a stroke drawn so does
    full, short = (
        figure(left_arm_deg=-30, arm_length=80.0),
        figure(left_arm_deg=-30, arm_length=48.0),
    )
    for seg in range(4):
        short = short.with_depth("left_arm", seg, 1)
    ev = Evaluator({0: full, 10: short}, 11)
    s3 = ev.stick3d
    arm = s3[10, PART_INDEX["left_arm"]]
    upper, lower = ev.true_lengths[2:4]
    assert upper + lower == pytest.approx(80.0)
    depth = arm[4, 2] - arm[0, 2]
    assert min(abs(depth - d) for d in _straight_readings(48.0, upper, lower)) < 1e-6
    assert np.all(segment_directions(arm) >= 0) and depth > 32
    # drawn at full length it stays in the picture plane
    assert np.allclose(s3[0, PART_INDEX["left_arm"], :, 2], s3[0, PART_INDEX["left_arm"], 0, 2])


def test_a_limb_drawn_at_its_longest_in_two_keys_keeps_its_own_length():
    # ten keys (BONE_NAMES columns: neck, trunk, then each limb's upper and lower bone, all
    # drawn bent): the left arm twice at 50/40, the right twice at 53/42, so each keeps its
    # own (a performer's sides differ; taking the longer for both gives the shorter side
    # depth wherever it is drawn at its length); the right leg reaches its longest once,
    # short of the left's, so it may be foreshortened there and takes the pair's
    rows = np.tile([20.0, 80.0, 30, 25, 35, 28, 40, 38, 41, 39], (10, 1))
    rows[[0, 1], 2:4] = 50.0, 40.0
    rows[[3, 4], 4:6] = 53.0, 42.0
    rows[[0, 5], 6:8] = 60.0, 58.0
    rows[7, 8:10] = 55.0, 52.0
    lengths = lengths_from_longest(np.fmax.reduce(rows, axis=0), "adult", rows)
    cap = 1.0 + 1.0 / len(rows) ** 2  # how far the proportions may lengthen a bone
    assert 50.0 <= lengths[2] <= 50.0 * cap and 40.0 <= lengths[3] <= 40.0 * cap
    assert 53.0 <= lengths[4] <= 53.0 * cap and 42.0 <= lengths[5] <= 42.0 * cap
    assert np.allclose(lengths[8:10], lengths[6:8]) and lengths[6] >= 60.0


def test_keys_a_frame_apart_at_a_bone_s_longest_are_one_look_at_it():
    """Every frame a key (as traced video makes them): the frames around a bone's longest all
    draw it within 2 % of it, the same moment drawn again, so a side seen so takes the pair's
    length as a side seen at its longest once does; the same drawings as keys 15 frames
    apart are two looks, and the side keeps its own length."""
    rows = np.tile([20.0, 80.0, 30, 25, 30, 25, 40, 38, 40, 38], (6, 1))
    rows[[2, 3], 2:4] = 50.0, 40.0  # the left arm at its longest at two keys in a row
    rows[4, 4:6] = 53.0, 42.0  # the right arm longer, once
    longest = np.fmax.reduce(rows, axis=0)
    dense = lengths_from_longest(longest, "adult", rows, key_frames=np.arange(6))
    sparse = lengths_from_longest(longest, "adult", rows, key_frames=15 * np.arange(6))
    assert np.allclose(dense[2:4], dense[4:6])  # the pair's
    assert sparse[2] < 50.0 * 1.03 and sparse[4] >= 53.0  # each its own
    assert np.array_equal(sparse, lengths_from_longest(longest, "adult", rows))


def test_flipping_a_segment_flips_the_depth_of_its_bone():
    full, short = figure(left_arm_deg=-30), figure(left_arm_deg=-30, arm_length=48.0)
    i = PART_INDEX["left_arm"]
    away = lifted({0: full, 10: short.with_depth("left_arm", 0, -1).with_depth("left_arm", 3, -1)})
    toward = lifted({0: full, 10: short.with_depth("left_arm", 0, 1).with_depth("left_arm", 3, 1)})
    dz_away = away[10, i, 4, 2] - away[10, i, 0, 2]
    dz_toward = toward[10, i, 4, 2] - toward[10, i, 0, 2]
    # an arm pointing away and one pointing toward are read each as such arms are on motion
    # capture (a straight stroke's shortfall shared between its bones), so not as mirror images
    assert dz_away < -30 and dz_toward > 30
    assert np.all(segment_directions(toward[10, i]) >= 0) and np.all(
        segment_directions(away[10, i]) <= 0
    )


def test_the_elbow_is_where_the_stroke_bends():
    # upper arm drawn short (pointing at the viewer), forearm hanging at full length
    from stickanimator.core.strokes import build_pose

    from .figures import PELVIS, line, polyline

    shoulder = np.array([0.0, 71.25])
    bent = polyline(shoulder, shoulder + [15, 0], shoulder + [15, -38], n=30)
    pose, res = build_pose(
        [
            line((0, 100), PELVIS),
            bent,
            line(shoulder, shoulder + [-40, -38]),
            line(PELVIS, (25, -100)),
            line(PELVIS, (-25, -100)),
        ]
    )
    assert all(r.accepted for r in res)
    m = measure(pose.parts[None])
    # the bend (at arc 15 of 53) lies on point 1 or 2; the upper bone is measured up to it
    upper = m.lengths[0, 2]
    assert upper < 25
    ratios = true_lengths(m.lengths)
    assert ratios[2] > upper  # so the upper arm gets depth, the forearm hardly any


def test_one_odd_stroke_does_not_inflate_every_depth():
    normal = figure()
    odd = figure(arm_length=300.0)  # one key with an absurdly long left arm
    keys = {0: normal, 10: odd, 20: normal}
    s3 = lifted(keys)
    torso, legs = (
        s3[:, PART_INDEX["torso"]],
        s3[:, [PART_INDEX["left_leg"], PART_INDEX["right_leg"]]],
    )
    assert np.abs(torso[..., 2]).max() < 1e-6
    assert np.abs(legs[..., 2] - legs[..., :1, 2]).max() < 1e-6


def test_a_figure_with_its_own_proportions_is_not_given_depth():
    # long-legged and drawn flat in three keys: nothing should sink or come out
    keys = {
        f: figure(left_arm_deg=a, left_leg=(30, -220), right_leg=(-30, -220))
        for f, a in ((0, -60), (15, -30), (30, -80))
    }
    s3 = lifted(keys)
    rel = s3[..., 2] - s3[:, :, :1, 2]
    assert np.abs(rel).max() < 1e-5


def test_depth_never_jumps_between_frames():
    """Continuous, not merely small steps: with four times as many in-betweens of the same
    keys, the largest frame-to-frame change of depth shrinks (at least twofold where it grows
    like sqrt(t) from a bone lying flat at a key, fourfold elsewhere); a jump would not."""
    rng = np.random.default_rng(4)
    poses = []
    for _ in range(9):
        pose = figure(rng.uniform(-150, 0), rng.uniform(180, 330), rng.uniform(35, 90))
        if rng.random() < 0.4:  # the user flipped some segments at some keys
            pose = pose.with_depth("left_arm", int(rng.integers(4)), int(rng.choice([-1, 1])))
        poses.append(pose)
    coarse = lifted({15 * i: p for i, p in enumerate(poses)})
    fine = lifted({60 * i: p for i, p in enumerate(poses)})
    assert np.allclose(fine[::4], coarse, atol=1e-6)  # the same animation, sampled finer
    step_coarse = np.abs(np.diff(coarse[..., 2], axis=0)).max()
    step_fine = np.abs(np.diff(fine[..., 2], axis=0)).max()
    assert step_fine < 0.6 * step_coarse


def test_signs_agree_between_keys_that_agree():
    a, b = figure(left_arm_deg=-30, arm_length=50.0), figure(left_arm_deg=-10, arm_length=40.0)
    full = figure(left_arm_deg=-20)
    s3 = lifted({0: full, 10: a, 30: b, 40: full})
    arm = s3[10:31, PART_INDEX["left_arm"]]
    dz = arm[:, 1, 2] - arm[:, 0, 2]  # the first segment: on the upper arm
    assert np.all(np.sign(dz) == np.sign(dz[0])) and abs(dz[0]) > 5


def test_defaults_bend_elbows_and_knees_the_way_they_bend():
    # upper arm away, forearm forward; thigh forward, shin back (BONE_NAMES order)
    assert list(DEFAULT_SIGNS[2:4]) == [-1, 1] and list(DEFAULT_SIGNS[6:8]) == [1, -1]
    # an upright trunk has the hips a little forward of the shoulders (its far end toward)
    assert DEFAULT_SIGNS[1] == 1


def _turned_round(pose):
    return pose.swapped("arms").swapped("legs")


def test_a_figure_with_its_left_limbs_on_the_left_has_turned_its_back():
    """Every guessed depth reverses (the drawing looks the same); a flag still wins."""
    full, short = figure(left_arm_deg=-30), figure(left_arm_deg=-30, arm_length=48.0)
    front = lifted({0: full, 10: short})
    back = lifted({0: _turned_round(full), 10: _turned_round(short)})
    assert np.allclose(back[..., :2], front[:, [0, 2, 1, 4, 3]][..., :2])
    assert np.allclose(back[..., 2], -front[:, [0, 2, 1, 4, 3]][..., 2], atol=1e-9)
    i = PART_INDEX["right_arm"]  # the foreshortened arm, now named right
    guess = back[10, i, 1, 2] - back[10, i, 0, 2]
    assert abs(guess) > 5
    flagged = lifted(
        {
            0: _turned_round(full),
            10: _turned_round(short).with_depth("right_arm", 0, -int(np.sign(guess))),
        }
    )
    assert (flagged[10, i, 1, 2] - flagged[10, i, 0, 2]) * np.sign(guess) < -5


def test_one_crossed_pair_does_not_turn_the_figure_round():
    pose = figure()
    parts = np.stack([p.parts for p in (pose, pose.swapped("arms"), _turned_round(pose))])
    assert list(facing_at_keys(parts)) == [1, 1, -1]
    # an undrawn pair does not vote
    legless = _turned_round(pose).without_part("left_leg").without_part("right_leg")
    assert list(facing_at_keys(legless.parts[None])) == [-1]


def _squash_torso(pose, factor):
    """The torso drawn `factor` times as tall, about the pelvis (the arms move with it)."""
    torso = pose.part("torso")
    for i in range(4):
        pose = pose.with_point("torso", i, torso[4] + (torso[i] - torso[4]) * [1.0, factor])
    return pose


@pytest.mark.parametrize(("factor", "leans_forward"), [(0.95, False), (0.8, True)])
def test_without_prior_data_a_trunk_tilted_further_than_it_can_lean_back_leans_forward(
    factor, leans_forward
):
    # the fixed rule, where the pose prior has no data: drawn at 0.95 of its length the trunk
    # is tilted by 18 degrees: upright, the shoulders a little behind the hips; at 0.8, by 37
    # degrees, more than the trunk extends: bending forward
    upright = figure()
    keys = {0: upright, 10: _squash_torso(upright, factor), 20: upright}
    ev = Evaluator(keys, 21)
    ka = ev.key_arrays
    m = measure(ka.parts)
    signs = rule_signs(ka.parts, m.lengths, ev.true_lengths)
    assert signs[1, 1] == (-1 if leans_forward else 1)  # trunk: pelvis away = leaning forward


@pytest.mark.parametrize("clip", ["01_01", "01_03"])
def test_every_frame_a_key_real_motion_beats_a_flat_answer(clip):
    """CMU mocap traced as a user traces, every frame a key (docs/lifting.md)."""
    from benchmarks.lifting_accuracy import evaluate_clip

    row = evaluate_clip(asset("bvh", f"{clip}.bvh"), 1)
    print(row)
    assert row.app < {"01_01": 1.0, "01_03": 0.8}[clip] * row.flat
    assert row.true_signs < 0.75 * row.flat


def test_lift_handles_undrawn_parts():
    pose = figure().without_part("right_leg")
    s3 = lift(pose.parts[None], np.array([0]), np.array([0]), pose.depth[None])
    assert np.isnan(s3[0, PART_INDEX["right_leg"]]).all()
    assert np.isfinite(s3[0, PART_INDEX["left_leg"]]).all()


def test_the_first_depth_reading_is_what_the_view_shows_for_a_key_turned_away():
    """Next Depth Reading's first reading is the automatic guess the view shows: for a key the
    animation reads as turned away (here set to 180 degrees, its limbs still drawn where a
    figure facing the viewer has them) the guess is turned round, and so is reading 1."""
    base = figure()
    shoulder = base.part("left_arm")[0]
    arm = shoulder + np.outer(np.linspace(0, 1, 5), [12.0, -20.0])  # short: foreshortened
    arm[2] += [6.0, 3.0]  # bent
    away = base.with_part("left_arm", arm).replace(facing=180.0)
    assert facing_at_keys(away.parts[None])[0] == 1  # its own limbs say it faces the viewer
    ev = Evaluator({0: away}, 5)
    assert ev.key_turn(0) == -1 and ev.key_turn(3) is None
    part = PART_INDEX["left_arm"]
    shown = segment_directions(ev.stick3d[0, part])
    deep = shown != 0
    assert deep.any()
    first = readings(away.parts, ev.true_lengths, part, turn=ev.key_turn(0))[0]
    assert np.array_equal(first[deep], shown[deep])
    unturned = readings(away.parts, ev.true_lengths, part)[0]
    assert not np.array_equal(unturned[deep], shown[deep])


def _arm_points(upper: float, lower: float, bend_deg: float) -> np.ndarray:
    """(5, 2) an arm traced from the origin, the upper arm along +x and the forearm turned
    down by `bend_deg`, resampled to 5 points equally spaced along it."""
    a = np.radians(bend_deg)
    poly = np.array([[0.0, 0.0], [upper, 0.0], [upper + lower * np.cos(a), -lower * np.sin(a)]])
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(poly, axis=0), axis=1))])
    t = np.linspace(0, s[-1], 5)
    return np.stack([np.interp(t, s, poly[:, k]) for k in range(2)], -1)


def test_a_slight_bend_gives_the_elbow_away_on_exact_strokes_and_not_on_noisy_ones():
    """An arm of 40 + 50 bent by 6 degrees strays 2 % of its length from its chord: exact, its
    elbow and both bones come out as drawn; with the noise of a hand (here 1 unit, 1 % of the
    arm) the same stroke reads straight, since where its end segments' lines meet would move
    by several times the noise (lift.straight_tolerance)."""
    arm = _arm_points(40.0, 50.0, 6.0)[None, None]
    share = np.array([0.45])
    _, split, lengths = measure_limbs(arm, share)
    assert lengths[0, 0] == pytest.approx([40.0, 50.0], rel=1e-9)
    assert split[0, 0] == pytest.approx(40.0, rel=1e-3)  # along the stroke through its points
    _, split, lengths = measure_limbs(arm, share, noise=1.0)
    assert split[0, 0] < 0 and lengths[0, 0, 1] < 0  # straight: lifted as a whole
    assert lengths[0, 0, 0] == pytest.approx(-lengths[0, 0, 1])
    total = np.array([90.0])
    assert straight_tolerance(total, 0.0) == pytest.approx(STRAIGHT_TOLERANCE * 90.0)
    tolerances = [float(straight_tolerance(total, n)[0]) for n in (0.01, 0.1, 1.0, 10.0)]
    assert tolerances == sorted(tolerances) and tolerances[-1] < 0.5 * 90.0


def test_with_noise_a_bent_limbs_depth_is_its_mean_over_the_lengths_the_drawing_allows():
    """|dz| = sqrt(L² − l²) of a noisy l overstates the depth near l = L, where it is steep: with
    the strokes' noise a bent limb's bones take the mean depth over the lengths the drawing
    allows, which falls with the drawn length and is about the foreshortening's far from L;
    the torso's bones (not jittered by the noise measured on the limbs) and exact strokes keep
    sqrt(L² − l²)."""
    lengths = np.array([20.0, 60.0, 40.0, 50.0, 40.0, 50.0, 55.0, 55.0, 55.0, 55.0])
    drawn = np.tile(lengths, (6, 1))
    drawn[:, 2] = [10.0, 20.0, 30.0, 36.0, 40.0, 44.0]  # the left upper arm, drawn bent
    drawn[:, 1] = [30.0, 40.0, 50.0, 55.0, 58.0, 60.0]  # the trunk
    taylor = np.sqrt(np.maximum(lengths**2 - drawn**2, 0.0))
    assert np.array_equal(bone_depths(drawn, lengths), taylor)
    noisy = bone_depths(drawn, lengths, noise=0.5)
    assert np.array_equal(noisy[:, :2], taylor[:, :2])
    upper = noisy[:, 2]
    assert np.all(np.diff(upper) < 0)
    assert upper[:2] == pytest.approx(taylor[:2, 2], rel=0.02)
    assert upper[3] < taylor[3, 2]  # near its length: less than the foreshortening's
    assert 0 < upper[4] < 0.2 * 40.0  # drawn at its length: a little depth, not none
    # a limb alone (its two columns, as the engine's one-limb path passes them) alike
    assert np.array_equal(bone_depths(drawn[:, 2:4], lengths[2:4], noise=0.5), noisy[:, 2:4])


def test_a_bone_drawn_the_same_in_several_keys_keeps_the_foreshortening_s_depth_with_noise():
    """Each bone's noise for its depth (lift.depth_noise): none for the torso and for a steady
    bone (drawn the same in several keys), which keeps sqrt(L² − l²), so 0 where drawn at its
    length; the others take the mean over the lengths their noisy drawing allows, as with one
    noise for all. A limb drawn straight is shortened whole only if neither bone is steady."""
    steady = np.zeros(10, dtype=bool)
    steady[[0, 4, 5, 6]] = True
    assert np.array_equal(depth_noise(0.5, steady), [0, 0, 0.5, 0.5, 0, 0, 0, 0.5, 0.5, 0.5])
    lengths = np.array([20.0, 60.0, 40.0, 50.0, 40.0, 50.0, 40.0, 50.0, 55.0, 55.0])
    drawn = np.tile(lengths, (4, 1))
    drawn[:, [2, 4]] = [[20.0], [36.0], [40.0], [44.0]]  # both upper arms, drawn bent
    drawn[:, 8], drawn[:, 9] = [60.0, 100.0, 108.0, 110.0], [-60.0, -100.0, -108.0, -110.0]
    taylor = bone_depths(drawn, lengths)
    noisy = bone_depths(drawn, lengths, noise=0.5)
    mixed = bone_depths(drawn, lengths, noise=depth_noise(0.5, steady))
    assert np.array_equal(mixed[:, 4:6], taylor[:, 4:6])  # the steady left arm: no mean
    assert mixed[2, 4] == 0.0 and noisy[2, 4] > 0.0  # drawn at its length: flat
    assert np.array_equal(mixed[:, 2:4], noisy[:, 2:4])  # the right arm as with one noise
    assert np.array_equal(mixed[:, 8:], noisy[:, 8:])  # the right leg, straight: shortened
    drawn[:, 6], drawn[:, 7] = drawn[:, 8], drawn[:, 9]  # the left leg drawn so: one steady
    mixed = bone_depths(drawn, lengths, noise=depth_noise(0.5, steady))
    assert np.array_equal(mixed[:, 6:8], bone_depths(drawn, lengths)[:, 6:8])


def test_edits_of_noisy_keys_update_like_evaluating_everything():
    """Keys drawn by a shaky hand (noise > 0): every edit path (one limb, the torso, several
    parts) gives what a fresh evaluation gives, also when an edit moves the strokes' noise and
    so how every frame's limbs read (straight or bent) and how deep they are."""
    rng = np.random.default_rng(4)
    keys = {}
    for f in (0, 9, 21, 30, 44, 52, 66):
        pose = figure(rng.uniform(-170, 0), rng.uniform(180, 350), rng.uniform(30, 90))
        for part in ("left_arm", "right_arm", "left_leg", "right_leg"):
            for k in range(1, 5):
                pose = pose.with_point(part, k, pose.part(part)[k] + rng.normal(0, 1.5, 2))
        keys[f] = pose
    count = 80
    ev = Evaluator(keys, count)
    ev.stick3d  # noqa: B018
    noises = {drawing_noise(ev.key_arrays.parts)}
    for step in range(18):
        k = sorted(keys)[int(rng.integers(len(keys)))]
        part = ("torso", "left_arm", "right_leg")[step % 3]
        pose = ev.keys[k]
        scale = 12.0 if step % 4 == 3 else 1.0  # now and then a big jitter: the noise moves
        current = dict(ev.keys)
        for i in range(1, 5):  # as the sketch moves points (a torso joint carries its limbs)
            pose = pose.with_point(part, i, pose.part(part)[i] + rng.normal(0, scale, 2))
        current[k] = pose
        ev.set_keys(current, [k])
        noises.add(drawing_noise(ev.key_arrays.parts))
        fresh = Evaluator(current, count)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6, equal_nan=True)
    assert len(noises) > 1 and min(noises) > 0


def test_with_noise_a_straight_limb_is_shortened_as_a_whole_for_its_mean_depth():
    """A limb drawn straight (its lower column minus its chord) by a shaky hand: its length
    along the stroke is taken for the mean depth the whole limb's noisy drawing allows, and its
    bones share that shortfall as without noise; far from its reach about the same depth."""
    lengths = np.array([20.0, 60.0, 40.0, 50.0])
    chords = np.array([30.0, 60.0, 80.0, 88.0, 90.0])
    drawn = np.stack([np.full(5, 20.0), np.full(5, 60.0), chords, -chords], axis=1)
    exact = bone_depths(drawn, lengths)[:, 2:].sum(axis=1)
    noisy = bone_depths(drawn, lengths, noise=0.5)[:, 2:].sum(axis=1)
    assert np.all(np.diff(noisy) < 0)
    assert noisy[0] == pytest.approx(exact[0], rel=0.02)
    assert noisy[3] < exact[3] and 0 < noisy[4] < 0.2 * 90.0


def _figure_with_left_arm(arm: np.ndarray):
    """The test figure with its left arm's points (5, 2), relative to the shoulder, replaced."""
    pose = figure()
    shoulder = pose.part("left_arm")[0]
    for k in range(1, 5):
        pose = pose.with_point("left_arm", k, shoulder + arm[k])
    return pose


def test_a_straight_limb_takes_the_share_its_stroke_s_slight_bend_measures():
    """An arm of 40 + 40 drawn 30 + 40 long with a bend of half a degree strays 0.2 % of its
    length from its chord: it reads straight, but on exact strokes that bend says where its
    elbow is and so which bone falls short (all of it the upper arm here); with noise the
    measured share weighs stray² / (stray² + (BEND_NOISE × noise)²) against the prior's.
    Limbs drawn bent, or exactly straight, keep the prior's share."""
    arm = _arm_points(30.0, 40.0, 0.5)
    pose = _figure_with_left_arm(arm)
    parts = pose.parts[None]
    rows = measure(parts).lengths
    assert rows[0, 3] < 0  # read straight
    chord = arm[4] - arm[0]
    off = arm[1:4] - arm[0]
    stray = np.max(np.abs(chord[0] * off[:, 1] - chord[1] * off[:, 0])) / np.linalg.norm(chord)
    lengths = np.full(10, 40.0)
    prior = np.array([[np.nan, 0.25, 0.5, 0.5, 0.5]])
    exact = bent_shares(prior, parts, rows, lengths)
    assert exact[0, 1] == pytest.approx(1.0)
    assert np.array_equal(exact[0, 2:], prior[0, 2:])  # the other limbs are exactly straight
    half = bent_shares(prior, parts, rows, lengths, noise=stray / 2.0)
    assert half[0, 1] == pytest.approx(0.25 + 0.5 * 0.75)
    assert bent_shares(prior, parts, rows, lengths, noise=100 * stray)[0, 1] == pytest.approx(
        0.25, abs=1e-3
    )
    bent = _figure_with_left_arm(_arm_points(30.0, 40.0, 20.0)).parts[None]
    assert np.array_equal(
        bent_shares(prior, bent, measure(bent).lengths, lengths), prior, equal_nan=True
    )


def test_an_arm_drawn_almost_straight_gets_the_depth_of_its_foreshortened_bone():
    """The same arm drawn bent at full length (40 + 40) in two keys, then almost straight with
    its upper arm foreshortened to 30 and pointing at the viewer (the user's flags): the upper
    arm takes all of the shortfall, sqrt(40² − 30²) deep, and the forearm lies flat."""
    full = _figure_with_left_arm(_arm_points(40.0, 40.0, 90.0))
    short = _figure_with_left_arm(_arm_points(30.0, 40.0, 0.5))
    for seg in range(4):
        short = short.with_depth("left_arm", seg, 1)
    ev = Evaluator({0: full, 10: full, 20: short}, 21)
    assert ev.true_lengths[2:4] == pytest.approx([40.0, 40.0])
    z = ev.stick3d[20, PART_INDEX["left_arm"], :, 2]
    assert z[4] - z[0] == pytest.approx(np.sqrt(40.0**2 - 30.0**2), rel=1e-3)
    assert z[4] - z[2] == pytest.approx(0.0, abs=1e-3 * 40.0)  # points 2-4 on the forearm
