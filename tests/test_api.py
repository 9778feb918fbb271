"""The scripting API of README.md, as a script would use it."""

import numpy as np
import pytest

from stickanimator.api import Animation

from .core.figures import PELVIS, line


def strokes(hand_y):
    shoulder = (0, 71.25)
    return [
        line((0, 100), PELVIS),
        line(shoulder, (70, hand_y)),
        line(shoulder, (-70, 20)),
        line(PELVIS, (25, -100)),
        line(PELVIS, (-25, -100)),
    ]


def test_draw_evaluate_save_and_reload(tmp_path):
    anim = Animation.new(fps=24, duration_frames=60)
    for frame, hand_y in ((0, 20), (30, 140), (59, 20)):
        results = anim.draw(frame, strokes(hand_y))
        assert [r.part for r in results] == [
            "torso",
            "left_arm",
            "right_arm",
            "left_leg",
            "right_leg",
        ]
    f2d = anim.frames2d()
    assert f2d.parts.shape == (60, 5, 5, 2)
    assert anim.stick3d().shape == (60, 5, 5, 3)
    # the in-between at frame 15 lies between the keys' hands
    assert 20 < f2d.parts[15, 1, 4, 1] < 140
    path = anim.save(tmp_path / "wave.stick")
    again = Animation.load(path)
    assert again.settings.fps == 24
    assert np.allclose(again.stick3d(), anim.stick3d())


def test_editing_a_key_updates_the_frames():
    anim = Animation.new(duration_frames=30)
    anim.draw(0, strokes(20))
    anim.draw(29, strokes(140))
    before = anim.frames2d().parts[15].copy()
    pose = anim.key(29)
    anim.set_key(29, pose.with_point("left_arm", 4, (80, 160)))
    assert not np.allclose(anim.frames2d().parts[15], before)
    anim.delete_key(29)
    assert np.allclose(anim.frames2d().parts[15], anim.key(0).parts)


def test_refusals_come_back_as_results_not_exceptions():
    anim = Animation.new()
    results = anim.draw(0, [line((300, 300), (400, 400))])
    assert not results[0].accepted and anim.key(0) is None
    with pytest.raises(ValueError, match="outside"):
        anim.set_key(500, anim.pose_at(0))


def test_settings_changes_keep_the_file_readable_and_the_timing(tmp_path):
    anim = Animation.new(duration_frames=60)
    anim.draw(0, strokes(20))
    anim.draw(30, strokes(140))
    anim.draw(59, strokes(20))
    anim.set_settings(fps=60)  # timing kept: keys and duration rescaled as in the app
    assert sorted(anim.project.keys) == [0, 60, 118] and anim.settings.duration_frames == 120
    anim.set_settings(duration_frames=100)  # a shorter animation drops the key past its end
    assert sorted(anim.project.keys) == [0, 60]
    again = Animation.load(anim.save(tmp_path / "short.stick"))
    assert sorted(again.project.keys) == [0, 60]


def test_save_as_elsewhere_keeps_pointing_at_the_same_avatar(tmp_path):
    from stickanimator.core.project import AvatarRef

    (tmp_path / "proj").mkdir()
    avatar = tmp_path / "proj" / "hero.glb"
    avatar.write_bytes(b"not read here")
    anim = Animation.new()
    anim.draw(0, strokes(20))
    anim.project.avatar = AvatarRef("hero.glb", {})
    anim.save(tmp_path / "proj" / "wavé.stick")
    moved = Animation.load(tmp_path / "proj" / "wavé.stick")
    (tmp_path / "other").mkdir()
    moved.save(tmp_path / "other" / "copy.stick")
    from stickanimator.io.stickfile import read_project, resolve_avatar_path

    copy = tmp_path / "other" / "copy.stick"
    assert resolve_avatar_path(read_project(copy).avatar, copy).resolve() == avatar.resolve()
