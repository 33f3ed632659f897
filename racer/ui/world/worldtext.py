"""Text in the world that keeps its size on screen: a label stands at a world point, its
glyphs laid out in window px at any zoom (:func:`screen_text_shader`); :func:`declutter`
chooses which of several labels to show so that none overlaps another; :class:`TextClock`
paces how often changing text is set anew (a label's relayout costs about a millisecond
on the software renderer)."""

from __future__ import annotations

import math
import time
import weakref

import numpy as np
import pyglet

TEXT_PERIOD = 0.1
"""Seconds between two new texts of a label that changes every frame (10 a second)."""


class TextClock:
    """Says when changing text is due again: once a ``period``, at a phase of its own.

    Time is cut into periods; a clock is due once in each, ``phase`` (a fraction of the
    period) after the period's start. A new clock takes the middle of the widest gap
    between the phases of the clocks alive, so that the HUD's words, the leaderboard, the
    debug readings and the network panel's labels are not laid out again all in the same
    frame (together they made every 6th frame at 60 a second a long one)."""

    _alive: weakref.WeakSet[TextClock] = weakref.WeakSet()

    def __init__(self, period: float = TEXT_PERIOD, phase: float | None = None) -> None:
        self.period = period
        self.phase = free_phase([c.phase for c in TextClock._alive]) if phase is None else phase
        TextClock._alive.add(self)
        self._slot = -1e18

    def due(self, now_anyway: bool = False) -> bool:
        """Whether to set new text now: once a period, or at once with ``now_anyway``
        (something else changed, e.g. the thing it describes)."""
        slot = math.floor(time.perf_counter() / self.period - self.phase)
        if slot == self._slot and not now_anyway:
            return False
        self._slot = slot
        return True


def free_phase(taken: list[float]) -> float:
    """The phase in [0, 1) farthest from every one of ``taken`` (on the circle): the
    middle of the widest gap between them; 0 when none is taken."""
    if not taken:
        return 0.0
    p = np.sort(np.mod(taken, 1.0))
    gaps = np.diff(np.append(p, p[0] + 1.0))
    i = int(np.argmax(gaps))
    return float((p[i] + gaps[i] / 2) % 1.0)


_WORLD_AT = ("gl_Position = window.projection * window.view * m_translate * m_anchor * "
             "m_rotation * vec4(position + view_translation + v_anchor, 1.0) * visible;")
_SCREEN_AT = ("gl_Position = window.projection * (window.view * m_translate * vec4(0, 0, 0, 1)"
              " + m_rotation * vec4(position + view_translation + v_anchor, 0.0)) * visible;")
PT = 96.0 / 72.0  # window px per point of font size (pyglet's default 96 dpi)


def screen_text_shader() -> pyglet.graphics.shader.ShaderProgram:
    """pyglet's text shader with one change: only the label's position goes through
    ``window.view``; its glyphs are laid out from there in window px (unscaled)."""
    from pyglet.text.layout import base
    if _WORLD_AT not in base.layout_vertex_source:
        raise RuntimeError("pyglet's text shader changed: update render._WORLD_AT")
    return pyglet.gl.current_context.create_program(
        (base.layout_vertex_source.replace(_WORLD_AT, _SCREEN_AT), "vertex"),
        (base.layout_fragment_source, "fragment"))


def declutter(x: np.ndarray, y: np.ndarray, widths: np.ndarray,
              heights: np.ndarray, first: int = 0) -> np.ndarray:
    """Which of the boxes centred at ``x, y`` of ``widths`` by ``heights`` (all (L,), one
    unit) to show, greedily in the given order: a box shows unless it overlaps one shown
    before it; the first always shows, and so do the ``first`` first ones (boxes to keep
    clear of). Returns (L,) bool."""
    x, y, w, h = (np.asarray(a, dtype=float) for a in (x, y, widths, heights))
    overlap = ((np.abs(x[:, None] - x[None, :]) < (w[:, None] + w[None, :]) / 2)
               & (np.abs(y[:, None] - y[None, :]) < (h[:, None] + h[None, :]) / 2))
    shown = np.zeros(len(x), dtype=bool)
    for i in range(len(x)):  # sequential by nature: each choice depends on those before
        shown[i] = i < first or not (overlap[i, :i] & shown[:i]).any()
    return shown


_GROUPS: dict[int, pyglet.graphics.Group] = {}


def _group(order: int) -> pyglet.graphics.Group:
    """One parent group an order, shared: pyglet draws the labels of one parent, program
    and font texture in one call (a group each made 160 draw calls of 40 cars' numbers,
    a third of a frame)."""
    return _GROUPS.setdefault(order, pyglet.graphics.Group(order))


class WorldText:
    """A label at a world point, its glyphs in window px (:func:`screen_text_shader`), over
    a dark twin 1.5 window px down-right so that it reads on white kerbs and cars too."""

    def __init__(self, batch: pyglet.graphics.Batch, order: int, color=(255, 255, 255, 255),
                 **style) -> None:
        self.shadow, self.label = (
            pyglet.text.Label("", x=1e9, color=c, batch=batch, program=screen_text_shader(),
                              group=_group(order + k), **style)
            for k, c in enumerate([(0, 0, 0, 220), color]))

    def set(self, text: str, x: float, y: float, zoom: float = 1.0,
            anchor: tuple[str, str] | None = None, visible: bool = True) -> None:
        """``text`` at world (x, y) px by ``anchor`` (x, y); sets only what changed."""
        for label, d in ((self.shadow, 1.5 / zoom), (self.label, 0.0)):
            if label.visible != visible:
                label.visible = visible
            if not visible:
                continue
            if label.text != text:
                label.text = text
            if anchor is not None and (label.anchor_x, label.anchor_y) != anchor:
                label.anchor_x, label.anchor_y = anchor
            label.position = (x + d, y - d, 0.0)

    def move(self, x: float, y: float, zoom: float = 1.0) -> None:
        """To world (x, y) px, its text and anchor as they are (no relayout)."""
        self.shadow.position = (x + 1.5 / zoom, y - 1.5 / zoom, 0.0)
        self.label.position = (x, y, 0.0)

    def show(self, visible: bool) -> None:
        self.shadow.visible = self.label.visible = visible

    @property
    def font_size(self) -> float:
        return self.label.font_size

    @font_size.setter
    def font_size(self, points: float) -> None:
        """A new size: a relayout of both labels (only when it changed)."""
        if self.label.font_size != points:
            self.shadow.font_size = self.label.font_size = points

    def delete(self) -> None:
        self.shadow.delete()
        self.label.delete()


