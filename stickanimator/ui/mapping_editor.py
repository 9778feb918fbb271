"""The mapping editor: which joints of an avatar each stick part drives, picked by a person.

Detection (`core.mapping`) finds the torso, arms, legs and head of most rigs by name or by the
hierarchy's shape, and says how sure it is. Where it is unsure, where it found several
candidates, or where it refused the rig, a person chooses: the skeleton is a tree of joint
names (joints that deform no vertex in grey), each part's chain is picked by clicking its
first and last joint (the path between them is the chain; the detected alternatives are
offered best first), and the result is checked live: the same plausibility check detection
uses (`check_humanoid`), and a small 3D view of the avatar posed on the current frame's
drawing with the chains coloured by part. The dialog changes nothing itself: `overrides()`
is what the caller saves as the project's `avatar.mapping` (one undo step).
"""

from __future__ import annotations

import html
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtGui import QBrush, QColor
from PySide6.QtOpenGLWidgets import QOpenGLWidget
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSplitter,
    QTableWidget,
    QTableWidgetItem,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from ..core.anatomy import label, label_capitalised
from ..core.mapping import ROLES, Mapping, NotHumanoidError, check_humanoid
from .avatar_view import ROLE_COLOURS, AvatarRenderer, joint_world, role_of_joints, surface_format

if TYPE_CHECKING:
    from ..core.skeleton import Avatar, Skeleton

#: the roles in the order a person reads a body: the middle, then outwards
ROLE_ORDER: tuple[str, ...] = ("torso", "head", "left_arm", "right_arm", "left_leg", "right_leg")
#: what the first and last joint of each role's chain are, for the hint
ENDS = {
    "torso": ("the pelvis (hips)", "the neck or head"),
    "left_arm": ("the upper arm", "the hand"),
    "right_arm": ("the upper arm", "the hand"),
    "left_leg": ("the thigh", "the foot"),
    "right_leg": ("the thigh", "the foot"),
}
SIDES_BY_POSITION = (
    "Left and right are by position, whatever the bones are called: the avatar's left arm "
    "and leg are the ones toward +x when it faces you (on the screen's right in the 3D view), "
    "so the arm you draw on the left moves the arm you see on the left."
)
PASSES = "This mapping stands like a person: it can be used."


def joint_path(parents: np.ndarray, first: int, last: int) -> tuple[int, ...] | None:
    """The joints from `first` down to `last` (both included), or None when `last` does not
    hang below `first`."""
    path = [int(last)]
    while path[-1] != first:
        parent = int(parents[path[-1]])
        if parent < 0:
            return None
        path.append(parent)
    return tuple(reversed(path))


def chain_between(parents: np.ndarray, a: int, b: int) -> tuple[int, ...] | None:
    """The chain between two picked joints, whichever was picked first; None when neither
    hangs below the other (or they are the same joint)."""
    if a == b:
        return None
    return joint_path(parents, a, b) or joint_path(parents, b, a)


def mapping_of(chains: dict[str, tuple[int, ...]]) -> Mapping | None:
    """A Mapping of the picked chains, or None while a role has none."""
    if any(not chains.get(role) for role in ROLES):
        return None
    return _partial(chains)


def verdict(chains: dict[str, tuple[int, ...]], positions: np.ndarray) -> tuple[bool, str]:
    """(usable, the sentence that says so or why not) for the picked chains."""
    missing = [label(role) for role in ROLE_ORDER if not chains.get(role)]
    if missing:
        return False, f"Pick a chain for the {', '.join(missing)}."
    mapping = mapping_of(chains)
    assert mapping is not None
    try:
        check_humanoid(mapping, positions)
    except NotHumanoidError as exc:
        return False, f"Not usable yet: {exc.reason}."
    return True, PASSES


def chain_text(skeleton: Skeleton, chain: tuple[int, ...]) -> str:
    return " → ".join(skeleton.names[j] for j in chain) if chain else "(not picked)"


def chain_summary(skeleton: Skeleton, chain: tuple[int, ...]) -> str:
    """First → last joint and the count, for the table (the whole chain is its tooltip)."""
    if len(chain) <= 2:
        return chain_text(skeleton, chain)
    return f"{skeleton.names[chain[0]]} → {skeleton.names[chain[-1]]} ({len(chain)})"


class MappingPreview(QOpenGLWidget):
    """The avatar posed with the mapping being edited, its chains coloured by part (the
    viewport's own renderer and colours)."""

    def __init__(self, avatar: Avatar, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setFormat(surface_format())
        self.setMinimumSize(220, 260)
        self.renderer = AvatarRenderer()
        self.renderer.show_skeleton = True
        self.renderer.set_avatar(avatar, None)
        self.renderer.set_world(avatar.skeleton.rest_world_matrices())
        self.gl_error: str | None = None
        self._ready = False

    def show_mapping(self, mapping: Mapping | None, world: np.ndarray) -> None:
        avatar = self.renderer.avatar
        assert avatar is not None
        self.renderer.roles = role_of_joints(mapping, avatar.skeleton.n_joints)
        self.renderer.set_world(world)
        self.update()

    def initializeGL(self) -> None:  # noqa: N802
        try:
            self.renderer.initialize_gl()
            self._ready = True
        except Exception as exc:  # a broken driver: the editor still works without its view
            self.gl_error = f"The 3D preview cannot start OpenGL 3.3: {exc}"

    def paintGL(self) -> None:  # noqa: N802
        if not self._ready:
            return
        ratio = self.devicePixelRatio()
        width, height = round(self.width() * ratio), round(self.height() * ratio)
        self.renderer.paint(width, height, max(self.width(), 1) / max(self.height(), 1))


class MappingEditor(QDialog):
    """Pick each part's chain. `detected` is what detection found (None when it refused the
    rig, with `refusal` its reason), `current` the mapping in use (overrides applied).
    `stick3d` (5, 5, 3) and `eyes` (2,) are the current frame's figure, for the preview."""

    def __init__(
        self,
        avatar: Avatar,
        detected: Mapping | None,
        current: Mapping | None = None,
        *,
        stick3d: np.ndarray | None = None,
        eyes: np.ndarray | None = None,
        refusal: str | None = None,
        title: str = "",
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.setWindowTitle("Avatar Mapping")
        self.resize(1180, 660)
        self.avatar = avatar
        self.skeleton = avatar.skeleton
        self.detected = detected
        self.refusal = refusal
        self._positions = self.skeleton.rest_world_positions()
        self._stick3d = stick3d
        self._eyes = eyes
        start = current or detected
        self.chains: dict[str, tuple[int, ...]] = dict(start.chains()) if start else {}
        self.role: str = ROLE_ORDER[0]
        self._first: int | None = None

        self.intro = QLabel(self._intro_html(title or avatar.name or "the avatar"))
        self.intro.setWordWrap(True)
        self.tree = self._make_tree()
        self.tree.itemClicked.connect(self._on_joint_clicked)
        self.table = self._make_table()
        self.table.currentCellChanged.connect(self._on_role_row)
        self.candidates = QComboBox()
        self.candidates.setAccessibleName("Detected alternatives")
        self.candidates.activated.connect(self._on_candidate)
        self.hint = QLabel()
        self.why = QLabel()
        self.why.setWordWrap(True)
        self.hint.setWordWrap(True)
        self.check = QLabel()
        self.check.setWordWrap(True)
        self.sides = QLabel()
        self.sides.setWordWrap(True)
        self.preview = MappingPreview(avatar)
        self.reset_button = QPushButton("&Reset to Detected")
        self.reset_button.setEnabled(detected is not None)
        self.reset_button.clicked.connect(self.reset)
        self.buttons = QDialogButtonBox(
            QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
        )
        self.buttons.addButton(self.reset_button, QDialogButtonBox.ButtonRole.ResetRole)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        self.ok_button = self.buttons.button(QDialogButtonBox.StandardButton.Ok)
        self._lay_out()
        self.table.setCurrentCell(0, 0)
        self._refresh()

    # -- building ------------------------------------------------------------------------------
    def _intro_html(self, title: str) -> str:
        name = html.escape(str(title))
        count = self.skeleton.n_joints
        if self.refusal:
            return (
                f"<b>No mapping was found for {name}</b>: {html.escape(self.refusal)}. "
                "If it is a person all the same, pick each part's chain: choose a part on the "
                "right, then click its first and last joint in the tree."
            )
        how = {
            "vrm": "its VRM humanoid map",
            "names": "its bone names",
            "hierarchy": "the shape of its hierarchy",
        }.get(self.detected.method if self.detected else "", "the chains picked by hand")
        return (
            f"<b>{name}</b>: {count} joints, mapped by {how}. Each stick part drives the chain "
            "shown; to change one, choose the part, then click its first and last joint."
        )

    def _make_tree(self) -> QTreeWidget:
        tree = QTreeWidget()
        tree.setColumnCount(3)
        tree.setHeaderLabels(["Joint", "Deforms", "Part"])
        tree.setAccessibleName("Skeleton")
        deforming = (
            self.avatar.deforming_joints()
            if self.avatar.meshes
            else np.ones(self.skeleton.n_joints, bool)
        )
        self.items: list[QTreeWidgetItem] = []
        grey = QBrush(QColor(130, 130, 130))
        for j, name in enumerate(self.skeleton.names):
            parent = int(self.skeleton.parents[j])
            item = QTreeWidgetItem([name, "yes" if deforming[j] else "no", ""])
            item.setData(0, Qt.ItemDataRole.UserRole, j)
            if not deforming[j]:
                item.setForeground(0, grey)
                item.setForeground(1, grey)
                item.setToolTip(0, "Deforms no vertex (a helper, control or socket bone).")
            if parent < 0:
                tree.addTopLevelItem(item)
            else:
                self.items[parent].addChild(item)
            self.items.append(item)
        tree.setIndentation(12)  # real rigs nest 10-20 deep
        tree.expandAll()
        for column in range(3):
            tree.resizeColumnToContents(column)
        return tree

    def _make_table(self) -> QTableWidget:
        table = QTableWidget(len(ROLE_ORDER), 4)
        self.cells: list[list[QTableWidgetItem]] = []  # per role row: sure, chain, why
        table.setHorizontalHeaderLabels(["Stick part", "Sure", "Avatar joints", "Why"])
        table.verticalHeader().setVisible(False)
        table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        table.horizontalHeader().setStretchLastSection(True)
        table.setWordWrap(False)
        for row, role in enumerate(ROLE_ORDER):
            item = QTableWidgetItem(label_capitalised(role))
            r, g, b, _ = ROLE_COLOURS[role]
            item.setForeground(QBrush(QColor.fromRgbF(r, g, b)))
            table.setItem(row, 0, item)
            cells = [QTableWidgetItem("") for _ in range(3)]
            for col, cell in enumerate(cells, start=1):
                table.setItem(row, col, cell)
            self.cells.append(cells)
        return table

    def _lay_out(self) -> None:
        right = QWidget()
        column = QVBoxLayout(right)
        column.setContentsMargins(0, 0, 0, 0)
        column.addWidget(self.table, 2)
        alternatives = QHBoxLayout()
        alternatives.addWidget(QLabel("Detected alternatives:"))
        alternatives.addWidget(self.candidates, 1)
        column.addLayout(alternatives)
        column.addWidget(self.why)
        column.addWidget(self.hint)
        column.addWidget(self.check)
        column.addWidget(self.sides)
        splitter = QSplitter(Qt.Orientation.Horizontal)
        splitter.addWidget(self.tree)
        splitter.addWidget(right)
        splitter.addWidget(self.preview)
        splitter.setSizes([360, 440, 240])
        layout = QVBoxLayout(self)
        layout.addWidget(self.intro)
        layout.addWidget(splitter, 1)
        layout.addWidget(self.buttons)

    # -- picking -------------------------------------------------------------------------------
    def select_role(self, role: str) -> None:
        self.table.setCurrentCell(ROLE_ORDER.index(role), 0)

    def _on_role_row(self, row: int, *_args: int) -> None:
        if 0 <= row < len(ROLE_ORDER):
            self.role = ROLE_ORDER[row]
            self._first = None
            self._fill_candidates()
            self._show_hint()
            self._show_why()
            chain = self.chains.get(self.role)
            if chain:
                self.tree.scrollToItem(self.items[chain[0]])

    def _show_why(self) -> None:
        """How sure detection is of the chosen part's chain, and why (or that it is yours)."""
        detected = self.detected.chains().get(self.role) if self.detected else None
        sure, why = self._confidence(self.role, self.chains.get(self.role, ()), detected)
        if not why:
            self.why.setText("")
        elif sure == "yours":
            self.why.setText(f"{label_capitalised(self.role)}: picked by you.")
        else:
            self.why.setText(f"{label_capitalised(self.role)}, {sure} sure: {why}.")

    def _on_joint_clicked(self, item: QTreeWidgetItem, _column: int = 0) -> None:
        self.pick(int(item.data(0, Qt.ItemDataRole.UserRole)))

    def pick(self, joint: int) -> None:
        """A click on `joint` in the tree: the head takes it; a limb or the torso takes it as
        its chain's first joint, then as its last (the path between is the chain)."""
        name = self.skeleton.names[joint]
        if self.role == "head":
            self._set_chain("head", (joint,))
            self.hint.setText(f"The head follows {name}.")
            return
        if self._first is None:
            self._first = joint
            self.hint.setText(
                f"{label_capitalised(self.role)} starts at {name}; now click its last joint "
                f"({ENDS[self.role][1]})."
            )
            return
        first, self._first = self._first, None
        chain = chain_between(self.skeleton.parents, first, joint)
        if chain is None:
            self.hint.setText(
                f"{name} and {self.skeleton.names[first]} are not one above the other in the "
                f"skeleton; click {ENDS[self.role][0]} again, then {ENDS[self.role][1]}."
            )
            return
        self._set_chain(self.role, chain)
        self.hint.setText(
            f"{label_capitalised(self.role)}: {chain_text(self.skeleton, chain)} "
            f"({len(chain)} joints)."
        )

    def _fill_candidates(self) -> None:
        self.candidates.clear()
        options: list[tuple[int, ...]] = []
        if self.detected is not None:
            options.append(self.detected.chains()[self.role])
            options += [tuple(c) for c in self.detected.candidates.get(self.role, [])]
        seen: set[tuple[int, ...]] = set()
        for chain in options:
            if chain and chain not in seen:
                seen.add(chain)
                self.candidates.addItem(chain_text(self.skeleton, chain), list(chain))
        self.candidates.setEnabled(self.candidates.count() > 0)

    def _on_candidate(self, index: int) -> None:
        chain = self.candidates.itemData(index)
        if chain:
            self._set_chain(self.role, tuple(int(j) for j in chain))

    def _set_chain(self, role: str, chain: tuple[int, ...]) -> None:
        self.chains[role] = chain
        self._refresh()

    def _show_hint(self) -> None:
        if self.role == "head":
            self.hint.setText("Click the joint the head follows.")
        else:
            first, last = ENDS[self.role]
            self.hint.setText(
                f"Click the first joint of the {label(self.role)} ({first}), then its last "
                f"({last})."
            )

    def reset(self) -> None:
        """Every part back to what detection found."""
        if self.detected is not None:
            self.chains = dict(self.detected.chains())
            self._first = None
            self._refresh()
            self.hint.setText("Every part is back to the detected chain.")

    # -- the live check ------------------------------------------------------------------------
    def _refresh(self) -> None:
        usable, sentence = verdict(self.chains, self._positions)
        self.usable = usable
        self.check.setText(sentence)
        self.ok_button.setEnabled(usable)
        detected = self.detected.chains() if self.detected else {}
        by_position = any(
            bool(detected.get(role)) and detected.get(role) == self.chains.get(role)
            for role in ("left_arm", "right_arm", "left_leg", "right_leg")
        )
        self.sides.setText(SIDES_BY_POSITION if by_position else "")
        self.sides.setVisible(by_position)
        for row, role in enumerate(ROLE_ORDER):
            chain = self.chains.get(role, ())
            sure_cell, joints, why_cell = self.cells[row]
            joints.setText(chain_summary(self.skeleton, chain))
            joints.setToolTip(chain_text(self.skeleton, chain))
            sure, why = self._confidence(role, chain, detected.get(role))
            sure_cell.setText(sure)
            why_cell.setText(why)
            why_cell.setToolTip(why)
        for column in range(3):
            self.table.resizeColumnToContents(column)
        self._colour_tree()
        self._show_why()
        mapping = mapping_of(self.chains) if usable else None
        # the chains picked so far coloured; posed on the drawing once the mapping is usable
        self.preview.show_mapping(mapping or _partial(self.chains), self._posed(mapping))

    def _confidence(
        self, role: str, chain: tuple[int, ...], detected: tuple[int, ...] | None
    ) -> tuple[str, str]:
        if not chain:
            return "", ""
        if self.detected is not None and chain == detected:
            sure = self.detected.confidence.get(role)
            why = self.detected.reasons.get(role, self.detected.method)
            return (f"{round(100 * sure)} %" if sure is not None else ""), why
        return "yours", "picked by you"

    def _colour_tree(self) -> None:
        roles = role_of_joints(mapping_of(self.chains) or _partial(self.chains), len(self.items))
        for item, role in zip(self.items, roles, strict=True):
            if role is None:
                item.setBackground(0, QBrush())
                item.setText(2, "")
                continue
            r, g, b, _ = ROLE_COLOURS[role]
            item.setBackground(0, QBrush(QColor.fromRgbF(r, g, b, 0.3)))
            item.setText(2, label(role))

    def _posed(self, mapping: Mapping | None) -> np.ndarray:
        """The avatar's joint matrices posed on the current frame's figure with `mapping`,
        else (no usable mapping, no figure) its rest pose."""
        if mapping is None or self._stick3d is None:
            return self.skeleton.rest_world_matrices()
        from ..core.retarget import Retargeter

        motion = Retargeter(self.avatar, mapping).solve(
            self._stick3d, None if self._eyes is None else self._eyes[None], root_motion=False
        )
        return joint_world(motion)

    # -- the answer ----------------------------------------------------------------------------
    def mapping(self) -> Mapping | None:
        return mapping_of(self.chains) if self.usable else None

    def overrides(self) -> dict[str, list[str] | None]:
        """{role: joint names} for each part that differs from detection, None for each part
        that is as detected (its override goes): the argument of `ProjectDocument.set_mapping`."""
        detected = self.detected.chains() if self.detected else {}
        return {
            role: None
            if detected.get(role) == self.chains.get(role)
            else [self.skeleton.names[j] for j in self.chains.get(role, ())]
            for role in ROLES
        }


def _partial(chains: dict[str, tuple[int, ...]]) -> Mapping:
    """The chains picked so far as a Mapping (missing roles empty), for colouring."""

    def chain(role: str) -> tuple[int, ...]:
        return tuple(int(j) for j in chains.get(role, ()))

    return Mapping(
        torso=chain("torso"),
        left_arm=chain("left_arm"),
        right_arm=chain("right_arm"),
        left_leg=chain("left_leg"),
        right_leg=chain("right_leg"),
        head=chain("head"),
        method="override",
    )
