"""The exports offered under File ▸ Export, each run in steps so a progress dialog can show
how far it got and stop it.

Each `run(doc, path, progress)` calls `progress(fraction)` between steps; when that returns
False the export stops before writing anything and `run` returns False.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..document.document import ProjectDocument

Progress = Callable[[float], bool]


@dataclass(frozen=True)
class Export:
    label: str  # menu text
    pattern: str  # file dialog filter
    suffix: str
    run: Callable[[ProjectDocument, Path, Progress], bool]


def export_frames_json(doc: ProjectDocument, path: Path, progress: Progress) -> bool:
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
    # the avatar the view shows (the default one when the project's cannot be loaded)
    avatar = doc.avatar_session.frames_section(frames)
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
