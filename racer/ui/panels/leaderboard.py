"""The leaderboard: the race order in a panel anchored at the window's top-right corner,
drawn in window px on top of the world. Its rows are :func:`racer.race.lap_times.standings`'."""

from __future__ import annotations

import pyglet
from pyglet import shapes

from racer.ui.panels.hud import TEXT
from racer.ui.world.render import CAR_COLOURS, HIGHLIGHT
from racer.ui.world.worldtext import TextClock, set_text

FONT_SIZE = 10.0
"""Points at scale 1 (a 1280 x 720 window)."""
PANEL = (20, 24, 28, 220)
"""A little more opaque than the HUD's: the track shows through less behind the columns."""
DIM = (150, 154, 158, 255)
"""Text of a crashed car (the selected car's stays highlighted, its "x" says it crashed)."""
SELECTED_BAR = (*HIGHLIGHT[:3], 50)
"""The bar behind the selected car's row."""
COLUMNS = (("#", 4), ("car", 3), ("checkpoints", 11), ("lap", 3), ("gap", 4), ("best lap", 8))
"""Title and width (characters) of each column, right-aligned, two spaces apart."""
NAME_WIDTH = 12
"""The most characters of a driver's name shown (a race of named drivers: racer race)."""


def header(car_width: int = 3) -> str:
    """The column titles; ``car_width``: the car column's (wider for drivers' names)."""
    return "  ".join(f"{title:>{car_width if title == 'car' else width}}"
                     for title, width in COLUMNS)


HEADER = header()
MARK_AT = COLUMNS[0][1] + 2
"""Where the car column starts, characters: its colour swatch stands just before the
car's number (or name), the mark the car carries on the track."""
PAD, SWATCH = 8.0, 10.0
"""Panel margin and the side of the car's colour swatch beside each row, px at scale 1."""


def row_text(row: dict, car_width: int = 3) -> str:
    """One line of the table, its columns under header(car_width)'s: a crashed car marked
    "x" (a race's finished car "F"), the car's number (or its driver's ``name``, when the
    row has one), the gap in checkpoints behind the first row ("-" for it), the lap driven
    (1 on the first), the best lap in s."""
    best = "-" if row["best_lap"] is None else seconds(row["best_lap"])
    gap = "-" if row["rank"] == 1 else f"+{row['gap']}"
    car = row["name"][:car_width] if "name" in row else row["car"] + 1
    mark = "x" if row["crashed"] else "F" if row.get("finished") else " "
    cells = (f"{mark}{row['rank']:>3}", car,
             row["checkpoints"], row["lap"] + 1, gap, best)  # the lap it drives, from 1
    widths = [car_width if title == "car" else width for title, width in COLUMNS]
    return "  ".join(f"{cell:>{width}}" for cell, width in zip(cells, widths, strict=True))


def car_width(rows: list[dict]) -> int:
    """The car column's width for these rows: 3, or their longest name's (at most 12)."""
    return max([3] + [min(len(r["name"]), NAME_WIDTH) for r in rows if "name" in r])


def seconds(value: float | None) -> str:
    """``12.3 s``, or ``-`` for no time."""
    return "-" if value is None else f"{value:.1f} s"


class Leaderboard:
    """A header, one line a row (cars shown 1-based, as the HUD counts them, each by a
    swatch of its colour; the selected car's row highlighted, crashed cars marked "x" and
    dimmed) and a footer with the best laps of the race and of the run."""

    def __init__(self) -> None:
        self.batch = pyglet.graphics.Batch()
        self._back, self._bar_group = pyglet.graphics.Group(0), pyglet.graphics.Group(1)
        self._front = pyglet.graphics.Group(2)
        self.panel = shapes.Rectangle(0, 0, 1, 1, color=PANEL, batch=self.batch,
                                      group=self._back)
        self.bar = shapes.Rectangle(0, 0, 1, 1, color=SELECTED_BAR, batch=self.batch,
                                    group=self._bar_group)
        self.lines: list[pyglet.text.Label] = []
        """Header, rows, footer, top to bottom (a pool: unused ones hidden)."""
        self.swatches: list[shapes.BorderedRectangle] = []
        self._content: tuple = ()
        """What the labels show: texts, crashed, cars, selected, scale."""
        self._wanted: tuple = ()
        """What they are to show (laid out when the clock is due)."""
        self._seen: tuple | None = None
        """The rows, selection, scale and best laps the texts were made from."""
        self._placed: tuple = ()
        self._n_lines = 0
        self._cars: list[int] = []
        self._selected_line = -1
        self._line_height = self._text_width = 0.0
        self._scale = 1.0
        self._clock = TextClock()

    def update(self, rows: list[dict], selected: int, x_right: float, y_top: float,
               scale: float = 1.0, race_best: float | None = None,
               run_best: float | None = None) -> None:
        """Show ``rows`` (standings' dicts, in order), car ``selected`` highlighted, the
        panel's top-right corner at window px (x_right, y_top), text ``scale`` times its
        size at 1280 x 720. Relays out the text only when it changed (and writes its text
        only when the rows did: a car passed a checkpoint, crashed, finished a lap)."""
        seen = (rows, selected, scale, race_best, run_best)
        if seen != self._seen:
            self._seen = seen
            width = car_width(rows)
            texts = [header(width), *(row_text(r, width) for r in rows),
                     f"best lap: race {seconds(race_best)}, run {seconds(run_best)}"]
            self._wanted = (tuple(texts), tuple(bool(r["crashed"]) for r in rows),
                            tuple(int(r["car"]) for r in rows), selected, scale)
        content = self._wanted
        if content != self._content:
            now = (self._content[3:] != content[3:]  # another car selected, another size,
                   or len(self._content[:1] and self._content[0]) != len(content[0]))  # rows
            if self._clock.due(now):  # 10 a second at most
                texts, crashed, cars = content[0], content[1], list(content[2])
                self._relayout(list(texts), crashed, cars, selected, scale)
                self._content, self._placed = content, ()
        if self._placed != (x_right, y_top):
            self._place(x_right, y_top)
            self._placed = (x_right, y_top)

    @property
    def cars(self) -> list[int]:
        """The car of each row as last laid out (the text is relaid 10 times a second at
        most, so it may trail the standings by a frame or a few)."""
        return list(self._cars)

    def _relayout(self, texts: list[str], crashed: tuple[bool, ...], cars: list[int],
                  selected: int, scale: float) -> None:
        while len(self.lines) < len(texts):
            self.lines.append(pyglet.text.Label(
                "", font_name="monospace", font_size=FONT_SIZE, anchor_y="top", color=TEXT,
                batch=self.batch, group=self._front))
        while len(self.swatches) < len(cars):
            self.swatches.append(shapes.BorderedRectangle(  # the border shows the black car
                0, 0, 1, 1, color=(255, 255, 255), border_color=(170, 174, 180),
                batch=self.batch, group=self._front))
        self._selected_line = -1
        for i, label in enumerate(self.lines):
            label.visible = i < len(texts)
            if i >= len(texts):
                continue
            row = i - 1 if 0 < i < len(texts) - 1 else None
            colour = TEXT
            if row is not None and cars[row] == selected:
                colour, self._selected_line = HIGHLIGHT, i
            elif row is not None and crashed[row]:
                colour = DIM
            if label.font_size != FONT_SIZE * scale:
                label.font_size = FONT_SIZE * scale
            set_text(label, texts[i])  # monospace: a row's new figures in place
            if tuple(label.color) != tuple(colour):
                label.color = colour
        for i, swatch in enumerate(self.swatches):
            swatch.visible = i < len(cars)
            if i < len(cars):
                r, g, b = CAR_COLOURS[cars[i] % len(CAR_COLOURS)][:3]
                swatch.color = (r, g, b, 110 if crashed[i] else 255)
        self.bar.visible = self._selected_line >= 0
        self._n_lines, self._cars, self._scale = len(texts), cars, scale
        self._line_height = 1.45 * FONT_SIZE * scale * 96.0 / 72.0
        self._text_width = max(label.content_width for label in self.lines[:len(texts)])

    def _place(self, x_right: float, y_top: float) -> None:
        s, step = self._scale, self._line_height
        pad, side = PAD * s, SWATCH * s
        width = self._text_width + 3 * pad
        self.panel.width, self.panel.height = width, self.height
        self.panel.position = (x_right - width, y_top - self.height)
        left = x_right - 1.5 * pad - self._text_width
        for i, label in enumerate(self.lines[:self._n_lines]):
            gap = pad if i < self._n_lines - 1 else 1.5 * pad  # the footer stands apart
            # whole px: at a fraction of one, a thin glyph (a "-") can fall between rows
            label.position = (round(left), round(y_top - gap - i * step), 0.0)
        header = self.lines[0]
        char = header.content_width / max(1, len(header.text))  # monospace: one a column
        for i, swatch in enumerate(self.swatches[:len(self._cars)]):
            # the car's mark, as on the car: its colour just before its number
            text = self.lines[i + 1].text
            first = len(text) - len(text[MARK_AT:].lstrip(" ")) if MARK_AT < len(text) else 0
            swatch.width = swatch.height = side
            swatch.position = (left + first * char - side - 0.25 * char,
                               y_top - pad - (i + 1.5) * step - side / 2)
        if self._selected_line >= 0:
            self.bar.width, self.bar.height = width - pad, step
            self.bar.position = (x_right - width + pad / 2,
                                 y_top - pad - (self._selected_line + 1) * step + 0.2 * step)

    @property
    def height(self) -> float:
        """The panel's height, window px (stack other panels below it)."""
        return self._n_lines * self._line_height + 2.5 * PAD * self._scale

    def draw(self) -> None:
        """Draw the panel."""
        self.batch.draw()

    def delete(self) -> None:
        """Free the shapes and labels (draws nothing afterwards)."""
        for item in [self.panel, self.bar, *self.lines, *self.swatches]:
            item.delete()
        self.lines, self.swatches = [], []
        self.batch = pyglet.graphics.Batch()
