"""A small stand-in for document.ProjectDocument, used only while the real one is absent.

It follows the documented interface (one undo command per edit, one `changed` signal) with
snapshot commands and a synthetic three-bone avatar, so the widgets can be tested on their own.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoCommand, QUndoStack
from scipy.spatial.transform import Rotation

from stickanimator.core.animation import Evaluator
from stickanimator.core.pose import Pose
from stickanimator.core.project import Project
from stickanimator.core.skeleton import Avatar, Skeleton, SkinnedMesh
from stickanimator.core.strokes import StrokeBuilder
from stickanimator.io.stickfile import read_project, write_project


@dataclass(frozen=True)
class Change:
    keys: frozenset | None = None
    settings: bool = False
    avatar: bool = False
    file: bool = False


def bar_avatar() -> Avatar:
    """Three stacked boxes on a three-joint chain, 1.8 units tall."""
    skeleton = Skeleton(
        ["root", "spine", "head"],
        [-1, 0, 1],
        [[0, 0, 0], [0, 0.6, 0], [0, 0.6, 0]],
        [[0, 0, 0, 1]] * 3,
        [[1, 1, 1]] * 3,
    )
    corners = np.array([[x, y, z] for x in (-0.2, 0.2) for y in (0, 0.6) for z in (-0.15, 0.15)])
    faces = np.array(
        [
            [0, 1, 3],
            [0, 3, 2],
            [4, 6, 7],
            [4, 7, 5],
            [0, 4, 5],
            [0, 5, 1],
            [2, 3, 7],
            [2, 7, 6],
            [0, 2, 6],
            [0, 6, 4],
            [1, 5, 7],
            [1, 7, 3],
        ]
    )
    positions, joints, indices = [], [], []
    for j in range(3):
        indices.append(faces + 8 * j)
        positions.append(corners + [0, 0.6 * j, 0])
        joints.append(np.full((8, 1), j))
    positions = np.vstack(positions)
    normals = positions - positions.mean(axis=0)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    inverse_bind = np.linalg.inv(skeleton.rest_world_matrices())
    mesh = SkinnedMesh(
        positions,
        normals,
        np.vstack(indices),
        np.vstack(joints),
        np.ones((24, 1)),
        inverse_bind,
        base_color=[0.8, 0.55, 0.4, 1],
    )
    return Avatar("bars", "default", skeleton, [mesh])


class _Snapshot(QUndoCommand):
    def __init__(self, doc, text, before, after, change):
        super().__init__(text)
        self.doc, self.before, self.after, self.change = doc, before, after, change

    def redo(self):
        self.doc._apply(self.after, self.change)

    def undo(self):
        self.doc._apply(self.before, self.change)


class FakeDocument(QObject):
    changed = Signal(object)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.undo_stack = QUndoStack(self)
        self.project = Project()
        self.file_path = None
        self.avatar = bar_avatar()
        self.avatar_mapping = {"torso": (0, 1), "head": (2,)}
        self._eval = Evaluator({}, self.project.settings.duration_frames)
        self.undo_stack.cleanChanged.connect(lambda _c: self.changed.emit(Change(file=True)))

    # queries
    settings = property(lambda self: self.project.settings)
    frame_count = property(lambda self: self.project.settings.duration_frames)
    is_dirty = property(lambda self: not self.undo_stack.isClean())

    @property
    def display_name(self):
        return Path(self.file_path).stem if self.file_path else "Untitled"

    def key_frames(self):
        return sorted(self.project.keys)

    def is_key(self, f):
        return f in self.project.keys

    def key(self, f):
        return self.project.keys[f]

    def pose_at(self, f):
        return (
            self.project.keys[f]
            if f in self.project.keys
            else (self._eval.pose_at(f) if self.project.keys else Pose())
        )

    def stick3d_at(self, f):
        return self._eval.stick3d_at(f)

    def avatar_motion_at(self, f):  # the matrices themselves: AvatarView accepts both
        world = self.avatar.skeleton.rest_world_matrices().copy()
        local = np.eye(4)
        local[:3, :3] = Rotation.from_euler("z", 0.5 * np.sin(f / 10)).as_matrix()
        world[1] = world[0] @ np.array(self.avatar.skeleton.rest_local_matrices()[1]) @ local
        world[2] = world[1] @ self.avatar.skeleton.rest_local_matrices()[2]
        return world

    # edits
    def _apply(self, keys, change):
        self.project.keys = dict(keys)
        self._eval.set_keys(self.project.keys)
        self.changed.emit(change)

    def _push(self, text, keys, frames):
        self.undo_stack.push(
            _Snapshot(self, text, dict(self.project.keys), keys, Change(keys=frozenset(frames)))
        )

    def _edit_pose(self, text, frame, fn):
        keys = dict(self.project.keys)
        keys[frame] = fn(self.pose_at(frame))
        self._push(text, keys, [frame])

    def add_stroke(self, frame, points):
        result = StrokeBuilder(self.pose_at(frame)).add(points)
        if result.accepted:
            self._edit_pose(f"Draw {result.part}", frame, lambda _p: result.pose)
        return result

    def move_point(self, frame, part, index, xy):
        self._edit_pose("Move point", frame, lambda p: p.with_point(part, index, xy))

    def set_eyes(self, frame, eyes):
        self._edit_pose("Turn head", frame, lambda p: p.with_eyes(eyes))

    def erase_part(self, frame, part):
        self._edit_pose(f"Erase {part}", frame, lambda p: p.without_part(part))

    def clear_pose(self, frame):
        self._edit_pose("Clear pose", frame, lambda p: p.cleared())

    def set_depth(self, frame, part, segment, flag):
        self._edit_pose("Set depth", frame, lambda p: p.with_depth(part, segment, flag))

    def swap_sides(self, frame, pair):
        self._edit_pose("Swap", frame, lambda p: p.swapped(pair))

    def add_key(self, frame):
        self._edit_pose("Add key", frame, lambda p: p)

    def delete_keys(self, frames):
        keys = {f: p for f, p in self.project.keys.items() if f not in set(frames)}
        self._push("Delete keys", keys, frames)

    def move_key(self, src, dst):
        self.move_keys([src], dst - src)

    def move_keys(self, frames, delta):
        keys = {f: p for f, p in self.project.keys.items() if f not in set(frames)}
        keys.update({f + delta: self.project.keys[f] for f in frames})
        self._push("Move keys", keys, [*frames, *(f + delta for f in frames)])

    def duplicate_key(self, src, dst):
        keys = dict(self.project.keys)
        keys[dst] = keys[src]
        self._push("Duplicate key", keys, [dst])

    def paste_keys(self, poses):
        keys = dict(self.project.keys)
        keys.update(poses)
        self._push("Paste keys", keys, list(poses))

    def set_avatar(self, path):
        from stickanimator.io.avatar import load_avatar

        load_avatar(path)
        raise AssertionError("the fake document only has its bar avatar")

    # files
    def new(self):
        self.project = Project()
        self.file_path = None
        self.undo_stack.clear()
        self._apply({}, None)

    def open(self, path):
        project = read_project(path)
        self.project, self.file_path = project, Path(path)
        self.undo_stack.clear()
        self._eval = Evaluator(project.keys, self.frame_count)
        self.changed.emit(None)

    def save(self, path=None):
        path = Path(path or self.file_path)
        write_project(self.project, path)
        self.file_path = path
        self.undo_stack.setClean()
        self.changed.emit(Change(file=True))
