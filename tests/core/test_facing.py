"""The facing guess: which way a drawn figure faces, from knees, elbows, names and eyes."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.facing import (
    ACROSS_DEPTH,
    BACK,
    FRONT,
    LEFT,
    RIGHT,
    facing_over_keys,
    guess_facing,
    side_votes,
    turned_signs,
    wrap_degrees,
    yaw_between,
)
from stickanimator.core.pose import PART_NAMES

from .figures import polyline


def _parts(torso, arms, legs) -> np.ndarray:
    """(5, 5, 2) from 5-point polylines: each given as a list of corners, resampled."""
    from stickanimator.core.strokes import resample_polyline

    return np.stack([resample_polyline(polyline(*p)) for p in (torso, *arms, *legs)])


TORSO = [(0, 95), (0, 0)]
SHOULDER, HIP = (0, 71.25), (0, 0)


def profile_walk_key(facing: int, swing: float) -> np.ndarray:
    """A walk key seen from the side, facing the screen's right (+1) or left (-1): knees bent
    forward, elbows bent back (forearms forward), one leg `swing` units ahead."""
    f = facing
    arms = [
        [SHOULDER, (f * -15, 35), (f * 10, 10)],  # elbow behind, hand forward
        [SHOULDER, (f * 10, 35), (f * 35, 20)],
    ]
    legs = [
        [HIP, (f * (swing + 15), -50), (f * swing, -100)],  # knee ahead of the shin
        [HIP, (f * (-swing + 15), -50), (f * -swing, -100)],
    ]
    return _parts(TORSO, arms, legs)


def front_key() -> np.ndarray:
    arms = [[SHOULDER, (45, 40), (60, 0)], [SHOULDER, (-45, 40), (-60, 0)]]
    legs = [[HIP, (20, -50), (25, -100)], [HIP, (-20, -50), (-25, -100)]]
    return _parts(TORSO, arms, legs)


@pytest.mark.parametrize("facing, expected", [(1, RIGHT), (-1, LEFT)])
def test_bent_knees_say_which_side_a_profile_figure_faces(facing, expected):
    keys = np.stack([profile_walk_key(facing, s) for s in (25, -25, 25)])
    yaw, confidence = guess_facing(keys)
    assert np.all(yaw == expected)
    assert np.all(confidence > 0.3)


def test_a_symmetric_front_figure_faces_the_viewer_and_swapped_names_turn_its_back():
    key = front_key()
    yaw, _ = guess_facing(key[None])
    assert yaw[0] == FRONT
    swapped = key[[0, 2, 1, 4, 3]]  # left limbs on the screen's left: seen from behind
    yaw, confidence = guess_facing(swapped[None])
    assert yaw[0] == BACK and confidence[0] > 0


def test_a_wave_drawn_from_the_front_faces_the_viewer():
    """A key drawn in the app with the mouse: one arm out to the side with its forearm up (an
    L), the other hanging a little bent, the legs apart. It read as turned 45° (the two
    elbows' bends say "sideways"), though both pairs of limbs lie wider than the body the same
    way round, which a figure seen from the side does not show. Its mirror image faces the
    viewer too."""
    key = np.array(
        [
            [[-1, 95], [-1, 60], [-1, 25], [-1, -10], [-1, -45]],
            [[-1, 60], [27, 67], [66, 58], [74, 94], [79, 133]],
            [[-1, 60], [-19, 57], [-37, 26], [-45, -9], [-51, -45]],
            [[-1, -45], [10, -83], [19, -123], [22, -164], [24, -205]],
            [[-1, -45], [-10, -83], [-19, -124], [-23, -164], [-26, -205]],
        ],
        dtype=float,
    )
    mirrored = key[[0, 2, 1, 4, 3]] * np.array([-1.0, 1.0])
    for drawn in (key, mirrored):
        yaw, _ = guess_facing(drawn[None])
        assert yaw[0] == FRONT, yaw


def test_a_glance_turns_the_head_only_and_eyes_pushed_all_the_way_turn_the_body():
    key = front_key()[None]
    yaw, _ = guess_facing(key, np.array([[0.5, 0.0]]))  # a glance at a waving hand
    assert yaw[0] == FRONT
    yaw, _ = guess_facing(key, np.array([[-1.0, 0.0]]))
    assert yaw[0] == -45.0


def test_a_key_with_no_evidence_takes_the_nearest_confident_keys_facing():
    yaw = np.array([RIGHT, FRONT, FRONT, FRONT, LEFT])
    confidence = np.array([0.9, 0.0, 0.0, 0.0, 0.9])
    assert facing_over_keys(yaw, confidence).tolist() == [RIGHT, RIGHT, RIGHT, LEFT, LEFT]
    none = np.zeros(5)
    assert facing_over_keys(yaw, none).tolist() == yaw.tolist()


def test_undrawn_limbs_do_not_break_the_guess():
    key = profile_walk_key(1, 20)
    key[[1, 2]] = np.nan  # no arms yet
    yaw, _ = guess_facing(key[None])
    assert yaw[0] == RIGHT
    empty = np.full((1, 5, 5, 2), np.nan)
    yaw, confidence = guess_facing(empty)
    assert yaw[0] == FRONT and confidence[0] == 0


def test_yaw_interpolates_the_short_way_round():
    assert yaw_between(170.0, -170.0, 0.5) == pytest.approx(180.0)
    assert yaw_between(-90.0, 60.0, 0.5) == pytest.approx(-15.0)
    assert yaw_between(-150.0, 150.0, 0.25) == pytest.approx(-165.0)
    assert wrap_degrees(540.0) == pytest.approx(180.0)
    assert wrap_degrees(-190.0) == pytest.approx(170.0)


@pytest.mark.assets
@pytest.mark.parametrize("view", [RIGHT, LEFT, BACK])
def test_on_a_walk_turned_to_the_side_or_away_the_guess_is_mostly_right(assets, view):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from benchmarks.facing_accuracy import accuracy
    from stickanimator.io.bvh import read_bvh

    # subject 07 is held out of the tuning of the thresholds
    motion = read_bvh(assets / "bvh" / "cmu_07_01_walk.bvh")
    _, right, keys = accuracy(motion, view)
    assert keys >= 5
    assert right >= 0.8


def test_the_evaluator_turns_the_figure_between_keys_the_short_way():
    from stickanimator.core.animation import Evaluator

    from .figures import figure

    keys = {0: figure().with_facing(170.0), 10: figure().with_facing(-170.0), 20: figure()}
    ev = Evaluator(keys, 30)
    yaw = ev.facing
    assert yaw[0] == pytest.approx(170.0) and yaw[10] == pytest.approx(-170.0)
    # 170 -> -170 passes through 180, not through 0
    assert np.all(np.abs(yaw[1:10]) >= 170.0 - 1e-9)
    # the last key leaves it to the drawing: a front-facing figure
    assert yaw[20] == pytest.approx(0.0) and yaw[29] == pytest.approx(0.0)
    # a facing set at a key is an edit the evaluator sees
    keys[20] = keys[20].with_facing(90.0)
    ev.set_keys(keys, [20])
    assert ev.facing[25] == pytest.approx(90.0)
    assert ev.copy().facing[25] == pytest.approx(90.0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_figure_drawn_from_behind_lifts_to_the_front_pose_turned_round(seed):
    """The same pose seen from behind: its drawing is the front drawing mirrored (the left arm
    now on the screen's left), marked as facing away. Its 3D pose is the front one turned a
    half turn about the vertical (x and z reversed, relative to each part's root)."""
    from stickanimator.core.animation import Evaluator

    from .figures import random_figure
    from .mocap import relative_depth

    rng = np.random.default_rng(seed)
    front = random_figure(rng)
    axis_x = front.part("torso")[4, 0]
    parts = front.parts.copy()
    parts[..., 0] = 2 * axis_x - parts[..., 0]
    back = front.replace(
        parts=parts, head_center=[2 * axis_x - front.head_center[0], front.head_center[1]]
    ).with_facing(180.0)
    f3 = Evaluator({0: front}, 1).stick3d
    b3 = Evaluator({0: back}, 1).stick3d
    assert Evaluator({0: back}, 1).facing[0] == pytest.approx(180.0)
    assert np.allclose(b3[..., 0], 2 * axis_x - f3[..., 0], atol=1e-9)
    assert np.allclose(relative_depth(b3), -relative_depth(f3), atol=1e-6)


def test_a_facing_set_by_the_user_decides_front_or_back_for_the_depth_guess():
    """A key marked as facing away has its depth guesses turned round, whichever side its
    limbs' names are on; with no facing set, the names' sides decide as before."""
    from stickanimator.core.animation import Evaluator

    from .figures import random_figure
    from .mocap import relative_depth

    rng = np.random.default_rng(5)
    pose = random_figure(rng)
    plain = relative_depth(Evaluator({0: pose}, 1).stick3d)
    marked = relative_depth(Evaluator({0: pose.with_facing(180.0)}, 1).stick3d)
    assert np.abs(plain).max() > 1.0  # the guess gives the figure some depth
    assert np.allclose(marked, -plain, atol=1e-6)


def test_in_profile_the_depth_guess_goes_across_the_body_not_forward():
    """Seen from the side, a forward lean lies in the picture plane: a torso drawn short
    leans sideways, which is rare, so it is read as upright in depth; a limb drawn short
    reaches across the body, its upper bone out from the midline (the left limbs' away from
    the viewer when the figure faces the screen's right) and its lower bone back in. A flag
    the user set still decides."""
    from stickanimator.core.animation import Evaluator

    from .figures import random_figure
    from .mocap import relative_depth

    pose = random_figure(np.random.default_rng(5))
    short = pose.with_point("torso", 4, pose.parts[0, 4] + (0.0, 20.0))  # the torso drawn short
    # and every limb drawn short (a limb drawn at its longest at both keys keeps that length,
    # with no depth to guess)
    parts = short.parts.copy()
    parts[1:] = parts[1:, :1] + 0.7 * (parts[1:] - parts[1:, :1])
    short = short.replace(parts=parts)

    def lifted(yaw: float | None) -> np.ndarray:
        keys = {0: pose.with_facing(yaw), 10: short.with_facing(yaw)}
        return relative_depth(Evaluator(keys, 11).stick3d)[10]

    plain, z = lifted(None), lifted(90.0)
    assert np.abs(plain[0]).max() > 1.0 and np.allclose(z[0], 0.0)  # the torso: upright
    assert np.abs(plain[1:]).max() > 1.0 and not np.allclose(z[1:], plain[1:])
    assert np.allclose(lifted(-90.0)[0], 0.0)
    # a flag the user set decides, as seen from the front
    limb = int(np.argmax(np.abs(plain[1:]).max(axis=1))) + 1
    name = PART_NAMES[limb]
    flagged = {0: pose, 10: short}
    for seg in range(4):
        flagged[10] = flagged[10].with_depth(name, seg, 1)

    def lifted_flagged(yaw: float | None) -> np.ndarray:
        keys = {f: p.with_facing(yaw) for f, p in flagged.items()}
        return relative_depth(Evaluator(keys, 11).stick3d)[10, limb]

    assert np.abs(lifted_flagged(None)).max() > 1.0 and not np.allclose(z[limb], plain[limb])
    assert np.allclose(lifted_flagged(90.0), lifted_flagged(None))


def test_turned_signs_go_forward_by_the_cosine_and_across_by_the_sine():
    signs = np.array([[1, -1, 1, 1, -1, 1, 1, -1, -1, -1]], dtype=np.int8)
    for yaw in (0.0, 180.0):  # front and back: the signs as guessed (already turned round)
        assert np.array_equal(turned_signs(signs, np.array([yaw])), signs.astype(float))
    across = ACROSS_DEPTH * np.array([0, 0, 1, -1, -1, 1, 1, -1, -1, 1])
    assert np.allclose(turned_signs(signs, np.array([90.0])), -across)
    assert np.allclose(turned_signs(signs, np.array([-90.0])), across)
    # a three-quarter key keeps the guesses as they are; turned further, they turn by the
    # share of the way from three-quarter to profile
    for yaw in (30.0, 45.0, -45.0, 135.0, -150.0):
        assert np.array_equal(turned_signs(signs, np.array([yaw])), signs.astype(float))
    half = turned_signs(signs, np.array([67.5]))
    assert np.allclose(half, np.clip(np.sqrt(0.5) * (signs - across), -1, 1))
    assert np.allclose(
        turned_signs(signs, np.array([-112.5])), np.clip(np.sqrt(0.5) * (signs + across), -1, 1)
    )


def test_setting_a_keys_facing_updates_like_evaluating_everything():
    from stickanimator.core.animation import Evaluator

    from .figures import random_figure

    rng = np.random.default_rng(9)
    frames = np.cumsum(rng.integers(5, 25, size=8))
    keys = {int(f): random_figure(rng) for f in frames}
    count = int(frames[-1]) + 10
    ev = Evaluator(keys, count)
    ev.stick3d  # noqa: B018  (fill the caches)
    for k, yaw in ((int(frames[3]), 180.0), (int(frames[5]), 90.0), (int(frames[3]), None)):
        keys[k] = keys[k].with_facing(yaw)
        ev.set_keys(keys, [k])
        fresh = Evaluator(keys, count)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-5, equal_nan=True)
        assert np.allclose(ev.facing, fresh.facing)


def traced_front_key(legs_cross: float, arms_out: float, hands_up: float = 0.0) -> np.ndarray:
    """A figure facing the viewer traced from a person (true names, no shoulder or hip
    width: each limb starts at its torso joint): the arms hang `arms_out` outward at the
    hands, and the feet fall `legs_cross` inside the hips, so that on screen the legs cross
    a little, as a walker's do. `hands_up` raises the hands (the arms drawn shorter: reaching
    toward or away from the viewer)."""
    elbow = 35 + hands_up / 2
    arms = [
        [SHOULDER, (arms_out / 2, elbow), (arms_out, hands_up)],
        [SHOULDER, (-arms_out / 2, elbow), (-arms_out, hands_up)],
    ]
    legs = [
        [HIP, (-legs_cross, -50), (-legs_cross, -100)],
        [HIP, (legs_cross, -50), (legs_cross, -100)],
    ]
    return _parts(TORSO, arms, legs)


def test_legs_within_the_hips_width_do_not_turn_a_traced_figure_round():
    from stickanimator.core.facing import front_evidence

    key = traced_front_key(legs_cross=8.0, arms_out=6.0)
    assert side_votes(key[None])[0] == 0  # the names' vote alone would be a tie
    evidence, decisive = front_evidence(key[None])
    assert evidence[0] > 0 and not decisive[0]
    yaw, confidence = guess_facing(key[None])
    assert yaw[0] == FRONT and confidence[0] > 0
    # seen from behind (mirrored, names kept) it turns its back
    behind = key.copy()
    behind[..., 0] *= -1
    assert guess_facing(behind[None])[0][0] == BACK


def test_a_run_of_keys_between_profiles_takes_one_side_from_its_keys_pooled():
    """A few keys with the arms reaching across the body (their sides reversed) among keys
    with the arms hanging: no profile key between, so they cannot have turned round."""
    from stickanimator.core.facing import turned_back

    hanging = traced_front_key(legs_cross=8.0, arms_out=10.0)
    reaching = traced_front_key(legs_cross=8.0, arms_out=-4.0)
    keys = np.stack([hanging, reaching, reaching, hanging, hanging])
    assert not turned_back(keys).any()
    yaw, _ = guess_facing(keys)
    assert np.all(yaw == FRONT)
    # the same figures seen from behind
    behind = keys.copy()
    behind[..., 0] *= -1
    assert turned_back(behind).all()
    # a profile key bounds a run: after it, the figure may face the other way
    profile = profile_walk_key(1, 20)
    mixed = np.stack([hanging, hanging, profile, behind[0], behind[1]])
    assert turned_back(mixed).tolist()[3:] == [True, True]
    assert turned_back(mixed).tolist()[:2] == [False, False]
    # a key the user set bounds a run too, and is as set
    explicit = np.array([np.nan, np.nan, 180.0, np.nan, np.nan])
    assert turned_back(keys, explicit).tolist() == [False, False, True, False, False]


def test_a_key_with_both_pairs_swapped_turns_its_back_among_front_keys():
    from stickanimator.core.facing import turned_back

    front = front_key()
    swapped = front[[0, 2, 1, 4, 3]]
    keys = np.stack([front, front, swapped, front])
    assert turned_back(keys).tolist() == [False, False, True, False]
    assert guess_facing(keys)[0].tolist() == [FRONT, FRONT, BACK, FRONT]


def test_an_edit_that_turns_the_other_keys_of_its_run_updates_like_a_fresh_evaluation():
    from stickanimator.core.animation import Evaluator
    from stickanimator.core.pose import Pose

    def pose(parts: np.ndarray) -> Pose:
        return Pose(head_center=(0.0, 120.0), head_radius=25.0, parts=parts)

    def key(frame: int, arms_out: float) -> Pose:
        return pose(traced_front_key(8.0, arms_out, hands_up=30.0 * (frame % 20 == 0)))

    frames = range(0, 110, 10)
    keys = {f: key(f, 40.0 if f == 0 else 2.0) for f in frames}
    ev = Evaluator(keys, 120)
    ev.stick3d  # noqa: B018  (fill the caches)
    assert np.all(ev.key_facing == FRONT)
    # the first key's arms moved across the body (their lengths kept, so the true lengths
    # stay as they were): the run's pooled evidence now says back, for the keys far beyond
    # the frames that key's edit reaches too
    keys[0] = key(0, -40.0)
    ev.set_keys(keys, [0])
    fresh = Evaluator(keys, 120)
    assert np.all(fresh.key_facing == BACK)
    assert np.allclose(ev.key_facing, fresh.key_facing)
    assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6, equal_nan=True)


@pytest.mark.assets
def test_mocap_seen_from_behind_lifts_as_well_as_from_the_front(assets):
    """The back view is the front view mirrored (names kept): with the facing right, its
    lift is the front one turned round, so the depth error is the same."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from benchmarks.facing_accuracy import depth_by_view

    clip = assets / "bvh" / "cmu_07_01_walk.bvh"  # held out of the tuning
    front, _ = depth_by_view(clip, FRONT)
    back, _ = depth_by_view(clip, BACK)
    assert back == pytest.approx(front, abs=1e-3)


def test_deep_bends_with_the_thighs_short_on_screen_read_three_quarter_not_profile():
    """Seen from the side a bent knee is drawn at full length; turned only part way, a deep
    bend (a seat) shows as much bend, but with the thighs pointing at the viewer."""
    from stickanimator.core.facing import in_plane_evidence, sideways_evidence

    arms = [[SHOULDER, (2, 35), (4, 0)], [SHOULDER, (-2, 35), (-4, 0)]]  # hanging
    legs = [[HIP, (30, -10), (22, -60)], [HIP, (28, -12), (20, -62)]]  # thighs short
    seat = _parts(TORSO, arms, legs)
    keys = np.stack([profile_walk_key(1, 25), seat, profile_walk_key(1, -25)])
    side, in_plane = sideways_evidence(keys), in_plane_evidence(keys)
    assert np.all(side > 0.7)  # all three bend toward the screen's right
    assert in_plane[1] < 0.7 < in_plane[0]
    yaw, _ = guess_facing(keys)
    assert yaw.tolist() == [RIGHT, 45.0, RIGHT]
    # the same seat with its names on the other sides is turned away: three-quarter back
    swapped = keys.copy()
    swapped[1] = seat[[0, 2, 1, 4, 3]]
    assert guess_facing(swapped)[0][1] == 135.0
