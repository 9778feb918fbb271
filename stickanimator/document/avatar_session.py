"""The avatar of a project, in one place: loading (with the fallback to the built-in
avatar), the mapping with the project's overrides, the retargeter and the root reference,
the per-frame motion cache and the drag preview.

The app's document, the scripting API, the exports and `render` each keep one
`AvatarSession` and ask it, so the view, a preview and an export solve the avatar the same
way. Plain Python (no Qt): the scripting API and the CLI use it without a display. Avatar
files need scipy and pygltflib, so io.avatar is imported on first use.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ..core.pose import Pose
from ..core.project import AvatarRef, Settings
from ..io.limits import shown

if TYPE_CHECKING:
    from ..core.animation import Evaluator
    from ..core.mapping import Mapping
    from ..core.retarget import AvatarMotion, Retargeter
    from ..core.skeleton import Avatar

#: avatar files kept loaded (undo and redo of an avatar change switch back and forth)
_FILES_KEPT = 4


class MotionSource(Protocol):
    """What the session needs from its owner (a `ProjectDocument`, an `api.Animation`)."""

    @property
    def evaluator(self) -> Evaluator: ...

    @property
    def settings(self) -> Settings: ...

    @property
    def avatar_ref(self) -> AvatarRef | None: ...

    def key_frames(self) -> list[int]: ...


@dataclass(frozen=True)
class LoadedAvatar:
    """An avatar ready to pose: its skeleton and meshes, the role -> joints mapping with the
    overrides applied, and the retargeter built from both."""

    avatar: Avatar
    mapping: Mapping
    retargeter: Retargeter


@dataclass(frozen=True)
class _State:
    ref: AvatarRef | None  # the reference this was resolved for
    loaded: LoadedAvatar | None  # None only when even the built-in avatar cannot be loaded
    error: str | None  # why the reference's own avatar is not the one loaded


@dataclass(frozen=True)
class PreparedAvatar:
    """An avatar reference loaded ahead of use (`AvatarSession.prepare`)."""

    state: _State | None  # None: the default avatar, loaded on first use

    @property
    def error(self) -> str | None:
        """Why the reference's own avatar cannot be shown (the built-in one will be)."""
        return self.state.error if self.state is not None else None


class AvatarSession:
    """The avatar of one `MotionSource`. Avatar paths are absolute (the rule: absolute in
    memory, relative only when written, resolved once on read by `io.stickfile`)."""

    def __init__(self, source: MotionSource) -> None:
        self._source = source
        self._override: AvatarRef | None = None  # `use_file`: replaces the source's avatar
        self._state: _State | None = None
        self._default: LoadedAvatar | None = None
        self._default_error: str | None = None
        self._files: dict[str, Avatar] = {}
        self._motion_cache: dict[int, AvatarMotion] = {}
        self._reference: tuple[np.ndarray, float] | None = None

    # -- loading ---------------------------------------------------------------------------------
    @property
    def reference(self) -> AvatarRef | None:
        """The avatar reference being shown (None: the built-in avatar)."""
        return self._override if self._override is not None else self._source.avatar_ref

    def check(self, ref: AvatarRef) -> None:
        """Raise `io.avatar.AvatarError` (one sentence) unless `ref` can be used as it is."""
        self._loaded(ref)

    def use_file(self, path: str | os.PathLike | None) -> None:
        """Show the avatar in `path` instead of the source's (the export's --avatar), with no
        fallback; None goes back to the source's own avatar. Raises `io.avatar.AvatarError`;
        the session is unchanged then."""
        ref = None if path is None else AvatarRef(str(Path(path).expanduser().absolute()), {})
        if ref is not None:
            self._loaded(ref)
        if ref != self._override:
            self._override = ref
            self.invalidate()

    def reload(self, prepared: PreparedAvatar | None = None) -> None:
        """Look at the reference's file again on next use (a project was opened: its file
        may have appeared or gone since it was last loaded). `prepared` (from `prepare`, for
        the reference now in use) is taken as the answer instead of loading again."""
        self._state = prepared.state if prepared is not None else None
        if self._state is not None and self._state.ref != self.reference:
            self._state = None
        self.invalidate()

    def prepare(self, ref: AvatarRef | None) -> PreparedAvatar:
        """Load `ref`'s avatar (or find why it cannot be used) without changing what the
        session shows: a project being opened is checked whole before it replaces the open
        one. Never raises for the file; the reason is in `PreparedAvatar.error`."""
        if ref is None:
            return PreparedAvatar(None)  # nothing to check: the built-in avatar, when asked
        return PreparedAvatar(self._resolved(ref))

    def _resolved(self, ref: AvatarRef | None) -> _State:
        from ..io.avatar import AvatarError

        loaded: LoadedAvatar | None = None
        error: str | None = None
        if ref is not None:
            path = Path(ref.path)
            try:
                found = path.exists()
            except OSError:
                found = True  # a name the system refuses: the loader says why
            if not found:
                error = f"The avatar file {shown(path, 500)} was not found."
            else:
                try:
                    loaded = self._loaded(ref)
                except AvatarError as exc:
                    error = str(exc)
                except (OSError, ValueError, MemoryError) as exc:
                    # a defect the reader did not name: still one sentence, never a traceback
                    reason = getattr(exc, "strerror", None) or type(exc).__name__
                    error = f"The avatar file {shown(path, 500)} could not be read ({reason})."
        if loaded is None:
            loaded = self._default_loaded()
            error = error or self._default_error
        return _State(ref, loaded, error)

    def _state_now(self) -> _State:
        ref = self.reference
        if self._state is not None and self._state.ref == ref:
            return self._state
        self._state = self._resolved(ref)
        self.invalidate()
        return self._state

    def _loaded(self, ref: AvatarRef) -> LoadedAvatar:
        """The avatar, mapping and retargeter for `ref`. Raises AvatarError."""
        from ..core.retarget import Retargeter
        from ..io.avatar import load_avatar, load_humanoid

        avatar = self._files.get(ref.path)
        if avatar is None:
            avatar = load_avatar(Path(ref.path))
            if len(self._files) >= _FILES_KEPT:
                self._files.pop(next(iter(self._files)))
            self._files[ref.path] = avatar
        avatar, mapping = load_humanoid(avatar, dict(ref.mapping) or None)
        return LoadedAvatar(avatar, mapping, Retargeter(avatar, mapping))

    def _default_loaded(self) -> LoadedAvatar | None:
        if self._default is None and self._default_error is None:
            from ..core.retarget import Retargeter
            from ..io.avatar import AvatarError, default_avatar, load_humanoid

            try:
                avatar, mapping = load_humanoid(default_avatar())
            except AvatarError as exc:  # a broken install: no avatar at all
                self._default_error = str(exc)
            else:
                self._default = LoadedAvatar(avatar, mapping, Retargeter(avatar, mapping))
        return self._default

    @property
    def loaded(self) -> LoadedAvatar | None:
        """The avatar shown: the reference's, else the built-in one; None only when even the
        built-in avatar cannot be loaded (a broken installation)."""
        return self._state_now().loaded

    @property
    def avatar(self) -> Avatar | None:
        loaded = self.loaded
        return loaded.avatar if loaded is not None else None

    @property
    def mapping(self) -> Mapping | None:
        """The role -> joints mapping of the avatar shown, overrides applied."""
        loaded = self.loaded
        return loaded.mapping if loaded is not None else None

    @property
    def retargeter(self) -> Retargeter | None:
        loaded = self.loaded
        return loaded.retargeter if loaded is not None else None

    @property
    def error(self) -> str | None:
        """Why the reference's own avatar is not shown (the built-in one is), or None."""
        return self._state_now().error

    # -- motion ----------------------------------------------------------------------------------
    def invalidate(self) -> None:
        """The keys, the settings or the avatar changed: drop the solved motion."""
        self._motion_cache.clear()
        self._reference = None

    def root_reference(self) -> tuple[np.ndarray, float]:
        """(pelvis (3,), height scale) that root motion is measured from
        (`core.retarget.root_reference` over the whole animation), computed once per edit."""
        if self._reference is None:
            from ..core.retarget import root_reference  # scipy: not at start-up

            self._reference = root_reference(
                self._source.evaluator.stick3d, self.retargeter, self._source.key_frames()
            )
        return self._reference

    def motion_at(self, frame: int) -> AvatarMotion | None:
        """The avatar at `frame` (clamped to the animation), `AvatarMotion` with F = 1, cached
        until the next edit; None without any avatar. Frames solved one at a time agree with
        `motion` over a range (the same root reference)."""
        evaluator = self._source.evaluator
        frame = min(max(int(frame), 0), evaluator.frame_count - 1)
        motion = self._motion_cache.get(frame)
        if motion is None:
            motion = self._solve(evaluator.stick3d_at(frame)[None], slice(frame, frame + 1))
            if motion is None:
                return None
            self._motion_cache[frame] = motion
        return motion

    def motion(self, frames: slice | None = None) -> AvatarMotion | None:
        """The avatar over `frames` (default every frame) in one solve; None without any
        avatar. The exports call this."""
        sel = frames if frames is not None else slice(None)
        return self._solve(self._source.evaluator.stick3d[sel], sel)

    def _solve(self, stick3d: np.ndarray, frames: slice) -> AvatarMotion | None:
        retargeter = self.retargeter
        if retargeter is None:
            return None
        reference, scale = self.root_reference()
        evaluator = self._source.evaluator
        return retargeter.solve(
            stick3d,
            evaluator.frames2d.eyes[frames],
            root_motion=self._source.settings.root_motion,
            reference_pelvis=reference,
            height_scale=scale,
            facing=evaluator.facing[frames],  # the avatar turns where the figure faces
        )

    def frames_section(self, frames: slice | None = None) -> dict | None:
        """The frames export's "avatar" object (CONVENTIONS.md) over `frames`, or None
        without any avatar."""
        from ..io.avatar_export import avatar_frames_section

        loaded, motion = self.loaded, self.motion(frames)
        if loaded is None or motion is None:
            return None
        return avatar_frames_section(loaded.avatar, motion, loaded.mapping)

    def preview(self) -> DragPreview | None:
        """A drag preview starting from the source as it is now; None without any avatar."""
        retargeter = self.retargeter
        if retargeter is None:
            return None
        evaluator = self._source.evaluator
        reference = self.root_reference() if evaluator.keys else None
        return DragPreview(evaluator, retargeter, reference, self._source.settings.root_motion)


class DragPreview:
    """The avatar for a pose that is being dragged and is not in the document yet.

    While a point or the eyes are dragged the document is untouched (one command on
    release), but the avatar follows the mouse. This keeps a scratch copy of the evaluator
    (`Evaluator.copy`: caches copied, nothing evaluated again), re-evaluates only the dragged
    frame's neighbourhood per move and solves that one frame with the retargeter and root
    reference the session had when the drag began. On release the document's answer
    replaces it.
    """

    def __init__(
        self,
        evaluator: Evaluator,
        retargeter: Retargeter,
        reference: tuple[np.ndarray, float] | None,
        root_motion: bool,
    ) -> None:
        self._evaluator = evaluator.copy()
        self._keys = self._evaluator.keys
        self._retargeter = retargeter
        self._reference = reference
        self._root_motion = root_motion

    def motion(self, frame: int, pose: Pose) -> AvatarMotion:
        """`AvatarMotion` (F = 1) of the avatar with `pose` as the key at `frame`."""
        keys = dict(self._keys)
        keys[frame] = pose
        self._evaluator.set_keys(keys, changed_frames=[frame])
        stick3d = self._evaluator.stick3d_at(frame)
        if self._reference is None:  # the first key is being made: it is its own reference
            from ..core.retarget import root_reference

            self._reference = root_reference(self._evaluator.stick3d, self._retargeter, [frame])
        reference, scale = self._reference
        return self._retargeter.solve(
            stick3d[None],
            np.asarray(pose.eyes, dtype=float)[None],
            root_motion=self._root_motion,
            reference_pelvis=reference,
            height_scale=scale,
            facing=[self._evaluator.facing_at(frame)],
        )
