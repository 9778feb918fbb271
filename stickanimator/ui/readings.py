"""Next Depth Reading: the selected part's other readings of depth at the playhead.

A drawn part can be read in 3D several ways (each bone toward the viewer or away); the lifting
answers with the likeliest (`core.lift.readings`, most likely first). This controller cycles
the selected part through them, one undoable step each, and stores the choice as that part's
four segment flags (`ProjectDocument.set_part_depths`). With no flags set the view shows the
first reading; flags that match no reading start the cycle at the first.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..core.anatomy import PART_INDEX, label_capitalised
from .controller import Controller

if TYPE_CHECKING:
    from .main_window import MainWindow


class ReadingsController(Controller):
    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self._said_for: tuple[str, int] | None = None
        self._after_drag = False  # a part was chosen by pressing a point: say it on release
        window.state.selectionChanged.connect(self._on_selection)

    def _on_selection(self, selection: tuple[str, int] | None) -> None:
        """A part is chosen: say which of its readings is shown, when it has several (once
        per part and frame, not on every point of it). A press on a point chooses it and
        starts a drag that may change its readings, so that is said when the drag ends
        (`drag_ended`), of the pose the drag left."""
        if selection is None or not self.has_document:
            self._said_for = None
            self._after_drag = False
            return
        sketch = getattr(self.window, "sketch", None)
        if sketch is not None and sketch.dragging:
            self._after_drag = True
            return
        self._say_readings(selection)

    def drag_ended(self) -> None:
        """The sketch's drag is over (released or cancelled): say the chosen part's readings."""
        if not self._after_drag:
            return
        self._after_drag = False
        selection = self.window.state.selection
        if selection is not None and self.has_document:
            self._say_readings(selection)

    def _say_readings(self, selection: tuple[str, int]) -> None:
        said = (selection[0], self.window.state.frame)
        if said == self._said_for:
            return
        self._said_for = said
        options = self.readings()
        if len(options) > 1:
            shown = self.shown_index(options)
            name = label_capitalised(selection[0])
            self.window.show_message(
                f"{name}: its depth flags match none of its {len(options)} readings; R shows "
                "reading 1."
                if shown is None
                else f"{name}: depth reading {shown + 1} of {len(options)}; R shows the next."
            )

    def selected_part(self) -> str | None:
        selection = self.window.state.selection
        return selection[0] if selection is not None else None

    def readings(self) -> list[np.ndarray]:
        """The selected part's readings at the playhead, most likely first ([] when no part
        is selected or it is not drawn there)."""
        part = self.selected_part()
        if part is None or not self.has_document:
            return []
        doc = self.doc
        pose = doc.pose_at(self.window.state.frame)
        if not pose.has(part):
            return []
        from ..core.lift import drawing_noise, readings

        ev = doc.evaluator
        noise = drawing_noise(ev.key_arrays.parts)
        turn = ev.key_turn(self.window.state.frame)
        lengths, proportions = ev.true_lengths, doc.settings.proportions
        return readings(
            pose.parts, lengths, PART_INDEX[part], proportions, noise, turn, ev.depth_noise
        )

    def shown_index(self, options: list[np.ndarray]) -> int | None:
        """Which reading the part's flags show now: 0 with no flags set, None when the flags
        match none of them."""
        part = self.selected_part()
        if part is None or not options:
            return None
        flags = self.doc.pose_at(self.window.state.frame).depth[PART_INDEX[part]]
        if not np.any(flags):
            return 0
        for i, option in enumerate(options):
            if np.array_equal(option, flags):
                return i
        return None

    def can_cycle(self) -> bool:
        return len(self.readings()) > 1

    def next_reading(self) -> None:
        part = self.selected_part()
        options = self.readings()
        if part is None or not options:
            self.window.show_message("Select a drawn part first to see its other depth readings.")
            return
        if len(options) == 1:
            self.window.show_message(f"The {label_capitalised(part)} has only one depth reading.")
            return
        shown = self.shown_index(options)
        chosen = 0 if shown is None else (shown + 1) % len(options)
        result = self.doc.set_part_depths(self.window.state.frame, part, options[chosen])
        self.report(result, self.describe(part, chosen, len(options)))

    @staticmethod
    def describe(part: str, index: int, count: int) -> str:
        return f"{label_capitalised(part)}: depth reading {index + 1} of {count}."
