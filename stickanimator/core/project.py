"""The project as plain data: settings, avatar reference and keyframes.

No Qt and no files here: io/stickfile.py reads and writes it, document/ wraps it with undo.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from .anatomy import (
    DURATION_MAX,
    DURATION_MIN,
    FPS_MAX,
    FPS_MIN,
    INTERPOLATIONS,
    PROPORTION_PRESETS,
    SPEED_MAX,
    SPEED_MIN,
)
from .pose import Pose

#: The longest animation (anatomy.DURATION_MAX): 20 minutes at 30 fps, 10 at 60. Evaluation
#: holds every frame in memory (about 26 KB a frame with the avatar), so a longer one would
#: need gigabytes; the .stick schema says the same (docs/reliability.md).
MAX_DURATION_FRAMES = DURATION_MAX
__all__ = [
    "INTERPOLATIONS",
    "MAX_DURATION_FRAMES",
    "PROPORTION_PRESETS",
    "AvatarRef",
    "Playback",
    "Project",
    "ReferenceRef",
    "Settings",
]


@dataclass(frozen=True)
class Playback:
    """What Play plays: frames start..end (end None: up to the last key, or the last frame
    without keys beyond the start), looped or once, at `speed` times real time. The stored
    frames may lie past a later, shorter duration: `frames()` clamps them. Looping is off by
    default: a looped range changes its in-betweens (they become cyclic)."""

    start: int = 0
    end: int | None = None
    loop: bool = False
    speed: float = 1.0

    def __post_init__(self) -> None:
        if isinstance(self.start, bool) or not isinstance(self.start, int) or self.start < 0:
            raise ValueError(f"playback start must be a frame (0 or more), got {self.start!r}")
        if self.end is not None and (
            isinstance(self.end, bool) or not isinstance(self.end, int) or self.end < 0
        ):
            raise ValueError(f"playback end must be a frame or None, got {self.end!r}")
        if not isinstance(self.loop, bool):
            raise ValueError(f"playback loop must be True or False, got {self.loop!r}")
        if (
            isinstance(self.speed, bool)
            or not isinstance(self.speed, (int, float))
            or not SPEED_MIN <= self.speed <= SPEED_MAX
        ):
            raise ValueError(
                f"playback speed must be from {SPEED_MIN:g} to {SPEED_MAX:g}, got {self.speed!r}"
            )

    def frames(self, frame_count: int, key_frames: list[int]) -> tuple[int, int]:
        """(first, last) frame played, inside 0..frame_count-1 with first <= last."""
        last_frame = max(frame_count - 1, 0)
        start = min(self.start, last_frame)
        if self.end is not None:
            end = self.end
        else:
            end = key_frames[-1] if key_frames and key_frames[-1] > start else last_frame
        return start, min(max(end, start), last_frame)

    def cycle(self, frame_count: int, key_frames: list[int]) -> tuple[int, int] | None:
        """The range whose in-betweens are cyclic (`Evaluator.set_cycle`): the played range
        when it loops and spans more than one frame, else None."""
        if not self.loop:
            return None
        start, end = self.frames(frame_count, key_frames)
        return (start, end) if start < end else None

    def rescaled(self, old_fps: int, new_fps: int) -> Playback:
        """The same times at another frame rate."""
        end = None if self.end is None else rescale_frame(self.end, old_fps, new_fps)
        return replace(self, start=rescale_frame(self.start, old_fps, new_fps), end=end)


@dataclass(frozen=True)
class Settings:
    fps: int = 30
    duration_frames: int = 180
    interpolation: str = "spline"
    proportions: str = "adult"
    root_motion: bool = True
    playback: Playback = field(default_factory=Playback)

    def __post_init__(self) -> None:
        if not (isinstance(self.fps, int) and FPS_MIN <= self.fps <= FPS_MAX):
            raise ValueError(
                f"fps must be a whole number from {FPS_MIN} to {FPS_MAX}, got {self.fps!r}"
            )
        if not (
            isinstance(self.duration_frames, int)
            and DURATION_MIN <= self.duration_frames <= DURATION_MAX
        ):
            raise ValueError(
                f"duration_frames must be a whole number from {DURATION_MIN} to {DURATION_MAX}, "
                f"got {self.duration_frames!r}"
            )
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}")
        if self.proportions not in PROPORTION_PRESETS:
            raise ValueError(f"proportions must be one of {', '.join(PROPORTION_PRESETS)}")
        if not isinstance(self.playback, Playback):
            raise ValueError(f"playback must be a Playback, got {self.playback!r}")

    def with_changes(self, **changes) -> Settings:
        return replace(self, **changes)


@dataclass(frozen=True)
class AvatarRef:
    """A user's avatar file. `path` is as written in the project (relative to the project
    file unless absolute); `mapping` holds role -> joint-name overrides."""

    path: str
    mapping: dict[str, list[str]] = field(default_factory=dict)


# -- the reference picture under the sketch (a block of its own: .stick version 2) -------------
#: Opacity and scale (canvas units per picture pixel) a reference may take; the schema says
#: the same.
REFERENCE_OPACITY_RANGE = (0.0, 1.0)
REFERENCE_SCALE_RANGE = (0.001, 1000.0)
#: How far (canvas units) a reference's centre may be moved from the canvas centre.
REFERENCE_OFFSET_MAX = 1_000_000.0


@dataclass(frozen=True)
class ReferenceRef:
    """A picture or video under the sketch to trace from. `path` as for `AvatarRef`;
    `opacity` in [0, 1]; `scale` canvas units per picture pixel; `offset` (x, y) canvas
    units (+y up) of the picture's centre. Raises ValueError for a value out of range."""

    path: str
    opacity: float = 0.5
    scale: float = 1.0
    offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        low, high = REFERENCE_OPACITY_RANGE
        if not (isinstance(self.opacity, (int, float)) and low <= self.opacity <= high):
            raise ValueError(f"the reference's opacity must be from {low} to {high}")
        low, high = REFERENCE_SCALE_RANGE
        if not (isinstance(self.scale, (int, float)) and low <= self.scale <= high):
            raise ValueError(f"the reference's scale must be from {low} to {high}")
        if len(self.offset) != 2 or not all(
            isinstance(v, (int, float)) and math.isfinite(v) and abs(v) <= REFERENCE_OFFSET_MAX
            for v in self.offset
        ):
            raise ValueError("the reference's offset must be two numbers within a million")
        if not self.path:
            raise ValueError("the reference's path must not be empty")
        object.__setattr__(self, "opacity", float(self.opacity))
        object.__setattr__(self, "scale", float(self.scale))
        object.__setattr__(self, "offset", (float(self.offset[0]), float(self.offset[1])))

    def with_changes(
        self,
        *,
        path: str | None = None,
        opacity: float | None = None,
        scale: float | None = None,
        offset: tuple[float, float] | None = None,
    ) -> ReferenceRef:
        """A copy with the values given (ValueError for one out of range)."""
        return ReferenceRef(
            self.path if path is None else path,
            self.opacity if opacity is None else opacity,
            self.scale if scale is None else scale,
            self.offset if offset is None else offset,
        )


@dataclass
class Project:
    """Plain project data. `keys` maps frame -> Pose. `extra` keeps unknown top-level keys
    of the file so a save does not drop them."""

    settings: Settings = field(default_factory=Settings)
    avatar: AvatarRef | None = None
    keys: dict[int, Pose] = field(default_factory=dict)
    extra: dict = field(default_factory=dict)
    #: the reference picture or video under the sketch (None: none)
    reference: ReferenceRef | None = None

    def copy(self) -> Project:
        return Project(
            self.settings, self.avatar, dict(self.keys), dict(self.extra), self.reference
        )


def rescale_frame(frame: int, old_fps: int, new_fps: int) -> int:
    """round(frame * new / old), halves rounded up, in exact integer arithmetic."""
    return (2 * frame * new_fps + old_fps) // (2 * old_fps)


def settings_outcome(
    settings: Settings, keys: Mapping[int, Pose], changes: Mapping[str, object]
) -> tuple[Settings, dict[int, Pose]]:
    """The settings and keys after `changes`. Raises ValueError for a bad value.

    A new fps keeps times: key frames become round(f * new / old) and, unless it is given too,
    the duration is rescaled the same way; keys that land on the same frame keep the later
    one (the key that was further right). With a rescaled duration, a key that rounding puts
    one past the end stays on the last frame; a duration given explicitly (or a shorter
    duration alone) drops the keys past its end.
    """
    unknown = set(changes) - set(Settings.__dataclass_fields__)
    if unknown:
        raise ValueError(f"unknown setting {sorted(unknown)[0]!r}")
    changes = dict(changes)
    if "root_motion" in changes and not isinstance(changes["root_motion"], bool):
        raise ValueError(f"root_motion must be True or False, got {changes['root_motion']!r}")
    for name in ("fps", "duration_frames"):
        value = changes.get(name)
        if value is not None:  # a spin box's numpy or float whole number is fine; True is not
            if (
                isinstance(value, bool)
                or not isinstance(value, numbers.Real)
                or not math.isfinite(value)
                or not float(value).is_integer()
            ):
                raise ValueError(f"{name} must be a whole number, got {value!r}")
            changes[name] = int(float(value))
    new = settings.with_changes(**changes)
    new_keys = dict(keys)
    if new.fps != settings.fps and "playback" not in changes:
        new = new.with_changes(playback=new.playback.rescaled(settings.fps, new.fps))
    if new.fps != settings.fps:
        if "duration_frames" not in changes:
            duration = max(1, rescale_frame(settings.duration_frames, settings.fps, new.fps))
            new = new.with_changes(duration_frames=min(duration, 1_000_000))
            last = new.duration_frames - 1
        else:
            last = None  # an explicit duration drops what falls past it, below
        new_keys = {}
        for frame in sorted(keys):  # ascending: a later key overwrites an earlier one
            moved = rescale_frame(frame, settings.fps, new.fps)
            new_keys[moved if last is None else min(moved, last)] = keys[frame]
    if "duration_frames" in changes or new.fps == settings.fps:
        new_keys = {f: p for f, p in new_keys.items() if f < new.duration_frames}
    return new, new_keys
