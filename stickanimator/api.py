"""The scripting API: load or start a project, set keys from strokes, get every frame as
arrays, save. Plain Python and numpy; no window needed.

    from stickanimator.api import Animation
    anim = Animation.load("wave.stick")
    results = anim.draw(45, [torso, left_arm, right_arm, left_leg, right_leg])
    stick2d = anim.frames2d().parts        # (F, 5, 5, 2)
    stick3d = anim.stick3d()               # (F, 5, 5, 3)
    anim.save("wave.stick")
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from .core.animation import Evaluator
from .core.interpolate import Frames2D
from .core.pose import Pose
from .core.project import AvatarRef, Project, Settings, settings_outcome
from .core.strokes import StrokeBuilder, StrokeResult
from .document.avatar_session import AvatarSession
from .io.stickfile import read_project, with_absolute_avatar, with_avatar_relative_to, write_project


class Animation:
    """A project and its evaluated frames."""

    def __init__(self, project: Project | None = None, path: str | os.PathLike | None = None):
        self.project = project if project is not None else Project()
        self.path = Path(path) if path is not None else None
        self._evaluator: Evaluator | None = None
        self._avatar = AvatarSession(self)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Animation:
        """Open a .stick file (raises stickanimator.io.stickfile.StickFileError). A relative
        avatar path is made absolute, so saving elsewhere keeps the same avatar."""
        return cls(with_absolute_avatar(read_project(path), path), path)

    @classmethod
    def new(cls, **settings) -> Animation:
        """A new project, e.g. Animation.new(fps=24, duration_frames=240)."""
        return cls(Project(settings=Settings(**settings)))

    # -- keys ----------------------------------------------------------------------------------
    @property
    def settings(self) -> Settings:
        return self.project.settings

    def key_frames(self) -> list[int]:
        return sorted(self.project.keys)

    def key(self, frame: int) -> Pose | None:
        return self.project.keys.get(int(frame))

    def set_key(self, frame: int, pose: Pose) -> None:
        if not 0 <= int(frame) < self.settings.duration_frames:
            raise ValueError(f"frame {frame} is outside 0..{self.settings.duration_frames - 1}")
        self.project.keys[int(frame)] = pose
        self._changed([int(frame)])

    def delete_key(self, frame: int) -> None:
        if self.project.keys.pop(int(frame), None) is not None:
            self._changed([int(frame)])

    def draw(self, frame: int, strokes: Iterable) -> list[StrokeResult]:
        """Draw strokes (each (N, 2) canvas units, +y up) onto the key at `frame`, starting from
        the key there or an empty pose; the key is set if any stroke was accepted."""
        builder = StrokeBuilder(self.key(frame))
        results = [builder.add(s) for s in strokes]
        if any(r.accepted for r in results):
            self.set_key(frame, builder.pose)
        return results

    def set_settings(self, **changes) -> None:
        """Change settings as the app does (`core.project.settings_outcome`): a new fps keeps
        the timing (keys and duration rescaled), a shorter duration drops the keys past it."""
        self.project.settings, self.project.keys = settings_outcome(
            self.settings, self.project.keys, changes
        )
        self._evaluator = None
        self._avatar.invalidate()

    # -- frames -------------------------------------------------------------------------------
    @property
    def evaluator(self) -> Evaluator:
        if self._evaluator is None:
            s = self.settings
            self._evaluator = Evaluator(
                self.project.keys, s.duration_frames, s.interpolation, s.proportions
            )
        return self._evaluator

    def _changed(self, frames: list[int]) -> None:
        if self._evaluator is not None:
            self._evaluator.set_keys(self.project.keys, frames)
        self._avatar.invalidate()

    def frames2d(self) -> Frames2D:
        """Every frame in 2D (parts (F, 5, 5, 2), head_center, head_radius, eyes)."""
        return self.evaluator.frames2d

    def stick3d(self) -> np.ndarray:
        """Every frame lifted to 3D: (F, 5, 5, 3), canvas units, +z toward the viewer."""
        return self.evaluator.stick3d

    def pose_at(self, frame: int) -> Pose:
        return self.evaluator.pose_at(frame)

    # -- avatar -------------------------------------------------------------------------------
    @property
    def avatar_ref(self) -> AvatarRef | None:
        """The project's avatar file (an absolute path) and mapping overrides, or None."""
        return self.project.avatar

    @property
    def avatar_session(self) -> AvatarSession:
        """The avatar as the app shows it: the project's, else the built-in one
        (`avatar_session.error` says why), posed per frame (`motion_at`, `motion`)."""
        return self._avatar

    # -- files --------------------------------------------------------------------------------
    def save(self, path: str | os.PathLike | None = None) -> Path:
        target = Path(path) if path is not None else self.path
        if target is None:
            raise ValueError("no file name: pass a path to save()")
        write_project(with_avatar_relative_to(self.project, target), target)
        self.path = target
        return target
