"""Text in the world that keeps its size on screen: a label stands at a world point, its
glyphs laid out in window px at any zoom (:func:`screen_text_shader`); :func:`declutter`
chooses which of several labels to show so that none overlaps another; :class:`TextClock`
paces how often changing text is set anew (a label's relayout costs 0.3 to 0.7 ms on the
software renderer); :func:`set_text` sets it without a relayout where only some characters
change for others as wide (the digits of a number), the panels' labels too."""

from __future__ import annotations

import math
import time
import weakref

import numpy as np
import pyglet
from pyglet.text.layout import base as _layout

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


def set_text(label: pyglet.text.Label, text: str, relayout: bool = True) -> bool:
    """``label.text = text``, in place where it can be: where ``text`` has the length of
    the label's text and each character that changes becomes one as wide whose glyph lies
    in the same font texture (a digit for a digit, any character in a monospace font), the
    changed glyphs' corners and texture coordinates are rewritten in the label's vertex
    list, 20 to 30 times faster than pyglet's relayout, which rebuilds every glyph's vertex
    list; else (another length, a wider character, a multi-line label) that relayout,
    unless ``relayout`` is False. The same pixels either way (tests/test_text.py holds the
    two to each other). Returns whether the label shows ``text`` now."""
    old = label.document.text
    if text == old or _retype(label, old, text):
        return True
    if relayout:
        label.text = text
    return relayout


def _retype(label: pyglet.text.Label, old: str, text: str) -> bool:
    """Rewrite the glyphs of ``label`` (showing ``old``) that ``text`` changes, where every
    one can be (see set_text); whether it did. Reads pyglet 2.1's layout: its boxes of
    glyphs (kern, glyph, offset) sharing one texture, a vertex list each, 4 corners a
    glyph, placed at whole px (x1 + round(kern), round(line_y + baseline))."""
    glyph_box = getattr(_layout, "_GlyphBox", None)  # (another pyglet: relayout always)
    if (len(text) != len(old) or label.multiline or glyph_box is None
            or getattr(pyglet.options, "text_shaping", "platform") != "platform"  # a glyph a char
            or type(label.document) is not pyglet.text.document.UnformattedDocument):
        return False
    changed = [i for i, (a, b) in enumerate(zip(old, text, strict=True)) if a != b]
    plan, start = [], 0
    for box in getattr(label, "_boxes", None) or [None]:
        if type(box) is not glyph_box or len(box.vertex_lists) != 1:
            return False
        end = start + box.length
        while changed and changed[0] < end:
            j = changed.pop(0) - start
            _, was, offset = box.glyphs[j]
            glyphs, offsets = box.font.get_glyphs(text[start + j])
            if (len(glyphs) != 1 or glyphs[0].owner is not box.owner or offsets[0] != offset
                    or round(glyphs[0].advance) != round(was.advance)):
                return False
            plan.append((box, j, glyphs[0]))
        start = end
    if changed or start != len(text):
        return False
    for box, j, glyph in plan:
        vertices = box.vertex_lists[0]
        kern, was, offset = box.glyphs[j]
        corners = vertices.position  # (x, y, z) of 4 corners a glyph
        gx = round(corners[12 * j] - was.vertices[0])  # where the glyph stands: whole px
        gy = round(corners[12 * j + 1] - was.vertices[1])
        x0, y0, x1, y1 = glyph.vertices
        corners[12 * j:12 * j + 12] = [x0 + gx, y0 + gy, 0, x1 + gx, y0 + gy, 0,
                                       x1 + gx, y1 + gy, 0, x0 + gx, y1 + gy, 0]
        vertices.tex_coords[12 * j:12 * j + 12] = glyph.tex_coords
        box.glyphs[j] = (kern, glyph, offset)
    label.document._text = text  # as the relayout would leave it
    return True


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


def _at(label: pyglet.text.Label, x: float, y: float) -> None:
    """Move ``label`` to (x, y) unless it stands there: a move rewrites every glyph's
    vertices, and a parked or crashed car's number stays where it is."""
    if label.position != (x, y, 0.0):
        label.position = (x, y, 0.0)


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
            set_text(label, text)
            if anchor is not None and (label.anchor_x, label.anchor_y) != anchor:
                label.anchor_x, label.anchor_y = anchor
            _at(label, x + d, y - d)

    def move(self, x: float, y: float, zoom: float = 1.0) -> None:
        """To world (x, y) px, its text and anchor as they are (no relayout)."""
        _at(self.shadow, x + 1.5 / zoom, y - 1.5 / zoom)
        _at(self.label, x, y)

    def show(self, visible: bool) -> None:
        for label in (self.shadow, self.label):
            if label.visible != visible:  # (each set rewrites every glyph's vertices)
                label.visible = visible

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


