"""The heads-up display: what the run is doing, in the window's corner, and a small live
chart of max and mean per generation. Drawn in window px, on top of the world."""

from __future__ import annotations

from pathlib import Path

import pyglet
from pyglet import shapes

from racer.world import TICKS_PER_SECOND

PANEL = (20, 24, 28, 190)
TEXT = (235, 238, 240, 255)
MAX_COLOUR, MEAN_COLOUR = (90, 170, 255), (255, 170, 60)
CHART_W, CHART_H, CHART_POINTS = 220, 70, 100


def race_status(title: str, unit: str, session, selected: int, speed: str, fps: float,
                paused: bool, debug: bool, run_dir: Path | None) -> list[str]:
    """The HUD's lines for a race of ``session`` (a training.Session) of the brain called
    ``title`` whose history rows are ``unit``s; ``selected``: the car the camera follows."""
    world, brain, rows = session.world, session.brain, session.history.rows
    best = max((r[brain.best_column] for r in rows), default=0)
    last = f"{_num(rows[-1]['max'])} / {rows[-1]['mean']:.1f}" if rows else "-"
    lines = [
        title + ("   PAUSED" if paused else ""),
        f"{unit} {session.index + 1}" + (f", track {session.round + 1} of {brain.rounds}"
                                         if brain.rounds > 1 else ""),
        f"time {world.tick / TICKS_PER_SECOND:4.1f} / "
        f"{world.max_ticks / TICKS_PER_SECOND:.0f} s",
        f"cars alive {world.n_alive} of {world.n_cars}",
        f"best so far {_num(best)}   last max / mean {last}",
        f"car {selected + 1}: {int(world.score[selected])} checkpoints",
        f"speed {speed}   {fps:.0f} fps",
        *brain.status(),
    ]
    if debug:
        lines.append("in  " + " ".join(f"{v:.2f}" for v in world.observe()[selected]))
        if session.last_actions is not None:
            steer, throttle = session.last_actions[selected]
            lines.append(f"out steer {steer:+.2f} throttle {throttle:.2f}")
    if run_dir is not None:
        lines.append(f"run dir {run_dir}")
    return lines


def _num(value: float) -> str:
    return f"{value:g}" if isinstance(value, int) or float(value).is_integer() else f"{value:.1f}"


class Hud:
    def __init__(self) -> None:
        self.batch = pyglet.graphics.Batch()
        back, front = pyglet.graphics.Group(0), pyglet.graphics.Group(1)
        self._front = front
        self.panel = shapes.Rectangle(8, 8, 310, 10, color=PANEL, batch=self.batch, group=back)
        self.label = pyglet.text.Label("", font_size=10, x=16, y=0, width=296, multiline=True,
                                       anchor_y="top", color=TEXT, batch=self.batch,
                                       group=front)
        self.message = pyglet.text.Label("", font_size=12, x=0, y=0, anchor_x="center",
                                         color=(255, 235, 140, 255), batch=self.batch,
                                         group=front)
        self.chart_back = shapes.Rectangle(0, 0, CHART_W, CHART_H, color=PANEL,
                                           batch=self.batch, group=back)
        self._lines: list[shapes.Line] = []
        self._chart_rows = -1
        self._text = ""

    def update(self, lines: list[str], history_rows: list[dict], message: str,
               width: int, height: int) -> None:
        text = "\n".join(lines)
        if text != self._text:  # relayout only when something changed
            self.label.text = text
            self._text = text
        self.label.y = height - 16
        self.panel.height = self.label.content_height + 16
        self.panel.y = height - 8 - self.panel.height
        self.message.text = message
        self.message.x, self.message.y = width // 2, 24
        self.chart_back.x, self.chart_back.y = width - CHART_W - 8, height - CHART_H - 8
        if len(history_rows) != self._chart_rows:
            self._draw_chart(history_rows[-CHART_POINTS:])
            self._chart_rows = len(history_rows)

    def _draw_chart(self, rows: list[dict]) -> None:
        for line in self._lines:
            line.delete()
        self._lines = []
        if len(rows) < 2:
            return
        top = max(max(r["max"] for r in rows), 1)
        x0, y0 = self.chart_back.x + 6, self.chart_back.y + 6
        w, h = CHART_W - 12, CHART_H - 12
        for key, colour in (("max", MAX_COLOUR), ("mean", MEAN_COLOUR)):
            points = [(x0 + w * i / (len(rows) - 1), y0 + h * r[key] / top)
                      for i, r in enumerate(rows)]
            for (ax, ay), (bx, by) in zip(points[:-1], points[1:], strict=True):
                self._lines.append(shapes.Line(ax, ay, bx, by, thickness=1.5, color=colour,
                                               batch=self.batch, group=self._front))

    def draw(self) -> None:
        self.batch.draw()


class Overlay:
    """A centred panel of text (the F1 help) or a picture (the H history plot)."""

    def __init__(self) -> None:
        self.batch = pyglet.graphics.Batch()
        back, front = pyglet.graphics.Group(0), pyglet.graphics.Group(1)
        self.panel = shapes.Rectangle(0, 0, 10, 10, color=(15, 18, 22, 225), batch=self.batch,
                                      group=back)
        self.label = pyglet.text.Label("", font_name="monospace", font_size=11,
                                       multiline=True, width=640, anchor_x="center",
                                       anchor_y="center", color=TEXT, batch=self.batch,
                                       group=front)
        self.image: pyglet.image.AbstractImage | None = None
        self.visible = ""
        """Which overlay shows: "" (none), "help" or "history"."""

    def show_text(self, name: str, text: str) -> None:
        self.label.text, self.image, self.visible = text, None, name

    def show_image(self, name: str, image) -> None:
        self.label.text, self.image, self.visible = "", image, name

    def hide(self) -> None:
        self.visible = ""

    def draw(self, width: int, height: int) -> None:
        if not self.visible:
            return
        if self.image is not None:
            scale = min(1.0, 0.9 * width / self.image.width, 0.9 * height / self.image.height)
            w, h = self.image.width * scale, self.image.height * scale
        else:
            w, h = self.label.content_width + 40, self.label.content_height + 40
        self.panel.x, self.panel.y = (width - w) / 2 - 10, (height - h) / 2 - 10
        self.panel.width, self.panel.height = w + 20, h + 20
        self.label.x, self.label.y = width // 2, height // 2
        self.batch.draw()
        if self.image is not None:
            self.image.blit((width - w) / 2, (height - h) / 2, width=w, height=h)
