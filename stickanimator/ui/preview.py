"""The avatar's pose for a pose that is being dragged and is not in the document yet.

While a point or the eyes are dragged the document is untouched (one command on release), but
the avatar should follow the mouse. This keeps a scratch copy of the document's `Evaluator`
(`Evaluator.copy`: its caches copied, nothing evaluated again) and re-evaluates only the
dragged frame's neighbourhood per move (about 4 ms on the default avatar), then solves the avatar for that one frame the way `ProjectDocument.avatar_motion_at`
does: the document's retargeter and root reference (`document.root_reference`) as they were
when the drag began. On release the document's own answer replaces it.
"""

from __future__ import annotations

import numpy as np

from ..core.pose import Pose
from ..core.retarget import root_reference


class DragPreview:
    """Built from a document when a drag starts; `motion(frame, pose)` per mouse move."""

    def __init__(self, doc) -> None:
        self._evaluator = doc.evaluator.copy()
        self._keys = self._evaluator.keys
        self._root_motion = doc.settings.root_motion
        self._retargeter = doc.avatar_retargeter
        self._reference = doc.avatar_root_reference if self._keys else None

    def motion(self, frame: int, pose: Pose):
        """`core.retarget.AvatarMotion` (F = 1) of the avatar with `pose` as the key at
        `frame`, or None without an avatar."""
        if self._retargeter is None:
            return None
        keys = dict(self._keys)
        keys[frame] = pose
        self._evaluator.set_keys(keys, changed_frames=[frame])
        stick3d = self._evaluator.stick3d_at(frame)
        if self._reference is None:  # the first key is being made: it is its own reference
            self._reference = root_reference(self._evaluator.stick3d, self._retargeter, [frame])
        reference, scale = self._reference
        eyes = np.asarray(pose.eyes, dtype=float)[None]
        return self._retargeter.solve(
            stick3d[None],
            eyes,
            root_motion=self._root_motion,
            reference_pelvis=reference,
            height_scale=scale,
        )
