"""The heads-up display: what the run is doing, in words and units, in the window's
top-left corner, and the message line at the bottom. Drawn in window px, on top of the
world; its text scales with the window (``scale``, 1.0 at 1280 x 720)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyglet
from pyglet import shapes

from racer.car.score import laps
from racer.ui.panels.layout import readable
from racer.ui.world.worldtext import set_text
from racer.world import TICKS_PER_SECOND

PANEL = (20, 24, 28, 190)
TEXT = (235, 238, 240, 255)
FONT_SIZE, WIDTH = 10.5, 450
LINES_PER_FRAME = 2
"""The most changed lines laid out again in one frame (a line's relayout costs about a
millisecond on a software renderer; the rest follow in the next frames). Lines whose
digits alone changed are set in place at once (worldtext.set_text: 30 times cheaper)."""
HEADLINE_SIZE = 21.0
"""The headline's points at scale 1: twice the lines'."""
HEADLINE = (255, 226, 120, 255)
INPUT_NAMES = ("left", "front-left", "front", "front-right", "right")
"""The five rays, left to right, as the debug lines name them."""


def plural(count: int, word: str) -> str:
    return f"{count} {word}" if count == 1 else f"{count} {word}s"


def race_status(title: str, unit: str, session, selected: int, speed: str, fps: float,
                paused: bool, debug: bool, run_dir: Path | None,
                model: Path | None = None, finished: np.ndarray | None = None) -> list[str]:
    """The HUD's lines for a race of ``session`` (a training.Session) of the brain called
    ``title`` whose history rows are ``unit``s; ``selected``: the car the camera follows;
    ``speed``: the speed line (asked and real); ``model``: the saved model it drives;
    ``finished``: (N,) bool, the cars that have finished a race of several drivers (parked:
    no longer alive, yet not crashed)."""
    world, brain, history = session.world, session.brain, session.history
    if finished is not None and len(finished) != world.n_cars:  # a record not yet started
        finished = None
    per_track = brain.rounds > 1
    lines = [title + ("   PAUSED (P resumes)" if paused else "")]
    if model is not None:
        lines.append(f"model {model}")
    lines.append(f"{unit} {session.index + 1}" + (
        f", track {session.round + 1} of {brain.rounds}" if per_track else ""))
    seed = world.track.seed
    lines.append(f"track seed {seed}" if seed is not None else f"track {world.track.name}")
    lines.append(f"time {world.tick / TICKS_PER_SECOND:4.1f} of "
                 f"{world.max_ticks / TICKS_PER_SECOND:.0f} s   "
                 + (f"cars alive {world.n_alive} of {world.n_cars}" if finished is None else
                    f"racing {world.n_alive}, finished {int(np.count_nonzero(finished))} "
                    f"of {world.n_cars}"))
    last = history.last
    if last is not None:
        best = float(np.nanmax(history.column(brain.best_column)))
        what = " (a car's mean a track)" if per_track else ""
        lines.append(f"best {unit} so far: max {_num(best)}{what}")
        lines.append(f"last {unit}: max {_num(last['max'])}, mean {last['mean']:.1f}")
    score = int(world.score[selected])
    k = len(world.checkpoints)
    done = finished is not None and bool(finished[selected])
    state = "FINISHED, " if done else "CRASHED, " if not world.alive[selected] else ""
    lap = (f"{plural(int(laps(score, k)), 'lap')} done" if done  # (not the lap after)
           else f"lap {int(laps(score, k)) + 1}")
    lines.append(f"car {selected + 1}: {state}{plural(score, 'checkpoint')} on this track, "
                 f"{lap}, {world.speed[selected]:.1f} px/tick")
    lines.append(f"{speed}   {fps:.0f} fps")
    lines.extend(brain.status())  # TD3, DDPG: the phase (warm-up, learning) first
    if getattr(session, "owed", 0):
        lines.append(f"updates owed by {plural(session.owed, 'ended episode')}: done in "
                     "each frame's spare time")
    if debug:
        obs = world.observe()[selected]
        lines.append("inputs: " + "  ".join(f"{n} {v:.2f}" for n, v in
                                            zip(INPUT_NAMES[:3], obs[:3], strict=True)))
        lines.append("        " + "  ".join(f"{n} {v:.2f}" for n, v in
                                            zip(INPUT_NAMES[3:], obs[3:5], strict=True))
                     + f"  speed {obs[5]:.2f} of max")
        if session.last_actions is not None:
            steer, throttle = session.last_actions[selected]
            what = getattr(brain, "action_label", "outputs")  # TD3: not the actor's output
            lines.append(f"{what}: steer {steer:+.2f} (+ left), throttle {throttle:.2f}")
    if run_dir is not None:
        lines.append(f"run dir {run_dir}")
    return lines


def _place(label: pyglet.text.Label, x: int, y: int) -> None:
    """Move ``label`` to window px (x, y) where it is not there already (a move rewrites
    every glyph's vertices: the HUD's 15 lines each frame were 2% of it)."""
    if (label.x, label.y) != (x, y):
        label.position = (x, y, 0)


def _num(value: float) -> str:
    return f"{value:g}" if isinstance(value, int) or float(value).is_integer() else f"{value:.1f}"


class Hud:
    """A big headline (``headline``: the generation and best score, for a viewer across the
    room), then a line a label: a frame relays out only the lines that changed (the
    clock's, the speed's), not the whole block (a multi-line label's wrap costs
    milliseconds)."""

    def __init__(self) -> None:
        self.batch = pyglet.graphics.Batch()
        self._back, self._front = pyglet.graphics.Group(0), pyglet.graphics.Group(1)
        self.panel = shapes.Rectangle(8, 8, WIDTH, 10, color=PANEL, batch=self.batch,
                                      group=self._back)
        self.headline = pyglet.text.Label("", font_size=HEADLINE_SIZE, weight="bold",
                                          anchor_y="top", color=HEADLINE, batch=self.batch,
                                          group=self._front)
        self.lines: list[pyglet.text.Label] = []
        """One label a line, a pool: those past the current lines are hidden."""
        self.message = pyglet.text.Label("", font_size=12, x=0, y=0, anchor_x="center",
                                         color=(255, 235, 140, 255), batch=self.batch,
                                         group=self._front)
        self._shown, self._scale, self._turn = 0, 0.0, 0

    @property
    def text(self) -> str:
        """What the HUD says, its lines joined."""
        return "\n".join(label.text for label in self.lines[:self._shown])

    @property
    def font_size(self) -> float:
        return readable(FONT_SIZE * self._scale)

    def update(self, lines: list[str], message: str, width: int, height: int,
               scale: float = 1.0, headline: str = "") -> None:
        font = readable(FONT_SIZE * scale)
        while len(self.lines) < len(lines):
            self.lines.append(pyglet.text.Label("", font_size=font, anchor_y="top",
                                                color=TEXT, batch=self.batch,
                                                group=self._front))
        rescaled, self._scale = scale != self._scale, scale
        step, pad = 1.45 * font * 96 / 72, 8 * scale
        if rescaled:
            self.headline.font_size = HEADLINE_SIZE * scale
        set_text(self.headline, headline)
        self.headline.visible = bool(headline)
        top = height - 8 - pad
        _place(self.headline, int(8 + pad), int(top))
        widest = self.headline.content_width if headline else 0.0
        changed = []  # the lines to lay out again, LINES_PER_FRAME a frame
        for i, (label, line) in enumerate(zip(self.lines, lines, strict=False)):
            if label.text == line or (label.text and not rescaled
                                      and set_text(label, line, relayout=False)):
                continue  # the same, or only its digits changed: set in place, at once
            changed.append(i)
        changed.sort(key=lambda i: (i - self._turn) % len(lines))  # round the lines in turn
        turn = set(changed[:LINES_PER_FRAME])
        if turn:
            self._turn = changed[:LINES_PER_FRAME][-1] + 1
        if headline:
            top -= 1.3 * HEADLINE_SIZE * scale * 96 / 72
        for i, label in enumerate(self.lines):
            shown = i < len(lines)
            if label.visible != shown:
                label.visible = shown
            if not shown:
                continue
            if rescaled:
                label.font_size = font
            if label.text != lines[i] and (i in turn or rescaled or not label.text):
                label.text = lines[i]  # a relayout only on a change, a few lines a frame
            _place(label, int(8 + pad), int(top - i * step))
            widest = max(widest, label.content_width)
        self._shown = len(lines)
        size = (max(WIDTH * scale, widest + 2 * pad),
                height - 8 - (top - len(lines) * step) + pad)
        if (self.panel.width, self.panel.height) != size:  # (each set rewrites its vertices)
            self.panel.width, self.panel.height = size
        if self.panel.y != height - 8 - size[1]:
            self.panel.y = height - 8 - size[1]
        if rescaled:
            self.message.font_size = readable(12 * scale)
        set_text(self.message, message)
        _place(self.message, width // 2, int(24 * scale))

    @property
    def bottom(self) -> float:
        """The panel's lowest y, window px (what may go below it)."""
        return self.panel.y

    def draw(self) -> None:
        self.batch.draw()
