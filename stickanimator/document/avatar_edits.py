"""The avatar edits `ProjectDocument` inherits: use an avatar file (or the built-in one) and
override the detected mapping, each one undo command (commands.SetAvatarCommand)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import cast

from ..core.project import AvatarRef
from . import commands as cmd
from .change import EditResult, refused
from .mixin import DocumentMixin


def _target(doc: AvatarEdits) -> cmd.CommandTarget:
    """The document as the commands see it (ProjectDocument is one)."""
    return cast("cmd.CommandTarget", doc)


class AvatarEdits(DocumentMixin):
    """set_avatar and set_mapping; a file or mapping that cannot be used is refused with the
    loader's sentence and the old avatar stays."""

    def set_avatar(
        self, path: str | os.PathLike | None, mapping: Mapping[str, list[str]] | None = None
    ) -> EditResult:
        """Use an avatar file, or the default avatar (None), with `mapping` overrides
        {role: [joint names]} (the mapping editor's for a rig detection refuses). A file that
        cannot be used is refused with the reason and the old avatar stays."""
        if path is None:
            return self._push(cmd.SetAvatarCommand(_target(self), None))
        overrides = {str(r): [str(n) for n in names] for r, names in (mapping or {}).items()}
        ref = AvatarRef(str(Path(path).expanduser().absolute()), overrides)
        problem = self._avatar_problem(ref)
        if problem:
            return refused(problem)
        return self._push(cmd.SetAvatarCommand(_target(self), ref))

    def _avatar_problem(self, ref: AvatarRef) -> str | None:
        from ..io.avatar import AvatarError  # scipy and pygltflib: not at start-up

        try:
            self._avatar.check(ref)
        except AvatarError as error:
            return str(error)
        return None

    def set_mapping(self, overrides: Mapping[str, list[str] | None]) -> EditResult:
        """Override roles' joint chains: {role: [joint names]}. Roles not named keep their
        override; a role given None or [] goes back to the detected chain."""
        ref = self._project.avatar
        if ref is None:
            return refused(
                "The default avatar's mapping cannot be changed; load an avatar file first."
            )
        mapping = {role: list(names) for role, names in ref.mapping.items()}
        for role, names in overrides.items():
            if names:
                mapping[str(role)] = [str(n) for n in names]
            else:
                mapping.pop(str(role), None)
        new_ref = AvatarRef(ref.path, mapping)
        problem = self._avatar_problem(new_ref)
        if problem:
            return refused(problem)
        return self._push(
            cmd.SetAvatarCommand(
                _target(self), new_ref, "Override Mapping" if new_ref.mapping else "Reset Mapping"
            )
        )
