"""The exports offered under File ▸ Export, each run in steps so a progress dialog can show
how far it got and stop it. An export is offered only when its io module is installed.

Each `run(doc, path, progress)` calls `progress(fraction)` between steps; when that returns
False the export stops before writing anything and `run` returns False.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

Progress = Callable[[float], bool]


@dataclass(frozen=True)
class Export:
    label: str  # menu text
    pattern: str  # file dialog filter
    suffix: str
    module: str  # the io module it needs
    run: Callable[[object, Path, Progress], bool]

    @property
    def available(self) -> bool:
        try:
            return importlib.util.find_spec(self.module) is not None
        except (ImportError, ValueError):
            return False


def _frames_avatar_section(doc, frames: slice, stick3d):
    """The export's 'avatar' part when the avatar exporter is installed, else None."""
    try:
        from ..io import avatar_export
    except ImportError:
        return None
    if not hasattr(avatar_export, "frames_avatar_section"):
        return None
    from ..api import Animation

    class _Refused(Exception):
        pass

    anim = Animation(doc.project, doc.file_path)
    try:
        return avatar_export.frames_avatar_section(anim, None, frames, stick3d, _Refused)
    except _Refused as exc:
        raise ValueError(str(exc)) from None


def export_frames_json(doc, path: Path, progress: Progress) -> bool:
    """Every frame as the frames JSON of CONVENTIONS.md."""
    from ..io.frames_export import frames_document, write_frames

    if not progress(0.05):
        return False
    frames2d = doc.frames2d
    if not progress(0.3):
        return False
    stick3d = doc.stick3d
    if not progress(0.55):
        return False
    frames = slice(0, doc.frame_count)
    avatar = _frames_avatar_section(doc, frames, stick3d)
    if not progress(0.8):
        return False
    write_frames(frames_document(doc.settings.fps, frames2d, stick3d, frames, avatar), path)
    progress(1.0)
    return True


EXPORTS = (
    Export(
        "Frames JSON…",
        "Frames JSON (*.json)",
        ".json",
        "stickanimator.io.frames_export",
        export_frames_json,
    ),
)


def available_exports() -> list[Export]:
    return [e for e in EXPORTS if e.available]
