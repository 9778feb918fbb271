"""Timing edits (issue 12): per-key easing and the playback range, loop and speed. Each
pushes one command or answers why not; `ProjectDocument` inherits them."""

from __future__ import annotations

from collections.abc import Iterable

from ..core.anatomy import SPEED_MAX, SPEED_MIN
from ..core.pose import EASINGS
from ..core.project import Playback
from .change import UNCHANGED, EditResult, refused
from .mixin import DocumentMixin

#: How an easing is named in menus, undo steps and the status bar.
EASING_LABELS: dict[str, str] = {
    "spline": "Spline",
    "linear": "Linear",
    "smooth": "Smooth (Ease In and Out)",
    "hold": "Hold (Step)",
}
#: The name of a key without its own easing.
DEFAULT_EASING_LABEL = "Project Default"


def easing_label(easing: str | None) -> str:
    return DEFAULT_EASING_LABEL if easing is None else EASING_LABELS[easing]


def speed_label(speed: float) -> str:
    """0.25 -> "¼×", 1.5 -> "1½×"."""
    whole, part = divmod(round(speed * 4), 4)
    fraction = {0: "", 1: "¼", 2: "½", 3: "¾"}[part]
    return f"{whole or ''}{fraction}×" if fraction else f"{whole}×"


class TimingEdits(DocumentMixin):
    """`set_easing` and `set_playback` (provided to ProjectDocument)."""

    def set_easing(self, frames: Iterable[int], easing: str | None) -> EditResult:
        """How the motion leaves each of the keys `frames`: one of `core.pose.EASINGS`, or
        None for the project's interpolation. One command for all of them ("Set Easing to
        Hold"); frames without a key are refused."""
        if easing is not None and easing not in EASINGS:
            return refused(f'"{easing}" is not an easing; use one of {", ".join(EASINGS)}.')
        wanted = sorted({int(f) for f in frames})
        if not wanted:
            return refused("Select a key to set its easing.")
        missing = [f for f in wanted if f not in self._keys]
        if missing:
            return refused(f"Frame {missing[0]} is not a key.")
        after = {f: self._keys[f].with_easing(easing) for f in wanted}
        if all(self._keys[f].easing == easing for f in wanted):
            return UNCHANGED
        name = "Project Default" if easing is None else easing.title()
        count = "" if len(wanted) == 1 else f" of {len(wanted)} Keys"
        return self._edit(f"Set Easing{count} to {name}", after)

    def set_playback(self, **changes: object) -> EditResult:
        """Change the playback range, loop or speed (`core.project.Playback` fields: start,
        end (None: up to the last key), loop, speed 0.25..2). One command; the frames must
        be inside the animation and start before end."""
        unknown = set(changes) - set(Playback.__dataclass_fields__)
        if unknown:
            return refused(f'"{sorted(unknown)[0]}" is not a playback setting.')
        old = self.settings.playback
        count = self.settings.duration_frames
        for name in ("start", "end"):
            value = changes.get(name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int):
                return refused(f"The playback {name} must be a frame number.")
            if not 0 <= value < count:
                return refused(f"Frame {value} is outside the animation (0 to {count - 1}).")
        try:
            new = Playback(
                start=_int(changes.get("start", old.start)),
                end=_int_or_none(changes.get("end", old.end)),
                loop=bool(changes.get("loop", old.loop)),
                speed=_float(changes.get("speed", old.speed)),
            )
        except (TypeError, ValueError):
            return refused(f"The playback speed must be from {SPEED_MIN:g}× to {SPEED_MAX:g}×.")
        if new == old:
            return UNCHANGED
        if new.end is not None and new.end <= new.start:
            return refused("The playback range must end after it starts.")
        return self.set_settings(playback=new)


def _int(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError("a frame number")
    return value


def _int_or_none(value: object) -> int | None:
    return None if value is None else _int(value)


def _float(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError("a number")
    return float(value)
