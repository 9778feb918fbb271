"""Status-bar sentences shared by the views: counted nouns and a document edit's answer."""

from __future__ import annotations


def plural(count: int, word: str) -> str:
    """ "1 key", "3 keys": `count` and `word`, with an s unless the count is one."""
    return f"{count} {word}{'' if count == 1 else 's'}"


def edit_message(result, done: str = "") -> str:
    """What to tell the user after a document edit answered with `result` (an `EditResult`
    or the engine's `StrokeResult`): the reason when it was refused, else `done` followed by
    the document's note (e.g. "Replaced the key on frame 10."), if any."""
    if not result.accepted:
        return result.reason
    return " ".join(text for text in (done, result.reason) if text)
