"""The HUD's live chart: max and mean score per generation (episode, race), their 10-point
moving averages and the validation means, on axes with round-numbered ticks, a legend and
the last row's values. Drawn in window px (y up) into a box whose bottom-left corner and
size the caller gives; every size (fonts, margins, line widths) is multiplied by ``scale``
(1.0 at 1280 x 720, where the box is about 300 x 150 px).

The x axis counts rows as the HUD does: row ``index`` 0 is "generation 1".
"""

from __future__ import annotations

import math

import pyglet
from pyglet import shapes

from racer.training.history import WINDOW, moving_average
from racer.ui.panels.layout import readable

MAX_POINTS = 200  # rows shown: the newest ones
PANEL = (20, 24, 28, 190)
TEXT = (235, 238, 240, 255)
DIM = (160, 168, 176, 255)  # axis labels, tick labels
AXIS = (190, 196, 202, 255)
GRID = (190, 196, 202, 40)
MAX_COLOUR = (90, 170, 255, 255)
MEAN_COLOUR = (255, 170, 60, 255)
VAL_COLOUR = (110, 215, 120, 255)
RAW_ALPHA = 120  # the per-row lines, under their opaque moving averages
_MANTISSAS = (1.0, 2.0, 2.5, 5.0, 10.0)


def nice_ticks(low: float, high: float, count: int = 4, integer: bool = False) -> list[float]:
    """Evenly spaced round ticks that cover [low, high]: the step is 1, 2, 2.5 or 5 x 10^k,
    the smallest such step that makes at most ``count`` intervals of the range; the first
    tick is <= low and the last >= high, each less than one step outside. ``integer``: the
    step is a whole number (at least 1, never 2.5), for counts of rows. ``low == high`` is treated
    as the range low - 0.5 .. high + 0.5."""
    if not (math.isfinite(low) and math.isfinite(high)) or high < low or count < 1:
        raise ValueError(f"nice_ticks: need finite low <= high and count >= 1, "
                         f"got {low}, {high}, {count}")
    if high == low:
        low, high = low - 0.5, high + 0.5
    raw = (high - low) / count
    exponent = math.floor(math.log10(raw))
    for mantissa in _MANTISSAS:
        if mantissa * 10.0**exponent >= raw * (1 - 1e-12) and not (
                integer and mantissa == 2.5 and exponent < 1):  # 2.5 no, 25 yes
            break
    if mantissa == 10.0:
        mantissa, exponent = 1.0, exponent + 1
    if integer and exponent < 0:
        mantissa, exponent = 1.0, 0
    step = mantissa * 10.0**exponent
    first = math.floor(low / step + 1e-9)  # the 1e-9: 0.3 / 0.1 is 2.9999999999999996
    last = math.ceil(high / step - 1e-9)
    # k * mantissa is exact; dividing by 10^-e rather than multiplying by 10^e keeps 0.3 as 0.3
    if exponent >= 0:
        return [k * mantissa * 10.0**exponent for k in range(first, last + 1)]
    return [k * mantissa / 10.0**-exponent for k in range(first, last + 1)]


def tick_text(value: float) -> str:
    """A tick's label: "20", "2.5", "0.25"."""
    return f"{value:.6g}"


def value_text(value: float) -> str:
    """A score in the readout: integers as such, the rest with one decimal."""
    return f"{value:g}" if float(value).is_integer() else f"{value:.1f}"


def _validation(row: dict) -> float | None:
    value = row.get("val_mean")
    return float(value) if value is not None and math.isfinite(value) else None


def _row_key(row: dict) -> tuple:
    return row["index"], row["max"], row["mean"], _validation(row)  # NaN != NaN: normalise


class LiveChart:
    """The chart; ``update`` every frame, ``draw`` after it. Its shapes go into ``batch``
    (or a batch of its own) in groups of order 0 (panel) to 4 (text)."""

    def __init__(self, batch: pyglet.graphics.Batch | None = None) -> None:
        self._own_batch = batch is None
        self.batch = batch if batch is not None else pyglet.graphics.Batch()
        self._groups = [pyglet.graphics.Group(order) for order in range(5)]
        self._items: list = []  # every shape and label of the current picture
        self._key: tuple | None = None
        self.rebuilds = 0
        """How often the picture was rebuilt (tests check that an unchanged frame is free)."""
        self.panel: shapes.Rectangle | None = None
        self.x_axis: shapes.Line | None = None
        self.y_axis: shapes.Line | None = None
        self.x_ticks: list[pyglet.text.Label] = []
        self.y_ticks: list[pyglet.text.Label] = []
        self.legend: list[pyglet.text.Label] = []
        self.readout: pyglet.text.Label | None = None
        self.series: dict[str, list[tuple[float, float]]] = {}
        """Each drawn series' points in window px: max, mean, max_avg, mean_avg, val."""

    def update(self, rows: list[dict], unit: str, x: float, y: float, width: float,
               height: float, scale: float = 1.0) -> None:
        """Show ``rows`` (history rows: "index" 0-based, "max", "mean", maybe "val_mean",
        None or NaN where the row was not validated) with ``unit`` ("generation", "episode",
        "race") on the x axis, in the box of ``width`` x ``height`` px whose bottom-left
        corner is (``x``, ``y``). Rebuilds only when the rows' count, the last row or the
        box, scale or unit changed; otherwise it costs a tuple comparison. Rows are taken
        as append-only, as History's are: an older row that changes in place goes unseen."""
        key = (len(rows), _row_key(rows[-1]) if rows else None,
               rows[-MAX_POINTS]["index"] if len(rows) >= MAX_POINTS else None,
               unit, x, y, width, height, scale)
        if key == self._key:
            return
        self._key = key
        self.rebuilds += 1
        self._clear()
        self._build(rows, unit, x, y, width, height, scale)

    def draw(self) -> None:
        """Draw the chart's own batch; with a shared batch its owner draws it."""
        if self._own_batch:
            self.batch.draw()

    def delete(self) -> None:
        self._clear()
        self._key = None

    # -- building ------------------------------------------------------------------------

    def _clear(self) -> None:
        for item in self._items:
            item.delete()
        self._items = []
        self.x_ticks, self.y_ticks, self.legend, self.series = [], [], [], {}
        self.panel = self.x_axis = self.y_axis = self.readout = None

    def _label(self, text: str, x: float, y: float, size: float, color=TEXT,
               **kwargs) -> pyglet.text.Label:
        label = pyglet.text.Label(text, x=x, y=y, font_size=readable(size), color=color,
                                  batch=self.batch, group=self._groups[4], **kwargs)
        self._items.append(label)
        return label

    def _line(self, ax: float, ay: float, bx: float, by: float, thickness: float, color,
              order: int = 1) -> shapes.Line:
        line = shapes.Line(ax, ay, bx, by, thickness=thickness, color=color,
                           batch=self.batch, group=self._groups[order])
        self._items.append(line)
        return line

    def _dot(self, x: float, y: float, radius: float, color) -> None:
        self._items.append(shapes.Circle(x, y, radius, segments=12, color=color,
                                         batch=self.batch, group=self._groups[3]))

    def _polyline(self, points: list[tuple[float, float]], thickness: float, color,
                  order: int) -> None:
        if len(points) >= 2:
            self._items.append(shapes.MultiLine(*points, thickness=thickness, color=color,
                                                batch=self.batch, group=self._groups[order]))

    def _build(self, rows: list[dict], unit: str, x: float, y: float, width: float,
               height: float, s: float) -> None:
        tick_pt, text_pt = 7.0 * s, 8.0 * s
        tick_h, text_h = tick_pt * 4 / 3 * 1.25, text_pt * 4 / 3 * 1.3  # px per text row
        pad, gap, tick_len = 6 * s, 3 * s, 3 * s
        thin = max(1.0, s)
        self.panel = shapes.Rectangle(x, y, width, height, color=PANEL, batch=self.batch,
                                      group=self._groups[0])
        self._items.append(self.panel)
        shown = rows[-MAX_POINTS:]
        # the readout and the legend, top down
        top = y + height - pad
        self.readout = self._label(self._readout_text(rows, unit, width - 2 * pad, text_pt),
                                   x + pad, top, text_pt, anchor_y="top")
        has_val = any(_validation(r) is not None for r in rows)
        self._build_legend(x + pad, top - text_h - text_h / 2, text_pt, s, has_val)
        plot_top = top - 2 * text_h - tick_h / 2  # room for the top tick's label
        plot_bottom = y + pad / 2 + 2 * tick_h + tick_len
        # y: from 0 (or below, for negative scores) to a round number over the top score
        values = [r[k] for r in shown for k in ("max", "mean")]
        values += [v for v in map(_validation, shown) if v is not None]
        low = min([0.0, *values])
        high = max(values, default=low)
        high = high if high > low else low + 1
        count = max(2, min(4, int((plot_top - plot_bottom) / (1.6 * tick_h))))
        y_ticks = nice_ticks(low, high, count, integer=high - low >= 1)  # no "0.5 checkpoints"
        self.y_ticks = [self._label(tick_text(t), 0, 0, tick_pt, DIM, anchor_x="right",
                                    anchor_y="center") for t in y_ticks]
        label_w = max(label.content_width for label in self.y_ticks)
        y_name = self._label("checkpoints", x + pad / 2 + tick_h / 2, (plot_top + plot_bottom) / 2,
                             tick_pt, DIM, anchor_x="center", anchor_y="center", rotation=-90)
        plot_left = y_name.x + tick_h / 2 + gap + label_w + gap + tick_len
        # x: the rows' numbers as the HUD writes them, index + 1
        numbers = [r["index"] + 1 for r in shown] or [1]
        x_low, x_high = numbers[0], numbers[-1]
        if x_low == x_high:
            x_low, x_high = x_low - 0.5, x_high + 0.5
        x_ticks = [t for t in nice_ticks(x_low, x_high, 4, integer=True)
                   if x_low - 1e-9 <= t <= x_high + 1e-9]
        right_w = len(tick_text(x_ticks[-1])) * tick_pt * 0.4  # half the last label's width
        plot_right = x + width - max(pad, right_w + 2 * s)
        inset = 3 * s  # keeps the first and last points off the axes
        plot_w, plot_h = plot_right - plot_left, plot_top - plot_bottom

        def px(v: float) -> float:
            return plot_left + inset + (v - x_low) / (x_high - x_low) * (plot_w - 2 * inset)

        def py(v: float) -> float:
            return plot_bottom + (v - y_ticks[0]) / (y_ticks[-1] - y_ticks[0]) * plot_h

        for t, label in zip(y_ticks, self.y_ticks, strict=True):
            label.x, label.y = plot_left - tick_len - gap, py(t)
            self._line(plot_left - tick_len, py(t), plot_left, py(t), thin, AXIS)
            if t != y_ticks[0]:
                self._line(plot_left, py(t), plot_right, py(t), thin, GRID)
        for t in x_ticks if shown else []:
            self._line(px(t), plot_bottom - tick_len, px(t), plot_bottom, thin, AXIS)
            self.x_ticks.append(self._label(tick_text(t), px(t), plot_bottom - tick_len - s,
                                            tick_pt, DIM, anchor_x="center", anchor_y="top"))
        self._label(unit, (plot_left + plot_right) / 2, y + pad / 2, tick_pt, DIM,
                    anchor_x="center", anchor_y="bottom")
        self.x_axis = self._line(plot_left, plot_bottom, plot_right, plot_bottom, thin, AXIS, 2)
        self.y_axis = self._line(plot_left, plot_bottom, plot_left, plot_top, thin, AXIS, 2)
        if not shown:
            self._label(f"waiting for the first {unit}", (plot_left + plot_right) / 2,
                        (plot_top + plot_bottom) / 2, text_pt, DIM, anchor_x="center",
                        anchor_y="center")
            return
        self._build_series(rows, shown, px, py, s)

    def _build_series(self, rows: list[dict], shown: list[dict], px, py, s: float) -> None:
        xs = [px(r["index"] + 1) for r in shown]
        context = rows[-(len(shown) + WINDOW - 1):]  # so that the first average is a full one
        for name, colour in (("max", MAX_COLOUR), ("mean", MEAN_COLOUR)):
            raw = [float(r[name]) for r in context]
            average = moving_average(raw, WINDOW)[-len(shown):].tolist()  # pyglet: no numpy
            self.series[name] = [(a, py(v)) for a, v in zip(xs, raw[-len(shown):], strict=True)]
            self.series[f"{name}_avg"] = [(a, py(v)) for a, v in zip(xs, average, strict=True)]
            self._polyline(self.series[name], max(1.0, s), (*colour[:3], RAW_ALPHA), 2)
            self._polyline(self.series[f"{name}_avg"], 2 * s, colour, 3)
            if len(shown) == 1:  # a lone row has no line: mark its point
                self._dot(*self.series[name][0], 3 * s, colour)
        val = [(a, _validation(r)) for a, r in zip(xs, shown, strict=True)]
        self.series["val"] = [(a, py(v)) for a, v in val if v is not None]
        self._polyline(self.series["val"], 1.5 * s, VAL_COLOUR, 3)
        for point in self.series["val"]:
            self._dot(*point, 2 * s, VAL_COLOUR)

    def _build_legend(self, left: float, middle: float, size: float, s: float,
                      has_val: bool) -> None:
        """Thin swatches for the per-row series, a thick one for "their moving averages"."""
        entries = [("max", MAX_COLOUR, max(1.5, 1.5 * s)), ("mean", MEAN_COLOUR, max(1.5, 1.5 * s)),
                   (f"{WINDOW}-pt avg", TEXT, 2.5 * s)]
        if has_val:
            entries.append(("val", VAL_COLOUR, 1.5 * s))
        swatch = 12 * s
        for text, colour, thickness in entries:
            self._line(left, middle, left + swatch, middle, thickness, colour, 3)
            if text == "val":
                self._dot(left + swatch / 2, middle, 2 * s, colour)
            label = self._label(text, left + swatch + 3 * s, middle, size, DIM,
                                anchor_y="center")
            self.legend.append(label)
            left += swatch + 3 * s + label.content_width + 8 * s

    @staticmethod
    def _readout_text(rows: list[dict], unit: str, room: float, size: float) -> str:
        """The last row's max and mean and the last validation, prefixed by the row's
        number where that fits in ``room`` px."""
        if not rows:
            return "no rows yet"
        last = rows[-1]
        text = f"max {value_text(last['max'])}  mean {value_text(last['mean'])}"
        val = next((v for v in map(_validation, reversed(rows)) if v is not None), None)
        if val is not None:
            text += f"  val {value_text(val)}"
        long = f"{unit} {last['index'] + 1}:  {text}"
        return long if len(long) * size * 0.78 <= room else text  # ~0.78 pt per char (DejaVu)
