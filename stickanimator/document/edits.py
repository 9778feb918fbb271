"""The edit API of poses and keys: each method checks the request, computes the new poses
and pushes one undo command, or answers with a refusal (`EditResult`) and changes nothing.
`ProjectDocument` inherits it; the checks read only the document's public state.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, cast

import numpy as np

from ..core.anatomy import DEPTH_FLAGS, N_SEGMENTS, PAIRS, PART_INDEX, PART_NAMES, label
from ..core.pose import Pose
from .change import UNCHANGED, EditResult, refused
from .commands import KEY_EDIT_TEXT, MergeId, key_edit_text
from .mixin import DocumentMixin

if TYPE_CHECKING:
    from .commands import CommandTarget


class KeyEdits(DocumentMixin):
    """Edits of one pose (draw, move a point, eyes, erase, clear, swap, depth) and of keys
    (add, delete, move, duplicate, paste). Frames outside the animation are refused."""

    # -- edits of a pose ------------------------------------------------------------------------
    def _check_frame(self, frame: int) -> str | None:
        if not 0 <= int(frame) < self.frame_count:
            return f"Frame {int(frame)} is outside the animation (0 to {self.frame_count - 1})."
        return None

    def _base_pose(self, frame: int) -> Pose:
        """The pose an edit at `frame` starts from: the key there, else the in-between
        (which becomes a key in the same command), else an empty figure."""
        key = self._keys.get(frame)
        if key is not None:
            return key
        if not self._keys:
            return Pose()
        return self.pose_at(frame)

    def add_stroke(self, frame: int, points):
        """Add a drawn stroke (N, 2), canvas units +y up, to the pose at `frame`. Returns the
        engine's `core.strokes.StrokeResult`; when accepted, one command was pushed."""
        from ..core.strokes import StrokeBuilder, StrokeResult, expected_pose

        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return StrokeResult(False, None, problem, self.pose_at(frame))
        # a stroke at a key with neighbours takes the name of the limb it continues there
        expected = expected_pose(self._keys, frame)
        result = StrokeBuilder(self._base_pose(frame), expected).add(points)
        if result.accepted and result.part is not None:
            self._edit(key_edit_text("draw", part=result.part), {frame: result.pose})
        return result

    def move_point(self, frame: int, part: str, index: int, xy) -> EditResult:
        """Move point `index` (0..4) of `part` to `xy` (2,), canvas units. Moving a limb's
        point 0 or the torso's shoulder/pelvis keeps the figure joined (Pose.with_point)."""
        frame = int(frame)
        problem = self._check_frame(frame) or _check_part(part)
        if problem:
            return refused(problem)
        if not 0 <= int(index) < 5:
            return refused(f"Point {index} does not exist; a part has points 0 to 4.")
        xy = np.asarray(xy, dtype=float).reshape(-1)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            return refused("The point must be two finite numbers.")
        base = self._base_pose(frame)
        if not base.has(part):
            return refused(f"The {label(part)} is not drawn on this frame.")
        pose = base.with_point(part, int(index), xy)
        return self._edit(key_edit_text("move_point", part=part), {frame: pose})

    def set_eyes(self, frame: int, eyes) -> EditResult:
        """Where the eyes look, (2,) in [-1, 1] (clamped). Consecutive calls on one frame merge."""
        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        eyes = np.asarray(eyes, dtype=float).reshape(-1)
        if eyes.shape != (2,) or not np.all(np.isfinite(eyes)):
            return refused("The eyes need two finite numbers.")
        pose = self._base_pose(frame).with_eyes(eyes)
        return self._edit(key_edit_text("eyes"), {frame: pose}, merge=MergeId.EYES)

    def erase_part(self, frame: int, part: str) -> EditResult:
        frame = int(frame)
        problem = self._check_frame(frame) or _check_part(part)
        if problem:
            return refused(problem)
        base = self._base_pose(frame)
        if not base.has(part):
            return refused(f"The {label(part)} is not drawn on this frame.")
        return self._edit(key_edit_text("erase", part=part), {frame: base.without_part(part)})

    def clear_pose(self, frame: int) -> EditResult:
        """Remove every part at `frame` (the key stays, empty, with its head)."""
        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        return self._edit(key_edit_text("clear"), {frame: self._base_pose(frame).cleared()})

    def swap_sides(self, frame: int, pair: str) -> EditResult:
        """Swap left and right of "arms" or "legs" at `frame`."""
        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        if pair not in PAIRS:
            return refused(
                f'"{pair}" is not a pair; use {" or ".join(map(repr, PAIRS))}.'.replace("'", '"')
            )
        pose = self._base_pose(frame).swapped(pair)
        return self._edit(key_edit_text("swap", pair=pair), {frame: pose})

    def set_depth(self, frame: int, part: str, segment: int, flag: int) -> EditResult:
        """Depth direction of one segment (0..3): 0 infer, +1 toward the viewer, -1 away."""
        frame = int(frame)
        problem = self._check_frame(frame) or _check_part(part)
        if problem:
            return refused(problem)
        if not 0 <= int(segment) < N_SEGMENTS:
            return refused(
                f"Segment {segment} does not exist; a part has segments 0 to {N_SEGMENTS - 1}."
            )
        if int(flag) not in DEPTH_FLAGS:
            return refused("The depth direction must be -1, 0 or 1.")
        base = self._base_pose(frame)
        if not base.has(part):
            return refused(f"The {label(part)} is not drawn on this frame.")
        pose = base.with_depth(part, int(segment), int(flag))
        return self._edit(key_edit_text("depth", part=part), {frame: pose})

    # -- facing, whole-pose edits, mirror and limb paste (issues 10 and 12) -------------------
    def set_facing(self, frame: int, yaw: float | None) -> EditResult:
        """The key's facing: a yaw in degrees (0 faces the viewer, 90 the screen's right, 180
        away) or None to guess it from the drawing. Turning a key between front-ish (|yaw| <=
        90) and back-ish, when its limbs are named the other way round by screen side
        (`core.facing.side_votes`), swaps both pairs in the same command, so the names agree
        with the facing."""
        from ..core.facing import side_votes

        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        if yaw is not None:
            try:
                yaw = float(yaw)
            except (TypeError, ValueError):
                return refused("The facing must be a number of degrees, or Auto.")
            if not np.isfinite(yaw):
                return refused("The facing must be a finite number of degrees, or Auto.")
        base = self._base_pose(frame)
        pose = base.with_facing(yaw)
        kind = "facing"
        if yaw is not None:
            back_now = abs(self.evaluator.facing_at(frame)) > 90.0
            back_after = abs(float(pose.facing or 0.0)) > 90.0
            votes = float(side_votes(base.parts[None])[0])
            named_back = votes < 0
            if back_now != back_after and votes != 0 and named_back != back_after:
                pose = pose.swapped("arms").swapped("legs")
                kind = "facing_swap"
        if pose == base and frame in self._keys:
            return EditResult(False, "The key already faces that way.", unchanged=True)
        return self._edit(key_edit_text(kind), {frame: pose})

    def set_pose(
        self, frame: int, pose: Pose, kind: str = "move_figure", part: str = ""
    ) -> EditResult:
        """The whole pose at `frame`, as a drag on the sketch left it (the root handle, the
        head, an FK, stretch or IK drag): one command, named by `kind` (a KEY_EDIT_TEXT entry)
        and `part`."""
        frame = int(frame)
        problem = self._check_frame(frame) or (_check_part(part) if part else None)
        if problem:
            return refused(problem)
        if not isinstance(pose, Pose):
            return refused("Only a pose can be set on a frame.")
        if kind not in KEY_EDIT_TEXT:
            return refused(f'"{kind}" is not a kind of edit.')
        if frame in self._keys and self._keys[frame] == pose:
            return UNCHANGED
        return self._edit(key_edit_text(kind, part=part), {frame: pose})

    def mirror_pose(self, frame: int) -> EditResult:
        """Left and right exchanged across the torso's line (`core.kinematics.mirrored`)."""
        from ..core.kinematics import mirrored

        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        base = self._base_pose(frame)
        if base.drawn_count == 0:
            return refused("There is no figure on this frame to mirror.")
        return self._edit(key_edit_text("mirror"), {frame: mirrored(base)})

    def paste_limb(
        self, frame: int, part: str, shape, depth=None, mirror: bool = False
    ) -> EditResult:
        """Put a copied limb's shape (5, 2) on `part`, hanging from its torso joint
        (`core.kinematics.with_limb_shape`; `mirror` reflects it across the torso first)."""
        from ..core.kinematics import with_limb_shape

        frame = int(frame)
        problem = self._check_frame(frame) or _check_part(part)
        if problem:
            return refused(problem)
        if part == "torso":
            return refused("Only an arm or a leg can be pasted.")
        try:
            pose = with_limb_shape(self._base_pose(frame), part, shape, depth, mirror)
        except ValueError as error:
            return refused(f"{str(error).capitalize()}.")
        return self._edit(key_edit_text("paste_limb", part=part), {frame: pose})

    # -- edits of keys -----------------------------------------------------------------------------
    def add_key(self, frame: int) -> EditResult:
        """Make the in-between at `frame` a key (an empty figure when there are no keys)."""
        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        if frame in self._keys:
            return refused(f"Frame {frame} is already a key.")
        return self._edit(key_edit_text("add_key"), {frame: self._base_pose(frame)})

    def delete_keys(self, frames: Iterable[int]) -> EditResult:
        frames = sorted({int(f) for f in frames} & self._keys.keys())
        if not frames:
            return refused("There is no key to delete there.")
        return self._edit(key_edit_text("delete_keys", count=len(frames)), dict.fromkeys(frames))

    def move_key(self, src: int, dst: int) -> EditResult:
        """Move one key; a key already on `dst` is replaced (undo brings it back)."""
        src, dst = int(src), int(dst)
        return self._move({src: dst})

    def move_keys(self, frames: Iterable[int], delta: int) -> EditResult:
        """Move keys by `delta` frames together; keys they land on are replaced."""
        frames = sorted({int(f) for f in frames})
        return self._move({f: f + int(delta) for f in frames})

    def _move(self, moves: dict[int, int]) -> EditResult:
        missing = [src for src in moves if src not in self._keys]
        if missing:
            return refused(f"Frame {missing[0]} is not a key.")
        if not moves or all(src == dst for src, dst in moves.items()):
            return UNCHANGED
        outside = [dst for dst in moves.values() if not 0 <= dst < self.frame_count]
        if outside:
            return refused(
                f"Frame {outside[0]} is outside the animation (0 to {self.frame_count - 1})."
            )
        replaced = sorted(set(moves.values()) & (self._keys.keys() - moves.keys()))
        note = _replaced_note(replaced)
        # a key moved onto a key not being moved replaces it
        after: dict[int, Pose | None] = dict.fromkeys(moves)
        for src, dst in moves.items():
            after[dst] = self._keys[src]
        return self._edit(key_edit_text("move_keys", count=len(moves)), after, note)

    def duplicate_key(self, src: int, dst: int) -> EditResult:
        """A copy of the key at `src` on `dst`; a key already on `dst` is replaced."""
        src, dst = int(src), int(dst)
        if src not in self._keys:
            return refused(f"Frame {src} is not a key.")
        problem = self._check_frame(dst)
        if problem:
            return refused(problem)
        if src == dst:
            return refused("A key cannot be duplicated onto itself.")
        note = _replaced_note([dst] if dst in self._keys else [])
        return self._edit(key_edit_text("duplicate"), {dst: self._keys[src]}, note)

    def paste_keys(self, poses: Mapping[int, Pose]) -> EditResult:
        """Put poses on frames as keys (replacing keys there). Frames outside the animation
        are left out, and the reason says so."""
        inside = {int(f): p for f, p in poses.items() if 0 <= int(f) < self.frame_count}
        for pose in inside.values():
            if not isinstance(pose, Pose):
                return refused("Only poses can be pasted as keys.")
        dropped = len(poses) - len(inside)
        if not inside:
            return refused("The pasted keys would all be outside the animation.")
        note = (
            f"{dropped} key{'s' if dropped > 1 else ''} past the end of the animation left out."
            if dropped
            else ""
        )
        return self._edit(key_edit_text("paste", count=len(inside)), inside, note)


def _check_part(part: str) -> str | None:
    if part not in PART_INDEX:
        return f'"{part}" is not a part; use one of {", ".join(PART_NAMES)}.'
    return None


def _replaced_note(frames: list[int]) -> str:
    if not frames:
        return ""
    listed = ", ".join(str(f) for f in frames)
    if len(frames) == 1:
        return f"Replaced the key on frame {listed}."
    return f"Replaced the keys on frames {listed}."


# -- a part's depth reading (issue 9: the user picks among the lifting's readings) ----------------
class DepthReadingEdits(DocumentMixin):
    """Set all four depth flags of one part in one undo step (a reading of `core.lift.readings`).
    `ProjectDocument` inherits it beside `KeyEdits`."""

    if TYPE_CHECKING:  # provided by KeyEdits, beside it in ProjectDocument

        def _check_frame(self, frame: int) -> str | None: ...

        def _base_pose(self, frame: int) -> Pose: ...

    def set_part_depths(self, frame: int, part: str, flags) -> EditResult:
        """The depth flags (N_SEGMENTS,) of `part` at `frame`, each -1, 0 or +1."""
        from .commands import PartDepthsCommand

        frame = int(frame)
        problem = self._check_frame(frame) or _check_part(part)
        if problem:
            return refused(problem)
        values = np.asarray(flags).reshape(-1)
        if values.shape != (N_SEGMENTS,) or not np.all(np.isin(values, DEPTH_FLAGS)):
            return refused(f"A part's depth needs {N_SEGMENTS} flags, each -1, 0 or 1.")
        base = self._base_pose(frame)
        if not base.has(part):
            return refused(f"The {label(part)} is not drawn on this frame.")
        depth = base.depth.copy()
        depth[PART_INDEX[part]] = values.astype(np.int8)
        command = PartDepthsCommand(
            cast("CommandTarget", self), frame, part, base.replace(depth=depth)
        )
        return self._push(command)
