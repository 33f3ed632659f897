"""The window's pages, one showing at a time: the picker of brains (``picker.py``, its
settings ``settings.py``), a running session or race (``race.py``) and the track editor
(``editor.py``).

A page is an object whose ``on_...`` methods are pyglet event handlers: ``App.show``
pushes the page onto the window's event stack (``window.push_handlers(page)``) and removes
the page shown before, so a page's keys and clicks live with the page. A handler returns
``pyglet.event.EVENT_HANDLED`` where it consumed the event; an event it leaves goes on
down the stack (to the window's ``KeyStateHandler``, which the keyboard's car reads). The
App draws the page showing with ``draw(width, height, scale)``.
"""

from __future__ import annotations

from typing import Protocol


class Page(Protocol):
    name: str
    """"picker", "race" or "editor"."""
    animated: bool
    """Drawn every frame (a race); else only after an event or a resize."""

    def update(self, dt: float) -> None:
        """A frame's work before it is drawn (a race: the ticks due)."""

    def draw(self, width: int, height: int, scale: float) -> None:
        """Draw the page in window px (``window.view`` the identity); ``scale``: text and
        panel scale (App.ui_scale)."""
