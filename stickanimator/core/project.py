"""The project as plain data: settings, avatar reference and keyframes.

No Qt and no files here: io/stickfile.py reads and writes it, document/ wraps it with undo.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from .pose import Pose

INTERPOLATIONS = ("spline", "linear", "bspline")
PROPORTION_PRESETS = ("adult", "child", "cartoon")


@dataclass(frozen=True)
class Settings:
    fps: int = 30
    duration_frames: int = 180
    interpolation: str = "spline"
    proportions: str = "adult"
    root_motion: bool = True

    def __post_init__(self) -> None:
        if not (isinstance(self.fps, int) and 1 <= self.fps <= 240):
            raise ValueError(f"fps must be a whole number from 1 to 240, got {self.fps!r}")
        if not (isinstance(self.duration_frames, int) and 1 <= self.duration_frames <= 1_000_000):
            raise ValueError(
                f"duration_frames must be a whole number from 1 to 1000000, got {self.duration_frames!r}"
            )
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}")
        if self.proportions not in PROPORTION_PRESETS:
            raise ValueError(f"proportions must be one of {', '.join(PROPORTION_PRESETS)}")

    def with_changes(self, **changes) -> Settings:
        return replace(self, **changes)


@dataclass(frozen=True)
class AvatarRef:
    """A user's avatar file. `path` is as written in the project (relative to the project
    file unless absolute); `mapping` holds role -> joint-name overrides."""

    path: str
    mapping: dict[str, list[str]] = field(default_factory=dict)


@dataclass
class Project:
    """Plain project data. `keys` maps frame -> Pose. `extra` keeps unknown top-level keys
    of the file so a save does not drop them."""

    settings: Settings = field(default_factory=Settings)
    avatar: AvatarRef | None = None
    keys: dict[int, Pose] = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    def sorted_frames(self) -> list[int]:
        return sorted(self.keys)

    def copy(self) -> Project:
        return Project(self.settings, self.avatar, dict(self.keys), dict(self.extra))
