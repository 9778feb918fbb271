"""The one place the exporters get an avatar's motion for every frame of a project.

The writers (`gltf_export`, `bvh_export`) take plain data; this module turns a project
(`api.Animation`, duck-typed: `project`, `path`, `settings`, `stick3d()`, `frames2d()`) into
that data the way the frames export does (`avatar_export.frames_avatar_section`): the same
avatar choice and fallback, root motion measured from `core.retarget.root_reference` over the
whole animation. When the document's AvatarSession exists, `solve_motion` is what it calls.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.mapping import Mapping
from ..core.retarget import AvatarMotion, Retargeter, root_reference
from ..core.skeleton import Avatar
from .avatar import AvatarError, default_avatar, load_humanoid
from .stickfile import resolve_avatar_path


@dataclass(frozen=True)
class PosedAvatar:
    """An avatar, its mapping and its motion over the exported frames."""

    avatar: Avatar
    mapping: Mapping
    motion: AvatarMotion


def solve_motion(
    avatar: Avatar,
    mapping: Mapping,
    retargeter: Retargeter,
    stick3d: np.ndarray,
    eyes: np.ndarray,
    key_frames,
    root_motion: bool,
    frames: slice,
) -> AvatarMotion:
    """The avatar's motion on `frames`, from the whole animation's stick3d (F, 5, 5, 3) and
    eyes (F, 2), with root motion measured as in the app's view."""
    reference, scale = root_reference(stick3d, retargeter, key_frames)
    return retargeter.solve(
        stick3d[frames],
        np.asarray(eyes, dtype=float)[frames],
        root_motion=root_motion,
        reference_pelvis=reference,
        height_scale=scale,
    )


def load_export_avatar(
    anim, avatar_path=None, warn: Callable[[str], None] | None = None
) -> tuple[Avatar, Mapping]:
    """`avatar_path` if given (an error when unusable), else the project's avatar (falling
    back to the default with `warn` told, as in the app), else the default. Raises
    AvatarError with one sentence."""
    ref = getattr(anim.project, "avatar", None)
    if avatar_path is not None:
        return load_humanoid(Path(avatar_path))
    if ref is not None:
        try:
            return load_humanoid(
                resolve_avatar_path(ref, anim.path), dict(ref.mapping or {}) or None
            )
        except AvatarError as exc:
            if warn is None:
                raise
            warn(f"{exc} Exported on the default avatar instead.")
    return load_humanoid(default_avatar())


def posed_avatar(
    anim, avatar_path=None, frames: slice | None = None, warn=None, stick3d=None
) -> PosedAvatar:
    """The avatar (see `load_export_avatar`) posed on `frames` of an `api.Animation`."""
    stick3d = anim.stick3d() if stick3d is None else stick3d
    sel = frames if frames is not None else slice(0, len(stick3d))
    avatar, mapping = load_export_avatar(anim, avatar_path, warn)
    motion = solve_motion(
        avatar,
        mapping,
        Retargeter(avatar, mapping),
        stick3d,
        anim.frames2d().eyes,
        sorted(anim.project.keys),
        bool(anim.settings.root_motion),
        sel,
    )
    return PosedAvatar(avatar, mapping, motion)
