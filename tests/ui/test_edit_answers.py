"""The window lets the document decide about key edits and says what it answered: a refusal
never reads as a success, and the document's notes reach the status bar."""

from __future__ import annotations

import pytest

from .conftest import FIGURE, draw_figure

pytestmark = pytest.mark.gui


def status(window) -> str:
    return window.statusBar().currentMessage()


def test_keys_pasted_past_the_end_are_left_out_with_the_documents_note(qtbot, window):
    draw_figure(qtbot, window, FIGURE)
    doc = window.doc
    doc.paste_keys({20: doc.key(0)})
    window.state.set_selected_keys({0, 20})
    window.named_actions["copy"].trigger()
    last = doc.frame_count - 1
    window.state.set_selected_keys(())
    window.state.set_frame(last - 10)
    window.named_actions["paste"].trigger()
    assert doc.key_frames() == [0, 20, last - 10]
    assert status(window) == (
        f"Pasted 1 key at frame {last - 10}. 1 key past the end of the animation left out."
    )
    assert window.state.selected_keys == {last - 10}


def test_a_paste_that_changes_nothing_says_so(qtbot, window):
    draw_figure(qtbot, window, FIGURE)
    count = window.doc.undo_stack.count()
    window.named_actions["copy"].trigger()
    window.named_actions["paste"].trigger()  # the same key onto itself
    assert window.doc.undo_stack.count() == count
    assert status(window) == "Nothing changed."


def test_adding_a_key_where_there_is_one_reports_the_refusal(qtbot, window):
    draw_figure(qtbot, window, FIGURE[:1])
    window.editing.add_key()
    assert status(window) == "Frame 0 is already a key."
    window.state.set_frame(12)
    window.editing.add_key()
    assert status(window) == "Frame 12 is now a key."
    assert window.doc.key_frames() == [0, 12]


def test_the_status_bar_sentences():
    from stickanimator.document import EditResult
    from stickanimator.ui.messages import edit_message, plural

    assert [plural(n, "key") for n in (0, 1, 2)] == ["0 keys", "1 key", "2 keys"]
    assert edit_message(EditResult(False, "Nothing changed."), "Done.") == "Nothing changed."
    assert edit_message(EditResult(True, ""), "Done.") == "Done."
    assert edit_message(EditResult(True, "Replaced the key on frame 3."), "Moved.") == (
        "Moved. Replaced the key on frame 3."
    )
