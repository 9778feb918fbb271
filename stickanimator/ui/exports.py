"""The exports offered under File ▸ Export, each run in steps so a progress dialog can show
how far it got and stop it.

Each `run(doc, path, progress)` calls `progress(fraction)` between steps; when that returns
False the export stops before writing anything and `run` returns False.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

Progress = Callable[[float], bool]


@dataclass(frozen=True)
class Export:
    label: str  # menu text
    pattern: str  # file dialog filter
    suffix: str
    run: Callable[[object, Path, Progress], bool]


def _frames_avatar_section(doc, frames: slice, stick3d):
    """The export's 'avatar' part, for the avatar the document shows (the default one when
    the project's cannot be loaded, as in the view), or None without an avatar."""
    from ..io import avatar_export

    retargeter = doc.avatar_retargeter
    if retargeter is None:
        return None
    return avatar_export.solved_avatar_section(
        doc.avatar,
        doc.avatar_mapping,
        retargeter,
        stick3d,
        doc.frames2d.eyes,
        doc.key_frames(),
        doc.settings.root_motion,
        frames,
    )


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
        export_frames_json,
    ),
)
