import numpy as np
import pytest

from stickanimator.core.pose import PART_NAMES, Pose
from stickanimator.core.strokes import StrokeBuilder, build_pose, resample_polyline

from .figures import PELVIS, line, polyline


def test_resample_keeps_ends_and_spaces_points_evenly_by_arc_length():
    rng = np.random.default_rng(3)
    # an L-shaped stroke with unevenly spaced samples
    pts = polyline((0, 0), (30, 0), (30, 90), n=7)
    pts = pts[np.sort(rng.choice(len(pts), 10, replace=False))]
    pts = np.vstack([[0, 0], pts, [30, 90]])
    out = resample_polyline(pts)
    assert out.shape == (5, 2)
    assert np.allclose(out[0], [0, 0]) and np.allclose(out[-1], [30, 90])
    # arc length 120 -> points every 30 along the path
    assert np.allclose(out, [[0, 0], [30, 0], [30, 30], [30, 60], [30, 90]])


def test_torso_is_clipped_at_the_head_and_oriented_from_it():
    pose = Pose()
    builder = StrokeBuilder(pose)
    # drawn upward, from the pelvis into the middle of the head
    result = builder.add(line((0, -10), (0, 120)))
    assert result.accepted and result.part == "torso"
    torso = result.pose.part("torso")
    assert np.allclose(torso[0], [0, 120 - 25])  # on the head circle
    assert np.allclose(torso[-1], [0, -10])


def test_the_first_stroke_must_start_at_the_head():
    result = StrokeBuilder().add(line((200, -200), (260, -300)))
    assert not result.accepted and "torso" in result.reason
    assert result.pose == Pose()


def test_limbs_are_recognised_oriented_joined_and_sided():
    strokes = [
        line((0, 100), PELVIS),
        line((70, 30), (0, 72)),  # an arm drawn from the hand inward, on the screen's right
        line((0, 72), (-70, 30)),
        line((-30, -100), (0, 2)),  # a leg drawn from the foot up, on the screen's left
        line((0, 0), (30, -100)),
    ]
    pose, results = build_pose(strokes)
    assert [r.part for r in results] == ["torso", "left_arm", "right_arm", "right_leg", "left_leg"]
    torso = pose.part("torso")
    for arm in ("left_arm", "right_arm"):
        assert np.allclose(pose.part(arm)[0], torso[1])  # joined at the shoulder
    for leg in ("left_leg", "right_leg"):
        assert np.allclose(pose.part(leg)[0], torso[4])  # joined at the pelvis
    assert pose.part("left_arm")[4, 0] > 0 > pose.part("right_arm")[4, 0]
    assert pose.part("left_leg")[4, 0] > 0 > pose.part("right_leg")[4, 0]
    assert pose.is_complete


def test_a_second_arm_on_the_same_side_reassigns_left_and_right():
    b = StrokeBuilder()
    b.add(line((0, 100), PELVIS))
    first = b.add(line((0, 72), (-30, 10)))  # slightly to the screen's left
    assert first.part == "right_arm"
    second = b.add(line((0, 72), (-80, 40)))  # further left: this one is the right arm
    assert second.part == "right_arm"
    assert b.pose.has("left_arm") and b.pose.part("left_arm")[4, 0] == pytest.approx(-30)


def test_third_arm_becomes_a_leg_and_sixth_stroke_is_refused():
    b = StrokeBuilder()
    b.add(line((0, 100), PELVIS))
    b.add(line((0, 72), (60, 40)))
    b.add(line((0, 72), (-60, 40)))
    third = b.add(line((0, 70), (50, 60)))
    assert third.accepted and third.part.endswith("leg")
    assert np.allclose(b.pose.part(third.part)[0], b.pose.part("torso")[4])
    b.add(line((0, 0), (-30, -100)))
    assert b.pose.is_complete
    sixth = b.add(line((0, 0), (40, -90)))
    assert not sixth.accepted and "complete" in sixth.reason
    assert sixth.pose is b.pose


@pytest.mark.parametrize(
    "stroke, word",
    [
        ([[0, 0], [1, 1]], "short"),
        ([[0, 0]], "two points"),
        ([[0, 0], [np.nan, 5], [10, 10]], "finite"),
        ([[0, 0], [np.inf, 5]], "finite"),
        ("scribble", "numbers"),
        ([[1, 2, 3], [4, 5, 6]], "two points"),
        (line((400, 400), (500, 300)), "shoulder"),
    ],
)
def test_bad_strokes_are_refused_with_a_reason_and_change_nothing(stroke, word):
    b = StrokeBuilder()
    b.add(line((0, 100), PELVIS))
    before = b.pose
    result = b.add(stroke)
    assert not result.accepted
    assert word in result.reason
    assert b.pose == before


def test_redrawn_torso_carries_its_limbs_along():
    pose, _ = build_pose([line((0, 100), PELVIS), line((0, 72), (60, 40))])
    pose = pose.without_part("torso")
    moved = StrokeBuilder(pose).add(line((0, 100), (20, 0)))
    assert moved.accepted
    assert np.allclose(moved.pose.part("left_arm")[0], moved.pose.part("torso")[1])


def test_random_scribbles_never_raise():
    rng = np.random.default_rng(11)
    b = StrokeBuilder()
    for _ in range(300):
        n = int(rng.integers(0, 30))
        stroke = rng.normal(scale=rng.choice([1, 50, 1e6]), size=(n, 2))
        if n and rng.random() < 0.1:
            stroke[rng.integers(0, n)] = np.nan
        result = b.add(stroke)
        assert result.part in (None, *PART_NAMES)


def test_a_flick_next_to_the_head_or_a_joint_is_not_a_part():
    """A 12-unit slip below the head was once taken as the torso, and every later stroke
    then went wrong (found by a usability test)."""
    b = StrokeBuilder()
    flick = b.add(line((0, 94), (2, 82)))
    assert not flick.accepted and "too short" in flick.reason
    assert b.add(line((0, 100), PELVIS)).accepted
    shoulder = b.pose.part("torso")[1]
    stub = b.add(line(shoulder, shoulder + [10, -5]))
    assert not stub.accepted and "arm is too short" in stub.reason
    assert b.add(line(shoulder, shoulder + [40, -30])).part == "left_arm"


def test_an_arm_drawn_from_a_hand_by_the_hip_up_to_the_shoulder_is_an_arm():
    b = StrokeBuilder()
    b.add(line((0, 100), PELVIS))
    torso = b.pose.part("torso")
    shoulder, pelvis = torso[1], torso[4]
    hand = pelvis + np.array([5.0, 0.0])  # 5 units from the pelvis
    top = shoulder + np.array([6.0, -8.0])  # 10 units from the shoulder
    result = b.add(line(hand, top))
    assert result.accepted and result.part in ("left_arm", "right_arm")
    arm = b.pose.part(result.part)
    assert np.allclose(arm[0], shoulder)  # oriented from the shoulder
    assert np.linalg.norm(arm[4] - hand) < 1e-9  # the hand stays by the hip


def test_a_stroke_from_the_pelvis_far_down_is_a_leg_whichever_way_it_is_drawn():
    for stroke in (line(PELVIS, (20, -110)), line((20, -110), (2, 3))):
        b = StrokeBuilder()
        b.add(line((0, 100), PELVIS))
        result = b.add(stroke)
        assert result.part == "left_leg"
        assert np.allclose(b.pose.part("left_leg")[0], b.pose.part("torso")[4])


def _profile_key(front_foot_x: float, back_foot_x: float, front_first: bool, expected=None):
    """A figure facing the screen's right: torso, two arms hanging, and two legs from the pelvis
    with the knees bent forward; the legs are drawn front one first or second."""
    front = polyline(PELVIS, ((front_foot_x + 20) / 2 + 8, -50), (front_foot_x, -100))
    back = polyline(PELVIS, ((back_foot_x) / 2 + 8, -50), (back_foot_x, -100))
    legs = [front, back] if front_first else [back, front]
    strokes = [line((0, 100), PELVIS), line((0, 72), (10, 0)), line((0, 72), (-5, 0)), *legs]
    pose, results = build_pose(strokes, expected=expected)
    assert all(r.accepted for r in results)
    return pose


def test_a_leg_drawn_at_a_new_key_takes_the_name_of_the_leg_it_continues():
    from stickanimator.core.strokes import expected_pose

    keys = {0: _profile_key(30, -30, front_first=True)}  # named by screen side: front = left
    assert keys[0].part("left_leg")[4, 0] > 0
    # passing position: the left leg stands straight under the body, the right swings past
    keys[15] = _profile_key(2, -4, front_first=False, expected=expected_pose(keys, 15))
    # contact again, the other leg in front: the trend of the last two keys names them, so
    # the right leg is now the front one whichever is drawn first
    for front_first in (True, False):
        pose = _profile_key(30, -30, front_first, expected=expected_pose(keys, 30))
        assert pose.part("right_leg")[4, 0] > 0 > pose.part("left_leg")[4, 0]


def test_without_other_keys_screen_side_still_names_the_limbs():
    from stickanimator.core.strokes import expected_pose

    assert expected_pose({}, 0) is None
    pose = _profile_key(30, -30, front_first=False, expected=None)
    assert pose.part("left_leg")[4, 0] > 0


def test_on_a_key_marked_as_seen_from_behind_the_left_limbs_are_on_the_screens_left():
    back = Pose().with_facing(180.0)
    pose, results = build_pose(
        [line((0, 100), PELVIS), line((0, 72), (70, 30)), line((0, 0), (-30, -100))], head=back
    )
    assert [r.part for r in results] == ["torso", "right_arm", "left_leg"]
    assert pose.facing == 180.0
