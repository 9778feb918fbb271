"""The facing guess over a sequence of keys: what a turned key's limbs say, how far a figure can
turn between keys, and the per-key cache an edit keeps."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core import facing
from stickanimator.core.facing import (
    BACK,
    FRONT,
    RIGHT,
    FacingTrack,
    depth_facings,
    key_facings,
    turned_back,
)

from . import test_facing as base

#: Knees bent deep with the thighs pointing at the viewer (short on screen): turned part way
#: toward the screen's right (`test_facing`'s seat).
SEAT_LEGS = [[base.HIP, (30, -10), (22, -60)], [base.HIP, (28, -12), (20, -62)]]


def punch_key() -> np.ndarray:
    """A fighter turned a three-quarter way toward the screen's right, the right fist thrown
    forward at shoulder height, the left held by the chest: turned part way, the fist's reach
    forward puts the right arm on the screen's right of the left one, as if crossed."""
    arms = [[base.SHOULDER, (-4, 40), (-2, 12)], [base.SHOULDER, (30, 72), (62, 72)]]
    return base._parts(base.TORSO, arms, SEAT_LEGS)


def test_arms_crossed_by_their_reach_in_a_three_quarter_key_do_not_turn_the_back():
    """Keys facing the viewer, a punch seen three-quarter, two keys guarding with the arms a
    little across the body, a second punch: no key in profile, so the figure cannot have
    turned round, and a turned key's arms say little about front or back."""
    hang = base.traced_front_key(legs_cross=8.0, arms_out=10.0)
    guard = base.traced_front_key(legs_cross=8.0, arms_out=-3.0)
    keys = np.stack([hang, hang, punch_key(), guard, guard, punch_key(), hang, hang])
    assert key_facings(keys, None, None).tolist() == [0, 0, 45, 0, 0, 45, 0, 0]
    assert not turned_back(keys).any()
    behind = keys.copy()
    behind[..., 0] *= -1  # the same seen from behind (names kept)
    assert key_facings(behind, None, None).tolist() == [180, 180, -135, 180, 180, -135, 180, 180]
    assert turned_back(behind).all()


def test_keys_saying_nothing_between_two_profile_keys_on_the_same_side_stay_in_profile():
    """A profile walk's straight-legged key, its arms a hair apart: a figure seen from the
    side before and after did not turn to face the viewer in between."""
    straight = base.traced_front_key(legs_cross=0.0, arms_out=1.0)
    keys = np.stack([base.profile_walk_key(1, 25), straight, base.profile_walk_key(1, -25)])
    assert key_facings(keys, None, None).tolist() == [RIGHT, RIGHT, RIGHT]
    # arms clearly apart say it turned to the viewer (a run of keys facing the viewer)
    apart = base.traced_front_key(legs_cross=0.0, arms_out=12.0)
    keys[1] = apart
    assert key_facings(keys, None, None).tolist() == [RIGHT, FRONT, RIGHT]


def test_a_profile_key_between_two_keys_facing_the_viewer_turns_only_three_quarter():
    front = base.front_key()
    keys = np.stack([front, front, base.profile_walk_key(1, 25), front, front])
    assert key_facings(keys, None, None).tolist() == [FRONT, FRONT, 45.0, FRONT, FRONT]
    swapped = front[[0, 2, 1, 4, 3]]  # both pairs swapped: turned away
    keys = np.stack([swapped, swapped, base.profile_walk_key(1, 25), swapped, swapped])
    assert key_facings(keys, None, None).tolist() == [BACK, BACK, 135.0, BACK, BACK]
    # between the viewer and the back it passes through profile
    keys = np.stack([front, front, base.profile_walk_key(1, 25), swapped, swapped])
    assert key_facings(keys, None, None).tolist() == [FRONT, FRONT, RIGHT, BACK, BACK]
    # and a profile walk stays in profile
    walk = np.stack([base.profile_walk_key(1, s) for s in (25, -25, 25, -25)])
    assert key_facings(walk, None, None).tolist() == [RIGHT] * 4


def test_the_profile_keys_at_the_ends_of_a_turn_are_part_way_round():
    """Keys half a second apart: a figure seen in profile next to a key facing the viewer (or
    away) is turning, part way round, unless its own limbs' sides say the other way round."""
    front = base.front_key()
    back = front[[0, 2, 1, 4, 3]]  # both pairs swapped: turned away

    def walk(swing: float) -> np.ndarray:
        return base.profile_walk_key(1, swing)

    keys = np.stack([front, front, walk(25), walk(-25), walk(25), front, front])
    assert key_facings(keys, None, None).tolist() == [0, 0, 45, RIGHT, 45, 0, 0]
    keys = np.stack([front, front, walk(25)])  # the animation's end
    assert key_facings(keys, None, None).tolist() == [0, 0, 45]
    keys = np.stack([front, walk(25), walk(-25), walk(25), back, back])
    assert key_facings(keys, None, None).tolist() == [0, 45, RIGHT, 135, BACK, BACK]
    # a key the user set is as set, and bounds the turn
    explicit = np.array([np.nan, RIGHT, np.nan, np.nan, np.nan, np.nan])
    assert key_facings(keys, None, explicit).tolist()[:3] == [0, RIGHT, RIGHT]
    # a profile key whose own sides say it is turned away does not turn toward the viewer
    away = walk(25)[[0, 2, 1, 4, 3]]
    away[1:3, 1:, 0] += np.array([-8.0, 8.0])[:, None]  # the arms clearly turned round
    keys = np.stack([front, front, away, walk(-25), walk(25)])
    assert key_facings(keys, None, None).tolist()[2] == RIGHT


def test_a_key_turned_part_way_toward_a_front_neighbour_is_lifted_facing_the_viewer():
    """The profile keys at the ends of a turn read three-quarter toward the keys facing the
    viewer; their own limbs' sides, a profile walk's reach, say next to nothing (a hair
    toward the back). The depth guesses read them as the yaw shows them, facing the viewer,
    not turned round (which reversed every guess of a key at 45 degrees)."""
    front = base.front_key()

    def walk(swing: float) -> np.ndarray:
        return base.profile_walk_key(1, swing)

    keys = np.stack([front, front, walk(25), walk(-25), walk(25), front, front])
    assert turned_back(keys)[[2, 4]].all()  # the keys' own reading
    ka = _Keys(np.arange(len(keys)) * 15, keys)
    track = FacingTrack()
    assert track.key_yaw(ka).tolist() == [0, 0, 45, RIGHT, 45, 0, 0]
    turns = track.turns(ka)
    assert [turns[i] for i in (2, 4)] == [1, 1]


def test_a_profile_key_between_keys_not_both_in_profile_is_lifted_three_quarter():
    """For the depth guesses only: a key guessed in profile whose neighbours are not both in
    profile toward its side is most often part of a turn, and is lifted part way round (from
    the viewer or the back, by its turn); the yaw shown stays. A profile walk stays in profile, so
    does a key the user set, and the animation's ends count as in profile."""
    front = base.front_key()

    def walk(swing: float) -> np.ndarray:
        return base.profile_walk_key(1, swing)

    keys = np.stack([front, walk(25), walk(-25), front])
    ka = _Keys(np.arange(4) * 15, keys)
    track = FacingTrack()
    assert track.key_yaw(ka).tolist() == [0, 45, RIGHT, 0]
    turned = track.turns(ka)[2] < 0  # its own limbs' sides
    part_way = facing.LONE_PROFILE_YAW
    assert 45.0 < part_way < RIGHT
    assert track.depth_yaw(ka).tolist() == [0, 45, BACK - part_way if turned else part_way, 0]
    explicit = np.array([np.nan, np.nan, RIGHT, np.nan])
    assert depth_facings(keys, None, explicit)[2] == RIGHT
    stride = np.stack([walk(s) for s in (25, -25, 25, -25)])
    assert depth_facings(stride, None, None).tolist() == [RIGHT] * 4
    assert depth_facings(stride[:1], None, None).tolist() == [RIGHT]
    mirrored = stride.copy()
    mirrored[..., 0] *= -1  # facing the screen's left
    assert depth_facings(mirrored, None, None).tolist() == [-RIGHT] * 4


class _Keys:
    """The parts of `interpolate.KeyArrays` a FacingTrack reads."""

    def __init__(self, frames, parts, facing=None):
        self.frames = np.asarray(frames)
        self.parts = np.asarray(parts, dtype=float)
        self.eyes = np.zeros((len(self.frames), 2))
        self.facing = np.full(len(self.frames), np.nan) if facing is None else facing


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_track_after_an_edit_recomputes_only_the_edited_keys_and_matches_a_fresh_one(
    seed, monkeypatch
):
    from .figures import random_figure

    rng = np.random.default_rng(seed)
    frames = np.arange(0, 300, 15)
    parts = np.stack([random_figure(rng).parts for _ in frames])
    track = FacingTrack()
    track.turns(_Keys(frames, parts))
    track.key_yaw(_Keys(frames, parts))
    sizes: list[int] = []
    real = facing.features
    monkeypatch.setattr(facing, "features", lambda limbs: sizes.append(len(limbs)) or real(limbs))
    for _ in range(6):
        edited = int(rng.integers(len(frames)))
        parts = parts.copy()
        parts[edited] = random_figure(rng).parts  # a whole new drawing at one key
        if rng.random() < 0.3:
            parts[edited] = parts[edited][[0, 2, 1, 4, 3]]  # and turned round
        ka = _Keys(frames, parts)
        track.clear([int(frames[edited])])
        sizes.clear()
        turns, yaw = track.turns(ka), track.key_yaw(ka)
        assert sizes == [1]  # one key's features, once
        fresh = FacingTrack()
        assert turns.tolist() == fresh.turns(ka).tolist()
        assert np.array_equal(yaw, fresh.key_yaw(ka))
        assert np.array_equal(yaw, key_facings(parts, ka.eyes, ka.facing))
        depth = track.depth_yaw(ka)
        assert np.array_equal(depth, fresh.depth_yaw(ka))
        assert np.array_equal(depth, depth_facings(parts, ka.eyes, ka.facing))
    # keys added or removed: everything recomputed
    ka = _Keys(frames[:-1], parts[:-1])
    track.clear([int(frames[-1])])
    sizes.clear()
    turns = track.turns(ka)
    assert sizes == [len(frames) - 1]
    assert turns.tolist() == FacingTrack().turns(ka).tolist()
    # a copy keeps its own cache
    other = track.copy()
    other.clear([int(frames[0])])
    assert track.turns(ka).tolist() == other.turns(ka).tolist()


def test_limb_edits_that_turn_keys_sideways_update_like_evaluating_everything():
    """A limb edit that turns its key (or, through the keys either side, another key) to or
    from profile changes how far forward or across every bone's depth goes
    (`facing.turned_signs`): the edit cannot be the limb's alone. Checked against a fresh
    evaluation after each edit, with edits of both kinds among them."""
    from stickanimator.core.animation import Evaluator
    from stickanimator.core.pose import PART_INDEX, Pose

    rng = np.random.default_rng(3)
    front, walk = base.front_key(), base.profile_walk_key(1, 25)

    def pose(parts: np.ndarray) -> Pose:
        parts = parts.copy()
        drop = rng.uniform(0.0, 25.0)  # the torso drawn short by a lean
        parts[0, :, 1] = parts[0, :, 1] * (95.0 - drop) / 95.0 + drop
        parts[1:3] += parts[0, 1] - parts[1:3, :1]
        parts[3:] += parts[0, 4] - parts[3:, :1]
        return Pose(head_center=(0.0, 120.0), head_radius=25.0, eyes=(0.0, 0.0), parts=parts)

    keys = {15 * i: pose(walk if rng.random() < 0.5 else front) for i in range(8)}
    count = 15 * 7 + 10
    ev = Evaluator(keys, count)
    ev.stick3d  # noqa: B018  (fill the caches)
    own = others = 0
    for _ in range(30):
        before = dict(zip(sorted(ev.keys), ev.key_facing.tolist(), strict=True))
        k = 15 * int(rng.integers(8))
        leg = ("left_leg", "right_leg")[int(rng.integers(2))]
        source = walk if rng.random() < 0.5 else front
        current = ev.keys
        p = current[k]
        root = p.parts[PART_INDEX[leg], 0]
        new = source[PART_INDEX[leg]] - source[PART_INDEX[leg], 0] + root
        current[k] = p.with_part(leg, new)
        ev.set_keys(current, [k])
        fresh = Evaluator(current, count)
        # 1e-4, not 1e-6: an edit can move a solved length by an ulp (2e-14), which the
        # engine takes as unchanged (`animation._differ`), and sqrt(L² - l²) turns it into
        # 1.5e-6 of depth on a bone drawn at its length
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-4)
        after = dict(zip(sorted(current), fresh.key_facing.tolist(), strict=True))
        own += before[k] != after[k]
        others += any(before[f] != after[f] for f in before if f != k)
    assert own and others


@pytest.mark.parametrize("side", [RIGHT, -RIGHT])
def test_a_drawn_profile_walk_follows_its_first_key_set_to_profile(side):
    """A walk drawn in profile stroke by stroke, as the sketch names the strokes (contact,
    passing, contact, passing; knees bent little, so the bends alone do not read profile):
    once the user sets the first key to profile, every key faces that way. Before, its
    limbs' order on screen, their reach forward and back, turned the later keys' back."""
    from benchmarks.drawn_poses import FRONT as FRONT_POSES
    from benchmarks.drawn_poses import PROFILE_RIGHT, SEQUENCES, mirrored
    from benchmarks.facing_drawn import GAP, drawn
    from stickanimator.core.animation import Evaluator

    keys = {}
    for i, name in enumerate(SEQUENCES["walk cycle"]):
        strokes = PROFILE_RIGHT[name] if side > 0 else mirrored(PROFILE_RIGHT[name])
        keys[i * GAP] = drawn(strokes, keys, i * GAP)
    keys[0] = keys[0].replace(facing=side)
    ev = Evaluator(keys, GAP * len(keys))
    assert ev.key_facing.tolist() == [side] * 4
    assert np.abs(ev.facing).min() > 45.0  # no frame turns to face the viewer or away
    # a key whose arms and legs are both spread across the body the same way still says
    # the figure turned to the viewer
    jump = drawn(FRONT_POSES["star jump"])
    parts = np.stack([keys[0].parts, jump.parts, keys[30].parts])
    own = np.array([side, np.nan, np.nan])
    assert key_facings(parts, None, own)[1] == FRONT


def _drawn_sequence(names: list[str], side: float) -> dict:
    """The tuning drawings' keys (`benchmarks/drawn_poses_tuning.py`) named as the sketch
    names strokes, facing the screen's right (`side` > 0) or its left."""
    from benchmarks.drawn_poses import mirrored
    from benchmarks.drawn_poses_tuning import FRONT as FRONT_POSES
    from benchmarks.drawn_poses_tuning import PROFILE_RIGHT
    from benchmarks.facing_drawn import GAP, drawn

    keys: dict = {}
    for i, name in enumerate(names):
        strokes = PROFILE_RIGHT.get(name) or FRONT_POSES[name]
        keys[i * GAP] = drawn(strokes if side > 0 else mirrored(strokes), keys, i * GAP)
    return keys


@pytest.mark.parametrize("side", [RIGHT, -RIGHT])
def test_a_gently_drawn_profile_walk_reads_profile_with_no_key_set(side):
    """A stroll drawn stroke by stroke with knees and elbows bent a little (0.2-0.5 of the
    bend that reads profile on its own): its arms and legs pass each other between the
    strides while every key bends the same way, so the walk reads as profile toward the way
    the knees point, never as facing the viewer or turned away."""
    from benchmarks.drawn_poses_tuning import SEQUENCES
    from stickanimator.core.animation import Evaluator

    keys = _drawn_sequence(SEQUENCES["stroll cycle"], side)
    parts = np.stack([keys[f].parts for f in sorted(keys)])
    assert (np.abs(facing.sideways_evidence(parts)) < facing.PROFILE_EVIDENCE).all()
    ev = Evaluator(keys, 15 * len(keys))
    assert ev.key_facing.tolist() == [side] * 4
    assert np.abs(facing.wrap_degrees(ev.facing - side)).max() < 1e-9
    # the strides' first two keys alone (no pass yet) say nothing sideways
    two = {f: keys[f] for f in (0, 15)}
    assert Evaluator(two, 30).key_facing.tolist() == [FRONT, FRONT]


def test_limbs_passing_read_profile_only_with_both_pairs_and_the_bends_one_way():
    """A stride is both pairs passing each other in keys that all bend the same way: the
    arms alone swapping sides (a punch, legs planted) or bends that cancel (a jumping jack,
    its limbs mirror images) do not turn the figure."""
    side = np.array([0.3, 0.5, 0.3])
    passing = np.array([[0.3, 0.3], [0.05, 0.05], [-0.3, -0.3]])
    assert facing._swinging(side, passing).all()
    assert not facing._swinging(side, passing * [1.0, 0.0]).any()  # the legs stay
    assert not facing._swinging(side * [1, -1, 1], passing).any()  # the bends disagree
    assert not facing._swinging(np.zeros(3), passing).any()  # mirror images
    assert not facing._swinging(side * 0.5, passing).any()  # too gentle on average
    # a turn from the viewer to the back, seen in profile on the way (true names swap sides)
    assert not facing._swinging(np.array([0.3, 1.2, 0.3]), passing).any()
    # a drawn jumping jack: the first keys face the viewer
    from benchmarks.drawn_poses_tuning import FRONT_SEQUENCES
    from stickanimator.core.animation import Evaluator

    keys = _drawn_sequence(FRONT_SEQUENCES["jumping jacks"][:3], RIGHT)
    assert Evaluator(keys, 45).key_facing.tolist() == [FRONT] * 3


def test_an_edit_that_makes_or_breaks_a_stride_updates_like_evaluating_everything():
    """Redrawing one key of a gently drawn walk so its limbs no longer pass turns every other
    key from profile to the viewer (and back): the evaluator re-lifts them all, as a fresh
    evaluation does."""
    from benchmarks.drawn_poses_tuning import SEQUENCES
    from stickanimator.core.animation import Evaluator

    keys = _drawn_sequence(SEQUENCES["stroll cycle"], RIGHT)
    ev = Evaluator(keys, 60)
    ev.stick3d  # noqa: B018  (fill the caches)
    facings = []
    for redrawn in (keys[0], keys[30]):  # the third key as the first (no pass), then back
        current = ev.keys
        current[30] = redrawn
        ev.set_keys(current, [30])
        fresh = Evaluator(current, 60)
        assert np.allclose(ev.stick3d, fresh.stick3d, atol=1e-6)
        assert np.array_equal(ev.key_facing, fresh.key_facing)
        facings.append(ev.key_facing.tolist())
    assert facings == [[FRONT] * 4, [RIGHT] * 4]


def test_a_limb_edit_that_changes_only_a_neighbours_depth_yaw_updates_like_a_fresh_one():
    """A key's yaw for the depth guesses reads its neighbours (`facing._depth_yaw`): an arm
    edit that turns its key from profile to three-quarter leaves the next key's yaw and turn
    as they were but makes it a lone profile key, lifted part way round; every part of that
    key changes, not only the edited limb (the edited key's own yaw changed, so the evaluator
    re-lifts the keys either side of it)."""
    from stickanimator.core.animation import Evaluator
    from stickanimator.core.pose import PART_INDEX, Pose

    front = base.front_key()
    drawn = [front] + [base.profile_walk_key(1, s) for s in (25, -25, 25, -25, -25)]
    keys = {
        15 * i: Pose(head_center=(0.0, 120.0), head_radius=25.0, parts=p.copy())
        for i, p in enumerate(drawn)
    }
    count = 15 * 5 + 10
    ev = Evaluator(keys, count)
    ev.stick3d  # noqa: B018  (fill the caches)
    yaw, depth = ev.key_facing.copy(), ev._facings.depth_yaw(ev.key_arrays).copy()
    assert yaw[2] == depth[2] == RIGHT
    current = ev.keys
    arm = PART_INDEX["right_arm"]
    new = front[arm] - front[arm, 0] + current[15].parts[arm, 0]
    current[15] = current[15].with_part("right_arm", new)
    ev.set_keys(current, [15])
    after = ev._facings.depth_yaw(ev.key_arrays)
    assert ev.key_facing[2] == RIGHT and after[2] != RIGHT  # only its depth yaw moved
    assert np.allclose(ev.stick3d, Evaluator(current, count).stick3d, atol=1e-6)
