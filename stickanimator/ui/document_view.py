"""`DocumentView`: what the window's views (sketch, timeline, curves) share, the document they
show, set by each view's `set_document` before the view is used."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..document.document import ProjectDocument


class DocumentView:
    """Mixed into a view beside its Qt class: `doc`, the document in `_doc`."""

    _doc: ProjectDocument | None = None

    @property
    def doc(self) -> ProjectDocument:
        """The document shown (set_document); views are not used before they have one."""
        if self._doc is None:
            raise RuntimeError("the view has no document yet")
        return self._doc
