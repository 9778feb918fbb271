"""The mapping editor as a person uses it: choose a part, click its first and last joint in
the skeleton tree, see the live check, OK; the project keeps the chains (one undo step). A rig
detection refuses is offered to the editor instead of only being refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QDialog

from stickanimator.core.skeleton import Avatar
from stickanimator.ui.mapping_editor import PASSES, ROLE_ORDER, MappingEditor

from ..conftest import asset
from ..core.test_avatar_mapping import make_skeleton
from .conftest import draw_figure


def click_role(qtbot, editor: MappingEditor, role: str) -> None:
    item = editor.table.item(ROLE_ORDER.index(role), 0)
    rect = editor.table.visualItemRect(item)
    qtbot.mouseClick(editor.table.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert editor.role == role


def click_joint(qtbot, editor: MappingEditor, name: str) -> None:
    item = editor.items[editor.skeleton.names.index(name)]
    editor.tree.scrollToItem(item)
    rect = editor.tree.visualItemRect(item)
    qtbot.mouseClick(editor.tree.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())


def pick_chain(qtbot, editor: MappingEditor, role: str, first: str, last: str) -> None:
    click_role(qtbot, editor, role)
    click_joint(qtbot, editor, first)
    click_joint(qtbot, editor, last)


def show(qtbot, editor: MappingEditor) -> None:
    editor.show()
    qtbot.waitExposed(editor)


def press_ok(qtbot, editor: MappingEditor) -> bool:
    qtbot.mouseClick(editor.ok_button, Qt.MouseButton.LeftButton)
    return editor.result() == QDialog.DialogCode.Accepted


@pytest.mark.assets
def test_pick_a_chain_ok_saves_it_and_undo_gives_the_same_file(qtbot, window, answers, tmp_path):
    figure = asset("gltf", "rigged_figure.glb")
    draw_figure(qtbot, window)
    assert window.avatar_control.import_avatar(figure), answers.errors
    before, after = tmp_path / "before.stick", tmp_path / "after.stick"
    window.doc.save(before)
    seen: dict[str, object] = {}

    def work(editor: MappingEditor) -> bool:
        show(qtbot, editor)
        seen["sides"] = editor.sides.text()
        seen["sure"] = editor.cells[ROLE_ORDER.index("left_arm")][0].text()
        # the arms picked the wrong way round: the live check says so and OK is off
        pick_chain(qtbot, editor, "left_arm", "arm_joint_R_1", "arm_joint_R_3")
        pick_chain(qtbot, editor, "right_arm", "arm_joint_L_3", "arm_joint_L_1")  # any order
        seen["swapped"] = editor.check.text()
        seen["ok_when_swapped"] = editor.ok_button.isEnabled()
        # the right way: the left arm from its elbow, the right arm as detected
        pick_chain(qtbot, editor, "left_arm", "arm_joint_L_2", "arm_joint_L_3")
        pick_chain(qtbot, editor, "right_arm", "arm_joint_R_1", "arm_joint_R_3")
        seen["fixed"] = editor.check.text()
        seen["why"] = editor.why.text()
        seen["yours"] = editor.cells[ROLE_ORDER.index("left_arm")][0].text()
        click_role(qtbot, editor, "left_arm")
        seen["why_yours"] = editor.why.text()
        click_role(qtbot, editor, "right_arm")
        return press_ok(qtbot, editor)

    answers.edit_mapping = work
    window.avatar_control.edit_mapping()
    assert "by position" in str(seen["sides"])
    assert str(seen["sure"]).endswith("%")
    assert "arms are not on either side" in str(seen["swapped"])
    assert seen["ok_when_swapped"] is False
    assert seen["fixed"] == PASSES and seen["yours"] == "yours"
    assert seen["why_yours"] == "Left arm: picked by you."
    assert str(seen["why"]).startswith("Right arm, ") and "% sure: " in str(seen["why"])
    assert window.doc.avatar_ref.mapping == {"left_arm": ["arm_joint_L_2", "arm_joint_L_3"]}
    assert window.doc.avatar_session.mapping.left_arm == tuple(
        window.doc.avatar_session.avatar.skeleton.names.index(n)
        for n in ("arm_joint_L_2", "arm_joint_L_3")
    )
    window.doc.save(after)
    assert '"arm_joint_L_2"' in after.read_text()
    window.named_actions["undo"].trigger()
    assert window.doc.avatar_ref.mapping == {}
    window.doc.save(tmp_path / "undone.stick")
    assert (tmp_path / "undone.stick").read_bytes() == before.read_bytes()
    window.named_actions["redo"].trigger()
    window.doc.save(tmp_path / "redone.stick")
    assert (tmp_path / "redone.stick").read_bytes() == after.read_bytes()

    # Reset gives the part back to detection: its override goes, in one more undo step
    answers.edit_mapping = lambda editor: (
        show(qtbot, editor),
        qtbot.mouseClick(editor.reset_button, Qt.MouseButton.LeftButton),
        press_ok(qtbot, editor),
    )[-1]
    window.avatar_control.edit_mapping()
    assert window.doc.avatar_ref.mapping == {}
    window.named_actions["undo"].trigger()
    assert window.doc.avatar_ref.mapping == {"left_arm": ["arm_joint_L_2", "arm_joint_L_3"]}


def _tailed_avatar(path) -> Avatar:
    """A person with a long tail straight back: detection refuses it as a quadruped (longer
    front to back than tall), but its body chains stand like a person."""
    tail = {
        "Tail1": ("Hips", (0, 0.9, -1.0)),
        "Tail2": ("Tail1", (0, 0.8, -2.0)),
        "Tail3": ("Tail2", (0, 0.7, -3.0)),
    }
    names = {"Hips": "pelvis", "Head": "head", "Neck": "neck", "Chest": "chest"}
    for s in "LR":
        names.update({f"Upper{s}": f"up_{s}", f"Hand{s}": f"hand_{s}"})
        names.update({f"UpLeg{s}": f"thigh_{s}", f"Foot{s}": f"foot_{s}"})
    return Avatar("tailed", str(path), make_skeleton(names, extra=tail))


def test_a_refused_rig_is_offered_to_the_editor_and_used_with_the_picked_chains(
    qtbot, window, answers, tmp_path, monkeypatch
):
    import stickanimator.io.avatar as avatar_io

    path = tmp_path / "tailed.glb"
    path.write_bytes(b"glTF")  # read by the stand-in reader below
    original = avatar_io.load_avatar
    monkeypatch.setattr(
        avatar_io,
        "load_avatar",
        lambda p: _tailed_avatar(path) if str(p) == str(path) else original(p),
    )
    draw_figure(qtbot, window)
    steps = window.doc.undo_stack.count()
    answers.edit_mapping = None  # the person cancels: refused as before, current avatar stays
    assert not window.avatar_control.import_avatar(path)
    assert "No mapping was found for tailed.glb" in answers.mapping_offers[0]
    assert "longer front to back" in answers.mapping_offers[0]
    assert answers.errors and "current avatar stays" in answers.errors[0]
    assert window.doc.avatar_ref is None
    assert window.doc.undo_stack.count() == steps

    seen: dict[str, object] = {}

    def work(editor: MappingEditor) -> bool:
        show(qtbot, editor)
        seen["empty"] = editor.ok_button.isEnabled()
        pick_chain(qtbot, editor, "torso", "pelvis", "head")
        click_role(qtbot, editor, "head")
        click_joint(qtbot, editor, "head")
        for s, side in (("L", "left"), ("R", "right")):
            pick_chain(qtbot, editor, f"{side}_arm", f"up_{s}", f"hand_{s}")
            pick_chain(qtbot, editor, f"{side}_leg", f"thigh_{s}", f"foot_{s}")
        seen["check"] = editor.check.text()
        editor.grab().save(str(tmp_path / "editor.png"))
        return press_ok(qtbot, editor)

    answers.edit_mapping = work
    assert window.avatar_control.import_avatar(path), answers.errors
    assert seen["empty"] is False and seen["check"] == PASSES
    ref = window.doc.avatar_ref
    assert ref is not None and ref.path == str(path.absolute())
    assert ref.mapping["left_arm"] == ["up_L", "x07", "hand_L"]
    assert window.doc.avatar_session.error is None
    assert window.doc.avatar_session.avatar.name == "tailed"
    window.named_actions["undo"].trigger()  # one step back to the avatar before
    assert window.doc.avatar_ref is None


@pytest.mark.assets
@pytest.mark.parametrize(
    ("rig", "why"), [("Fox.glb", "quadruped"), ("SimpleSkin.gltf", "it has only 3 joints")]
)
def test_non_humanoids_are_offered_to_the_editor_which_says_why(qtbot, window, answers, rig, why):
    avatar = window.doc.avatar_session.avatar
    answers.edit_mapping = None  # Cancel
    assert not window.avatar_control.import_avatar(asset("gltf", rig))
    assert len(answers.mapping_offers) == 1
    assert f"No mapping was found for {rig}" in answers.mapping_offers[0]
    assert why in answers.mapping_offers[0]
    assert answers.errors and "current avatar stays" in answers.errors[0]
    assert window.doc.avatar_session.avatar is avatar and window.doc.avatar_ref is None


def test_a_chain_must_hang_from_its_first_joint(qtbot, window):
    sk = make_skeleton({"UpperL": "up_L", "HandR": "hand_R"})
    editor = MappingEditor(Avatar("t", "t.glb", sk), None, parent=window)
    show(qtbot, editor)
    pick_chain(qtbot, editor, "left_arm", "up_L", "hand_R")
    assert "not one above the other" in editor.hint.text()
    assert editor.chains.get("left_arm") is None
    assert not editor.ok_button.isEnabled()
    editor.close()


def test_the_preview_poses_the_avatar_on_the_drawn_figure(qtbot, window):
    draw_figure(qtbot, window)
    session = window.doc.avatar_session
    editor = MappingEditor(
        session.avatar,
        session.mapping,
        stick3d=window.doc.stick3d_at(0),
        eyes=np.asarray(window.doc.pose_at(0).eyes, dtype=float),
        parent=window,
    )
    show(qtbot, editor)
    rest = session.avatar.skeleton.rest_world_positions()
    posed = editor.preview.renderer.joint_positions
    hand = session.mapping.left_arm[-1]
    assert np.linalg.norm(posed[hand] - rest[hand]) > 0.05  # the arm follows the drawing
    editor.close()


ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"


def _picture(qtbot, editor: MappingEditor, name: str) -> np.ndarray:
    """Save the editor's picture for a person to look at (docs/avatars.md shows them); the
    preview's pixels (H, W, 3) for the test."""
    from PySide6.QtGui import QImage

    show(qtbot, editor)
    qtbot.wait(100)
    ARTIFACTS.mkdir(exist_ok=True)
    assert editor.grab().save(str(ARTIFACTS / f"mapping_editor_{name}.png"))
    image = editor.preview.grabFramebuffer().convertToFormat(QImage.Format.Format_RGB888)
    rows = np.frombuffer(image.constBits(), np.uint8).reshape(image.height(), -1)
    return rows[:, : image.width() * 3].reshape(image.height(), image.width(), 3).astype(int)


def _covered(pixels: np.ndarray) -> float:
    background = np.median(pixels.reshape(-1, 3), axis=0)
    return float((np.abs(pixels - background).sum(axis=2) > 60).mean())


@pytest.mark.assets
@pytest.mark.parametrize(
    ("rig", "refused"),
    [("sketchfab_mixamo_male_basemesh.glb", False), ("Fox.glb", True)],
)
def test_screenshots_of_the_editor(qtbot, window, answers, rig, refused):
    draw_figure(qtbot, window)
    pictures: list[np.ndarray] = []

    def look(editor: MappingEditor) -> bool:
        if refused:  # a person tries the fox's spine and legs: the live check says why not
            show(qtbot, editor)
            pick_chain(qtbot, editor, "torso", "b_Hip_01", "b_Head_05")
            pick_chain(qtbot, editor, "left_leg", "b_LeftLeg01_015", "b_LeftFoot02_018")
            pick_chain(qtbot, editor, "right_leg", "b_RightLeg01_019", "b_RightFoot02_022")
            pick_chain(qtbot, editor, "left_arm", "b_LeftUpperArm_09", "b_LeftHand_011")
            pick_chain(qtbot, editor, "right_arm", "b_RightUpperArm_06", "b_RightHand_08")
            click_role(qtbot, editor, "head")
            click_joint(qtbot, editor, "b_Head_05")
            assert "spine is not upright" in editor.check.text()
        pictures.append(_picture(qtbot, editor, rig.split("_")[0].split(".")[0].lower()))
        pictures.append(np.array([editor.ok_button.isEnabled()]))
        return False

    answers.edit_mapping = look
    if refused:
        assert not window.avatar_control.import_avatar(asset("gltf", rig))
    else:
        window.show_mapping_dialog = window.avatar_control.edit_mapping  # the real one
        assert window.avatar_control.import_avatar(asset("gltf", rig)), answers.errors
    preview, ok = pictures
    print(f"{rig}: the avatar covers {_covered(preview):.3f} of the preview")
    assert _covered(preview) > 0.02  # the avatar stands in the preview
    assert bool(ok[0]) is not refused  # a detected rig can be kept as it is; the fox cannot
