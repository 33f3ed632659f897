"""The overlay: a centred panel of text (the F1 help) or a picture (the H history plot) on
top of the picker or the race, and ``ui_scale``, the size of the window's text.

The text always lies inside its panel and the panel inside the window: the font scales
with the window, shrinks until the text fits, and below the smallest size it wraps.
"""

from __future__ import annotations

import textwrap

import pyglet
from pyglet import shapes

PANEL = (15, 18, 22, 240)
TEXT = (235, 238, 240, 255)
FONT_SIZE = 11
"""The text's size at scale 1 (a 1280 x 720 window)."""
MIN_FONT_SIZE = 7
"""The least size it shrinks to before it wraps."""
PAD = 20
"""Between the text and the panel's edge, px at scale 1."""
FILL = 0.94
"""The share of the window's width and height the panel may take."""


def ui_scale(width: int, height: int) -> float:
    """How large the window's text and panels are drawn: 1 in a 1280 x 720 window, growing
    with its height (1.5 at 1920 x 1080), held back where it is narrow for its height
    (under 1000 px per 720: 0.8 at 800 x 600)."""
    return min(height / 720, width / 1000)


class Overlay:
    """A centred panel of text or a picture; ``visible`` says which one shows."""

    def __init__(self) -> None:
        self.batch = pyglet.graphics.Batch()
        back, front = pyglet.graphics.Group(0), pyglet.graphics.Group(1)
        self.panel = shapes.Rectangle(0, 0, 10, 10, color=PANEL, batch=self.batch,
                                      group=back)
        self.label = pyglet.text.Label("", font_name="monospace", font_size=FONT_SIZE,
                                       multiline=True, width=100_000, anchor_x="left",
                                       anchor_y="top", color=TEXT, batch=self.batch,
                                       group=front)
        self.image: pyglet.image.AbstractImage | None = None
        self.text = ""
        """The text shown (the label holds it wrapped or cut to fit)."""
        self.visible = ""
        """Which overlay shows: "" (none), "help" or "history"."""
        self._fitted: tuple | None = None
        """(text, width, height, scale) of the last fit: a frame relayouts only on a change."""

    def show_text(self, name: str, text: str) -> None:
        self.text, self.image, self.visible = text, None, name

    def show_image(self, name: str, image) -> None:
        self.text, self.image, self.visible = "", image, name

    def hide(self) -> None:
        self.visible = ""

    def draw(self, width: int, height: int, scale: float | None = None) -> None:
        """Draw in a window of width x height px (``scale``: ui_scale's by default)."""
        if not self.visible:
            return
        scale = ui_scale(width, height) if scale is None else scale
        if self.image is not None:
            fit = min(1.0, FILL * width / self.image.width, FILL * height / self.image.height)
            w, h = self.image.width * fit, self.image.height * fit
            self.panel.x, self.panel.y = (width - w) / 2 - 10, (height - h) / 2 - 10
            self.panel.width, self.panel.height = w + 20, h + 20
            self.label.text, self._fitted = "", None
            self.batch.draw()
            self.image.blit((width - w) / 2, (height - h) / 2, width=w, height=h)
            return
        self.fit(width, height, scale)
        self.batch.draw()

    def fit(self, width: int, height: int, scale: float) -> None:
        """Size the font and place the text and its panel for a width x height window."""
        key = (self.text, width, height, scale)
        if key == self._fitted:
            return
        pad = PAD * scale
        room_w, room_h = FILL * width - 2 * pad, FILL * height - 2 * pad
        label, size = self.label, FONT_SIZE * scale
        smallest = min(MIN_FONT_SIZE, size)
        label.text, label.font_size = self.text, size
        while (label.content_width > room_w or label.content_height > room_h) and size > smallest:
            size = max(smallest, size * 0.92)
            label.font_size = size
        if label.content_width > room_w:  # too wide at the least size: wrap the long lines
            label.text = _wrap(self.text, int(room_w // _char_width(size)))
        lines = label.text.split("\n")
        while label.content_height > room_h and len(lines) > 1:  # too tall: cut, with "..."
            lines = lines[:max(1, int(len(lines) * room_h / label.content_height) - 1)]
            label.text = "\n".join(lines + ["..."])
        w, h = label.content_width, label.content_height
        label.x, label.y = round((width - w) / 2), round((height + h) / 2)
        self.panel.x, self.panel.y = label.x - pad, label.y - h - pad
        self.panel.width, self.panel.height = w + 2 * pad, h + 2 * pad
        self._fitted = key


def _char_width(size: float) -> float:
    """The width of one character of the monospace font at ``size``."""
    probe = pyglet.text.Label("M" * 20, font_name="monospace", font_size=size)
    width = probe.content_width / 20
    probe.delete()
    return width


def _wrap(text: str, columns: int) -> str:
    """Each line of text broken into lines of at most ``columns`` characters, a broken
    line's rest indented under its start (two more spaces)."""
    columns = max(columns, 8)
    out = []
    for line in text.split("\n"):
        indent = " " * min(len(line) - len(line.lstrip()) + 2, columns // 2)
        out += textwrap.wrap(line, columns, subsequent_indent=indent) or [""]
    return "\n".join(out)
