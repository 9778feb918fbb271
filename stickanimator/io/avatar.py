"""Open an avatar file of any supported kind, or the built-in default avatar.

Every failure is an `AvatarError` whose text is one sentence naming the file, fit for a
dialog or the command line; no traceback reaches the user.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..core.mapping import (
    Mapping,
    NotHumanoidError,
    apply_overrides,
    find_humanoid,
)
from ..core.rig_facing import face_viewer
from ..core.skeleton import Avatar
from .limits import UnreadableFile, read_head, shown, warnings_to_log

SUPPORTED = (".gltf", ".glb", ".vrm", ".md5mesh")


class AvatarError(Exception):
    """An avatar file cannot be used; str is one plain sentence naming the file."""


def _kind(path: Path) -> str:
    ext = path.suffix.lower()
    if ext in SUPPORTED:
        return ext
    head = read_head(path, 16)
    if head[:4] == b"glTF":
        return ".glb"
    if head.startswith(b"MD5Version"):
        return ".md5mesh"
    if head.lstrip()[:1] == b"{":
        return ".gltf"
    return shown(ext) or "(no extension)"


def _is_empty(path: Path) -> bool:
    """A regular file of 0 bytes (not a FIFO or a device, which also stat as 0)."""
    try:
        return path.is_file() and path.stat().st_size == 0
    except OSError:
        return False


def load_avatar(path: str | os.PathLike[str]) -> Avatar:
    """Read a .gltf, .glb, .vrm or .md5mesh file. Raises AvatarError.

    Only the readers' own refusals (the file is bad) become AvatarError; any other
    exception is a bug in a reader and is not dressed up as a damaged file. Library
    warnings go to the log."""
    from .gltf import GltfFormatError, avatar_from_document, load_document
    from .md5 import Md5FormatError, load_md5mesh
    from .vrm import human_bones, turned_to_face_plus_z

    path = Path(path)
    label = shown(path.name)
    try:
        with warnings_to_log():
            kind = _kind(path)
            if kind == ".md5mesh":
                avatar = load_md5mesh(path)
            elif kind in (".gltf", ".glb", ".vrm"):
                gltf = load_document(path)
                bones, version = human_bones(gltf)
                avatar, node_to_joint = avatar_from_document(gltf, path, set(bones.values()))
                if bones:
                    avatar.named_mapping = {
                        b: node_to_joint[n] for b, n in bones.items() if n in node_to_joint
                    }
                if version == 0:
                    avatar = turned_to_face_plus_z(avatar)
            else:
                raise AvatarError(
                    f"{label} is not an avatar format StickAnimator reads ({kind}); use .gltf, .glb, .vrm or .md5mesh."
                )
    except (GltfFormatError, Md5FormatError) as exc:
        if _is_empty(path):  # not "its JSON is not valid" for an empty .glb
            raise AvatarError(f"{label} is empty (0 bytes).") from None
        raise AvatarError(f"{label} {exc}.") from None
    except UnreadableFile as exc:
        raise AvatarError(f"{label} {exc}.") from None
    except MemoryError:
        raise AvatarError(f"{label} is too large for the memory available.") from None
    if avatar.skeleton.n_joints < 2:
        raise AvatarError(f"{label} has no skeleton (it has {avatar.skeleton.n_joints} joint).")
    avatar = face_viewer(avatar)  # any rig turned to face the viewer (+z)
    return avatar


def load_humanoid(path, overrides: dict | None = None) -> tuple[Avatar, Mapping]:
    """Load an avatar and find its limbs (then apply the project's overrides).
    Raises AvatarError for unreadable files and for skeletons that are not humanoid."""
    avatar = path if isinstance(path, Avatar) else load_avatar(path)
    label = "The default avatar" if avatar.source == "default" else shown(Path(avatar.source).name)
    detected: Mapping | None = None
    try:
        avatar, detected = find_humanoid(avatar)  # limbs completed: IK feet, leaf-bone ends
    except NotHumanoidError as exc:
        if not overrides:
            raise AvatarError(f"{label} is not a humanoid: {exc.reason}.") from None
    if not overrides and detected is not None:
        return avatar, detected
    try:
        return avatar, apply_overrides(detected, avatar.skeleton, overrides or {})
    except NotHumanoidError as exc:
        raise AvatarError(f"The joint mapping for {label} cannot be used: {exc.reason}.") from None


def default_avatar() -> Avatar:
    """The built-in avatar shipped as resources/avatars/default.glb."""
    from ..resources import resource_path

    avatar = load_avatar(resource_path("avatars", "default.glb"))
    avatar.source = "default"
    avatar.name = "default"
    return avatar
