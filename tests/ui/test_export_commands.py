"""`stickanimator export` by suffix, `render --frames`, `import-bvh`, and File ▸ Export's
new formats with progress and cancel."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image
from PySide6.QtCore import Qt

from stickanimator.api import Animation
from stickanimator.cli import main
from stickanimator.io.bvh import read_bvh
from stickanimator.resources import resource_path
from stickanimator.ui.exports import EXPORTS
from tests.conftest import asset
from tests.ui.test_render import assert_a_picture_of_the_avatar

WAVE = resource_path("examples", "wave.stick")  # 90 frames


@pytest.mark.parametrize("suffix", [".glb", ".gltf", ".bvh", ".gif", ".mp4", ".json"])
def test_export_picks_the_format_by_suffix(tmp_path, suffix):
    out = tmp_path / f"wave{suffix}"
    assert main(["export", str(WAVE), "-o", str(out), "--frames", "10:40"]) == 0
    head = out.read_bytes()[:16]
    magic = {".glb": b"glTF", ".gltf": b"{", ".bvh": b"HIERARCHY", ".gif": b"GIF89a"}
    if suffix in magic:
        assert head.startswith(magic[suffix])
    if suffix == ".mp4":
        assert head[4:8] == b"ftyp"
    if suffix == ".json":
        assert json.loads(out.read_text())["frame_count"] == 30
    if suffix == ".bvh":
        assert read_bvh(out).frame_count == 30


def test_png_sequence_is_numbered_by_frame(tmp_path):
    out = tmp_path / "wave.png"
    assert main(["export", str(WAVE), "-o", str(out), "--frames", "3:6", "--size", "64x48"]) == 0
    names = sorted(p.name for p in tmp_path.glob("wave_*.png"))
    assert names == ["wave_0003.png", "wave_0004.png", "wave_0005.png"]
    with Image.open(tmp_path / names[0]) as picture:
        assert picture.size == (64, 48)


def test_stick_skeleton_bvh(tmp_path):
    out = tmp_path / "stick.bvh"
    assert main(["export", str(WAVE), "-o", str(out), "--skeleton", "stick"]) == 0
    assert read_bvh(out).names[:2] == ["Hips", "Spine"]


@pytest.mark.assets
def test_one_file_per_avatar(tmp_path):
    out = tmp_path / "wave.glb"
    rig = asset("gltf", "rigged_figure.glb")
    vrm = asset("vrm", "cryptovoxels.vrm")
    args = ["export", str(WAVE), "-o", str(out), "--avatar", str(rig), "--avatar", str(vrm)]
    assert main(args) == 0
    assert sorted(p.name for p in tmp_path.glob("*.glb")) == [
        "wave_cryptovoxels.glb",
        "wave_rigged_figure.glb",
    ]


@pytest.mark.assets
def test_two_avatars_with_one_name_each_get_a_file(tmp_path):
    """--avatar a/hero.glb --avatar b/hero.vrm wrote both to wave_hero.glb: the second
    overwrote the first and one export was lost. They are now numbered."""
    for folder, source in (
        ("a", asset("gltf", "rigged_figure.glb")),
        ("b", asset("vrm", "cryptovoxels.vrm")),
    ):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / f"hero{source.suffix}").write_bytes(source.read_bytes())
    out = tmp_path / "wave.glb"
    args = ["export", str(WAVE), "-o", str(out), "--frames", "0:5"]
    args += [
        "--avatar",
        str(tmp_path / "a" / "hero.glb"),
        "--avatar",
        str(tmp_path / "b" / "hero.vrm"),
    ]
    assert main(args) == 0
    written = sorted(p.name for p in tmp_path.glob("*.glb"))
    assert written == ["wave_hero.glb", "wave_hero_2.glb"]
    from pygltflib import GLTF2

    nodes = [len(GLTF2().load(str(tmp_path / name)).nodes) for name in written]
    assert nodes[0] != nodes[1]  # the two rigs, not one written twice


@pytest.mark.assets
def test_a_batch_with_an_unusable_avatar_writes_nothing(tmp_path, capsys):
    """A non-humanoid --avatar after a good one: the good one's file used to be written and the
    batch to stop half way; every avatar is now checked before any file is written."""
    out = tmp_path / "wave.glb"
    args = ["export", str(WAVE), "-o", str(out), "--frames", "0:5"]
    args += ["--avatar", str(asset("gltf", "rigged_figure.glb"))]
    args += ["--avatar", str(asset("gltf", "Fox.glb"))]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "Fox.glb is not a humanoid" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_bad_export_requests_are_one_sentence(tmp_path, capsys):
    assert main(["export", str(WAVE), "-o", str(tmp_path / "x.avi")]) == 2
    assert "use one of .json, .glb" in capsys.readouterr().err
    assert main(["export", str(WAVE), "-o", str(tmp_path / "x.mp4"), "--size", "33x20"]) == 2
    assert "even sides" in capsys.readouterr().err
    missing = tmp_path / "none.glb"
    assert main(["export", str(WAVE), "-o", str(tmp_path / "x.glb"), "--avatar", str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "x.glb").exists()


def test_render_a_range_writes_one_png_per_frame(qapp, tmp_path):
    pattern = tmp_path / "out_%04d.png"
    assert (
        main(["render", str(WAVE), "--frames", "18:21", "-o", str(pattern), "--size", "160x120"])
        == 0
    )
    names = sorted(p.name for p in tmp_path.glob("out_*.png"))
    assert names == ["out_0018.png", "out_0019.png", "out_0020.png"]
    with Image.open(tmp_path / names[0]) as picture:
        assert_a_picture_of_the_avatar(np.asarray(picture.convert("RGB")).astype(int))


def test_avatar_and_side_by_side_gif(qapp, tmp_path):
    out = tmp_path / "both.gif"
    args = ["export", str(WAVE), "-o", str(out), "--frames", "0:5", "--view", "both"]
    assert main([*args, "--size", "160x120"]) == 0
    with Image.open(out) as gif:
        assert gif.size == (320, 120) and gif.n_frames == 5
        rgb = np.asarray(gif.convert("RGB")).astype(int)
    assert (rgb[:, :160].min(axis=2) < 100).sum() > 50  # the stick figure on the left
    right = rgb[:60, 160:]  # above the horizon: sky and the avatar's coloured clothes
    sky = right[2, 2]
    avatar = (np.ptp(right, axis=2) > 60) & (np.abs(right - sky).sum(axis=2) > 90)
    assert avatar.mean() > 0.03


@pytest.mark.assets
@pytest.mark.parametrize(
    "clip", ["cmu_02_01_walk.bvh", "cmu_10_01_soccer_kick_daz.bvh", "01_01.bvh"]
)
def test_import_bvh_makes_an_ordinary_project(tmp_path, capsys, clip):
    out = tmp_path / "walk.stick"
    path = asset("bvh", clip)
    assert main(["import-bvh", str(path), "-o", str(out), "--every", "10"]) == 0
    report = capsys.readouterr().out
    assert "re-lifted animation is" in report and "% of the figure's height" in report
    anim = Animation.load(out)
    motion = read_bvh(path)
    seconds = (motion.frame_count - 1) * motion.frame_time
    assert anim.settings.fps == 30
    assert anim.settings.duration_frames == int(seconds * 30 + 1e-6) + 1
    keys = sorted(anim.project.keys)
    assert keys[:3] == [0, 10, 20] and keys[-1] == anim.settings.duration_frames - 1
    # traced facing the viewer: the left arm and leg start on the screen's right
    first = anim.project.keys[0]
    assert (
        first.parts[1, 4, 0] > first.parts[2, 4, 0] or first.parts[3, 4, 0] > first.parts[4, 4, 0]
    )
    assert any(np.any(k.depth != 0) for k in anim.project.keys.values())
    # the project is editable as any other: a key can be deleted and the file saved again
    anim.delete_key(keys[1])
    anim.save(out)


def test_import_bvh_refuses_a_bad_clip(tmp_path, capsys):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n")
    assert main(["import-bvh", str(bad), "-o", str(tmp_path / "x.stick")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("stickanimator: bad.bvh") and "Traceback" not in err
    assert not (tmp_path / "x.stick").exists()


def test_import_bvh_calls_an_empty_clip_empty(tmp_path, capsys):
    """An empty .bvh was said to 'end in the middle of its hierarchy'."""
    empty = tmp_path / "empty.bvh"
    empty.write_text("\n")
    assert main(["import-bvh", str(empty), "-o", str(tmp_path / "x.stick")]) == 2
    assert capsys.readouterr().err.strip() == "stickanimator: empty.bvh is empty"
    assert not (tmp_path / "x.stick").exists()


# -- File ▸ Export -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "label",
    [
        "Animated GLB (Avatar)…",
        "BVH (Avatar Skeleton)…",
        "BVH (Stick Figure Skeleton)…",
        "GIF (Stick Figure)…",
        "MP4 Video (Side by Side)…",
    ],
)
def test_file_export_formats_with_progress_and_cancel(window, tmp_path, label):
    window.doc.open(WAVE)
    export = {e.label: e for e in EXPORTS}[label]
    assert label in [a.text() for a in window.export_menu.actions()]
    out = tmp_path / f"wave{export.suffix}"
    assert not window.files.run_export(export, out, cancel_at=0.5)
    assert not out.exists()
    assert window.files.run_export(export, out)
    assert out.stat().st_size > 1000


@pytest.mark.assets
def test_file_import_motion_opens_the_traced_project(window, tmp_path, monkeypatch):
    from PySide6.QtWidgets import QFileDialog

    from stickanimator.ui.exports import import_motion_dialog

    clip = asset("bvh", "cmu_02_01_walk.bvh")
    target = tmp_path / "walk.stick"
    monkeypatch.setattr(QFileDialog, "getOpenFileName", lambda *a, **k: (str(clip), ""))
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *a, **k: (str(target)[:-6], ""))
    import_motion_dialog(window)
    assert target.exists()
    assert window.doc.frame_count == Animation.load(target).settings.duration_frames
    assert len(window.doc.key_frames()) == len(Animation.load(target).project.keys) > 3
    assert "from the clip" in window.statusBar().currentMessage()


def test_file_import_motion_of_a_bad_clip_says_so_and_stops_tracing(
    window, answers, tmp_path, monkeypatch
):
    """A clip that cannot be read: one sentence, before anything is asked of its project (it
    asked where to save first), no project written, and the status bar no longer says it is
    tracing (it did, for 8 s, under the error)."""
    from PySide6.QtWidgets import QFileDialog

    from stickanimator.ui.exports import import_motion_dialog

    clip = tmp_path / "broken.bvh"
    clip.write_text("HIERARCHY\nROOT Hips\n{\n")
    target = tmp_path / "broken.stick"
    asked = []
    monkeypatch.setattr(QFileDialog, "getOpenFileName", lambda *a, **k: (str(clip), ""))
    monkeypatch.setattr(
        QFileDialog, "getSaveFileName", lambda *a, **k: asked.append(a) or (str(target), "")
    )
    import_motion_dialog(window)
    assert len(answers.errors) == 1 and "Could not import broken.bvh" in answers.errors[0]
    assert asked == []
    assert not target.exists()
    assert "Tracing" not in window.statusBar().currentMessage()


@pytest.mark.assets
def test_file_import_motion_that_cannot_be_saved_says_so_and_keeps_the_open_project(
    window, answers, tmp_path, monkeypatch
):
    from PySide6.QtWidgets import QFileDialog

    from stickanimator.ui.exports import import_motion_dialog

    window.doc.open(WAVE)
    keys = window.doc.key_frames()
    clip = asset("bvh", "cmu_02_01_walk.bvh")
    target = tmp_path / "gone" / "walk.stick"  # its folder was removed meanwhile
    monkeypatch.setattr(QFileDialog, "getOpenFileName", lambda *a, **k: (str(clip), ""))
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *a, **k: (str(target), ""))
    import_motion_dialog(window)
    assert len(answers.errors) == 1 and "Could not save walk.stick" in answers.errors[0]
    assert window.doc.key_frames() == keys and not target.exists()


def test_cancelled_png_sequence_leaves_no_pictures(window, tmp_path):
    window.doc.open(WAVE)
    export = {e.label: e for e in EXPORTS}["PNG Sequence (Stick Figure)…"]
    assert not window.files.run_export(export, tmp_path / "wave.png", cancel_at=0.5)
    assert list(tmp_path.glob("wave_*.png")) == []
    assert window.files.run_export(export, tmp_path / "wave.png")
    assert len(list(tmp_path.glob("wave_*.png"))) == window.doc.frame_count


def _menu_action(window, label):
    return next(a for a in window.export_menu.actions() if a.text() == label)


def _fill_export_options(qtbot, fill):
    """Once the Export options dialog opens (it is modal), let `fill` act on it as a user,
    then press its Export button."""
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication, QDialogButtonBox

    from stickanimator.ui.dialogs import ExportOptionsDialog

    def act():
        dialog = QApplication.activeModalWidget()
        if not isinstance(dialog, ExportOptionsDialog):
            QTimer.singleShot(20, act)
            return
        fill(dialog)
        button = dialog.findChild(QDialogButtonBox).button(QDialogButtonBox.StandardButton.Ok)
        qtbot.mouseClick(button, Qt.MouseButton.LeftButton)

    QTimer.singleShot(20, act)


def test_file_export_asks_the_size_and_the_range_and_remembers_the_size(
    qtbot, window, tmp_path, monkeypatch
):
    """File ▸ Export ▸ GIF: the user types a size and picks the playback range; the GIF has
    that size and those frames, and the next GIF export starts at that size."""
    from PySide6.QtWidgets import QFileDialog

    window.doc.open(WAVE)
    assert window.doc.set_playback(start=10, end=39)
    out = tmp_path / "wave.gif"
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *a, **k: (str(out), ""))

    def fill(dialog):
        for box, text in ((dialog.width_box, "200"), (dialog.height_box, "150")):
            box.selectAll()
            qtbot.keyClicks(box, text)
        qtbot.mouseClick(dialog.range, Qt.MouseButton.LeftButton)

    _fill_export_options(qtbot, fill)
    _menu_action(window, "GIF (Stick Figure)…").trigger()
    with Image.open(out) as gif:
        assert gif.size == (200, 150) and gif.n_frames == 30
    seen = {}

    def look(dialog):
        seen["size"] = (dialog.width_box.value(), dialog.height_box.value())
        seen["whole"] = dialog.whole.isChecked()

    _fill_export_options(qtbot, look)
    _menu_action(window, "GIF (Stick Figure)…").trigger()
    assert seen == {"size": (200, 150), "whole": True}
    with Image.open(out) as gif:
        assert gif.n_frames == window.doc.frame_count


def test_file_export_of_the_range_for_motion_formats(window, answers, tmp_path):
    from stickanimator.ui.exports import ExportOptions

    window.doc.open(WAVE)
    export = {e.label: e for e in EXPORTS}["BVH (Stick Figure Skeleton)…"]
    out = tmp_path / "wave.bvh"
    assert window.files.run_export(export, out, ExportOptions(frames=slice(5, 25)))
    assert read_bvh(out).frame_count == 20
    mp4 = {e.label: e for e in EXPORTS}["MP4 Video (Stick Figure)…"]
    assert not window.files.run_export(mp4, tmp_path / "odd.mp4", ExportOptions(size=(201, 150)))
    assert "even sides" in answers.errors[-1]  # shown to the user in plain words


def test_the_mp4_size_box_says_why_an_odd_side_becomes_even(qtbot):
    """MP4 needs even sides: 641 typed becomes 640 when the box is left, and the dialog
    says so in words (it changed without one); a GIF's dialog has no such note."""
    from PySide6.QtWidgets import QLabel

    from stickanimator.ui.dialogs import ExportOptionsDialog

    def notes(dialog):
        return [w.text() for w in dialog.findChildren(QLabel) if "even" in w.text()]

    mp4 = ExportOptionsDialog("MP4", 90, (0, 89), (640, 480), even=True)
    qtbot.addWidget(mp4)
    mp4.show()
    qtbot.waitExposed(mp4)
    mp4.width_box.selectAll()
    qtbot.keyClicks(mp4.width_box, "641")
    assert mp4.options().size == (640, 480)  # exported even, had Enter been pressed now
    mp4.width_box.editingFinished.emit()  # the box left
    assert mp4.width_box.value() == 640
    assert notes(mp4) and "rounded down" in notes(mp4)[0]
    gif = ExportOptionsDialog("GIF", 90, (0, 89), (641, 480))
    qtbot.addWidget(gif)
    assert notes(gif) == [] and gif.options().size == (641, 480)


def test_exported_stick_figure_has_the_editors_side_colours():
    """A GIF, MP4 or PNG of the stick figure paints the left limbs in the sketch's left colour
    (red) and the right ones in its right colour (green), not the other way about."""
    from stickanimator.io.video_export import StickPainter
    from stickanimator.ui.sketch_tools import LEFT_SIDE, RIGHT_SIDE

    line = np.linspace(0.0, 1.0, 5)[:, None]
    neck, pelvis = np.array([0.0, 100.0]), np.array([0.0, 0.0])
    parts = np.stack(
        [
            neck + line * (pelvis - neck),
            neck + line * np.array([100.0, -40.0]),  # left arm to the screen's right
            neck + line * np.array([-100.0, -40.0]),  # right arm to the screen's left
            pelvis + line * np.array([60.0, -100.0]),
            pelvis + line * np.array([-60.0, -100.0]),
        ]
    )[None]
    painter = StickPainter(parts, np.array([[0.0, 125.0]]), np.array([25.0]), np.zeros((1, 2)))
    picture = painter.draw(0)
    for k, side in ((1, LEFT_SIDE), (2, RIGHT_SIDE), (3, LEFT_SIDE), (4, RIGHT_SIDE)):
        x, y = painter._xy(parts[0, k, 3])
        assert picture.getpixel((round(x), round(y))) == side.getRgb()[:3], k
