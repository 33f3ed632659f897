"""The picker page: the first screen of `racer`. A card for each brain of the registry
(agents/registry.py) on the left; on the right the selected card's panel: its settings
(pages/settings.py) for a brain that races, or for "Watch a saved model" the runs found in
runs/, newest first, to choose from. The "Race what you trained" card has its settings and,
under them, the saved runs, each in or out of the race (Left / Right, or a click); the
newest three are in until you choose.

``Menu`` is the cards and the panel: their state, layout and drawing, and the input that
answers with a ``Pick`` when the user starts one: Up/Down and Enter, a number key, or a
second click on the selected card (or its panel's Start button). Tab (or Right) moves into
the panel, where Up/Down choose a row or a run and Left/Right (or a click on - / +) change
a setting. ``PickerPage`` is the Menu as a page of the window: its event handlers start
what was picked (App.start), and take the page's own keys: Esc (quits), F1 (the keys'
help) and E (the track editor).

Layout: laid out for a 1280 x 720 window at scale 1 and drawn at ``scale`` (ui_scale's by
default), smaller where the window would not hold it, so that it fits from 800 x 600 up.
"""
from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import pyglet
from pyglet import shapes
from pyglet.event import EVENT_HANDLED
from pyglet.window import key, mouse

from racer.agents import registry
from racer.config import Config
from racer.race.lineup import model_name
from racer.training.rundir import RunInfo, list_runs
from racer.ui.pages.settings import Setting, Settings, settings_for
from racer.ui.runs import RACE_MODELS

if TYPE_CHECKING:
    from racer.ui.app import App
from racer.ui.panels.overlay import ui_scale

BACKGROUND = (34, 92, 52)
CARD, CARD_SELECTED = (24, 28, 32, 220), (55, 110, 200, 240)
PANEL, CHOSEN, BUTTON = (18, 22, 26, 230), (62, 78, 98, 240), (70, 80, 92, 255)
START, START_TEXT = (235, 170, 50, 255), (25, 25, 25, 255)
TITLE, TEXT, HINT = (255, 255, 255, 255), (235, 238, 240, 255), (190, 200, 205, 255)
CHANGED, WARN = (255, 210, 110, 255), (255, 220, 120, 255)
CARD_W, CARD_H, GAP, PANEL_W, COLUMN_GAP = 510, 62, 8, 410, 24
"""Sizes in px at scale 1: the cards' column, one card, between cards, the panel."""
ROW_H, RUN_H, BUTTON_W, BUTTON_H = 38, 46, 170, 36
ENTER = (key.ENTER, key.RETURN, key.NUM_ENTER, key.SPACE)
MORE, LESS = (key.RIGHT, key.PLUS, key.EQUAL, key.NUM_ADD), (key.LEFT, key.MINUS,
                                                               key.NUM_SUBTRACT)


@dataclass(frozen=True)
class Pick:
    """What the user started in the picker."""

    brain: str
    """A registry name."""
    model: Path | None = None
    """For a brain that watches: the chosen run directory (None: no run was found)."""
    overrides: dict[str, dict[str, object]] = field(default_factory=dict)
    """The settings changed in the picker: {"evolution": {"population": 60}, "run": ...}."""


@dataclass(frozen=True)
class Hit:
    """A place that answers a click: a card, a settings row, its -/+, a run, Start."""

    what: str
    index: int
    box: tuple[float, float, float, float]
    """(left, bottom, right, top) in window px."""


class Menu:
    """The cards of ``kinds`` (the registry's brains), the settings over ``config`` and
    the runs in ``runs``. ``selected``: the highlighted card; ``focus``: "cards" or
    "panel"; ``row``: the panel's settings row; ``run``: the chosen run of ``runs``."""

    def __init__(self, kinds: Sequence[registry.BrainKind] | None = None,
                 config: Config | None = None, runs: Path = Path("runs")) -> None:
        self.kinds = list(registry.BRAINS if kinds is None else kinds)
        self.settings = Settings(config if config is not None else Config())
        self.runs_path = Path(runs)
        self.runs: list[RunInfo] = []
        self.selected, self.focus, self.row, self.run, self.first_run = 0, "cards", 0, 0, 0
        self.message = ""
        """An error line (the App's, or why a setting did not change)."""
        self.raced: set[Path] | None = None
        """The saved runs the race card lines up; None: the newest RACE_MODELS, until the
        user chooses."""
        self.paused: dict[str, str] = {}
        """{brain name: "generation 12, paused"}: the App's paused runs, shown on the card."""
        self.scale = 1.0
        """The scale of the last layout (after fitting the window)."""
        self.labels: list[tuple[str, pyglet.text.Label]] = []
        self.hits: list[Hit] = []
        self._size, self._laid_out = (1280, 720, 1.0), None
        self._drawn, self._runs_version = [], 0
        self.batch = pyglet.graphics.Batch()
        self.refresh_runs()

    # ------------------------------------------------------------------ state

    @property
    def kind(self) -> registry.BrainKind:
        return self.kinds[self.selected]

    @property
    def rows(self) -> list[Setting]:
        """The selected card's settings rows."""
        return settings_for(self.kind)

    def refresh_runs(self) -> None:
        """Rescan ``runs`` for saved models; the chosen run stays chosen while it is there."""
        chosen = self.runs[self.run].path if self.runs else None
        self.runs = list_runs(self.runs_path)
        paths = [r.path for r in self.runs]
        self.run = paths.index(chosen) if chosen in paths else 0
        if self.raced is not None:
            self.raced &= set(paths)
        self._runs_version += 1

    def race_models(self) -> list[Path]:
        """The saved runs that race, newest first: those chosen on the race card, else the
        newest RACE_MODELS."""
        if self.raced is None:
            return [r.path for r in self.runs[:RACE_MODELS]]
        return [r.path for r in self.runs if r.path in self.raced]

    def toggle_race_run(self, index: int) -> None:
        """Put saved run ``index`` of ``runs`` in the race, or take it out."""
        raced = set(self.race_models())
        raced ^= {self.runs[index].path}
        self.raced = raced
        self._runs_version += 1

    def pick(self) -> Pick:
        """What Enter starts now: the selected brain, its run or its changed settings."""
        kind = self.kind
        if kind.watches:
            return Pick(kind.name, self.runs[self.run].path if self.runs else None)
        return Pick(kind.name, overrides=self.settings.overrides(kind))

    def move(self, step: int) -> None:
        """Move the highlight ``step`` cards down (up when negative), round the ends."""
        self.selected = (self.selected + step) % len(self.kinds)
        self.focus = "cards"

    def _panel_items(self) -> int:
        if self.kind.watches:
            return len(self.runs)
        return len(self.rows) + (len(self.runs) if self.kind.races else 0)

    @property
    def race_row(self) -> int | None:
        """The race card's saved run the panel's focused row is (an index of ``runs``), or
        None on a settings row."""
        j = self.row - len(self.rows)
        return j if self.kind.races and 0 <= j < len(self.runs) else None

    def _move_in_panel(self, step: int) -> None:
        if self.kind.watches:
            self.run = _clamp(self.run + step, len(self.runs))
        else:
            self.row = _clamp(self.row + step, self._panel_items())

    def _change(self, row: int, direction: int) -> None:
        self.row = row
        self.message = self.settings.step(self.rows[row], direction)

    # ------------------------------------------------------------------ input

    def key(self, symbol: int, modifiers: int = 0) -> Pick | None:
        """A key pressed in the picker; a Pick when it starts one. Not Esc or F1."""
        in_panel = self.focus == "panel" and self._panel_items() > 0
        settings = in_panel and not self.kind.watches
        if symbol in (key.UP, key.DOWN):
            step = -1 if symbol == key.UP else 1
            self._move_in_panel(step) if in_panel else self.move(step)
        elif symbol == key.TAB or (symbol == key.RIGHT and not in_panel):
            self.focus = "cards" if in_panel or not self._panel_items() else "panel"
        elif symbol in MORE + LESS and settings and self.race_row is not None:
            self.toggle_race_run(self.race_row)
        elif symbol in MORE + LESS and settings:
            self._change(self.row, 1 if symbol in MORE else -1)
        elif symbol == key.LEFT and in_panel:
            self.focus = "cards"
        elif symbol in (key.BACKSPACE, key.DELETE) and settings and self.race_row is None:
            self.settings.reset(self.rows[self.row])
            self.message = ""
        elif symbol in ENTER:
            return self.pick()
        else:
            number = _number(symbol)
            if number is not None and number < len(self.kinds):
                self.selected, self.focus = number, "cards"
                return self.pick()
        self.row = _clamp(self.row, self._panel_items() if self.kind.races else len(self.rows))
        return None

    def click(self, x: float, y: float) -> Pick | None:
        """A left click at window point (x, y): the first on a card highlights it, a second
        starts it; on a run it chooses (a second: starts); on - / + it changes a setting;
        on Start it starts."""
        hit = next(iter(self._hits_at(x, y)), None)
        if hit is None:
            return None
        if hit.what == "start":
            return self.pick()
        if hit.what == "card":
            again = hit.index == self.selected
            self.selected, self.focus = hit.index, "cards"
            self.row = _clamp(self.row, len(self.rows))
            return self.pick() if again else None
        self.focus = "panel"
        if hit.what == "run":
            again, self.run = hit.index == self.run, hit.index
            return self.pick() if again else None
        if hit.what == "race run":
            self.row = len(self.rows) + hit.index
            self.toggle_race_run(hit.index)
            return None
        if hit.what != "row":
            self._change(hit.index, 1 if hit.what == "plus" else -1)
        self.row = hit.index
        return None

    def _hits_at(self, x: float, y: float) -> list[Hit]:
        """What lies under (x, y) in the last layout, the topmost first."""
        self._layout(*self._size)
        return [h for h in reversed(self.hits)
                if h.box[0] <= x <= h.box[2] and h.box[1] <= y <= h.box[3]]

    # ------------------------------------------------------------------ drawing

    def draw(self, width: int, height: int, scale: float | None = None) -> None:
        """Draw in a window of width x height px (``scale``: ui_scale's by default)."""
        self._layout(width, height, ui_scale(width, height) if scale is None else scale)
        self.batch.draw()

    def label_boxes(self) -> list[tuple[str, tuple[float, float, float, float]]]:
        """Every label of the last layout with text: (name, (left, bottom, right, top))."""
        return [(name, _box(label)) for name, label in self.labels if label.text]

    def _layout(self, width: int, height: int, scale: float) -> None:
        state = (width, height, scale, self.selected, self.focus, self.row, self.run,
                 self.message, tuple(self.paused.items()), tuple(self.settings.values.items()),
                 self._runs_version, int(time.time() // 20))
        if state == self._laid_out:
            return
        self._size = (width, height, scale)
        s = min(scale, 0.96 * width / (CARD_W + COLUMN_GAP + PANEL_W), 0.96 * height / 600)
        for _ in range(4):  # measured, not guessed: shrink until it fits
            need_w, need_h = self._build(width, height, s)
            over = max(need_w / (0.98 * width), need_h / (0.98 * height))
            if over <= 1:
                break
            s *= 0.98 / over
        self.scale, self._laid_out = s, state

    def _build(self, width: int, height: int, s: float) -> tuple[float, float]:
        """Make every shape and label for scale s; returns the width and height used."""
        for thing in self._drawn:
            thing.delete()
        self._drawn, self.labels, self.hits = [], [], []
        self.batch = pyglet.graphics.Batch()
        self._groups = [pyglet.graphics.Group(i) for i in range(5)]
        self._rect(0, 0, width, height, BACKGROUND, layer=0)
        card_w, card_h, gap, panel_w = CARD_W * s, CARD_H * s, GAP * s, PANEL_W * s
        total_w = card_w + COLUMN_GAP * s + panel_w
        left = (width - total_w) / 2
        title = self._label("title", "racer", 34 * s, bold=True, color=TITLE, anchor="center")
        subtitle = self._label("subtitle", "cars learn to race on random tracks  -  pick who "
                               "drives", 13 * s, color=HINT, anchor="center")
        footer = self._label("footer", self._footer_text(), 11 * s, color=HINT,
                             anchor="center", fit=total_w)
        message = self._label("message", self.message, 12 * s, color=WARN, anchor="center",
                              fit=total_w)
        line = _line_height(12 * s)
        n = len(self.kinds)
        cards_h = n * card_h + (n - 1) * gap
        used = (title.content_height + 2 * s + subtitle.content_height + 18 * s + cards_h
                + 16 * s + footer.content_height + 8 * s + line)
        top = (height + used) / 2
        _place(title, width / 2, top)
        _place(subtitle, width / 2, top - title.content_height - 2 * s)
        cards_top = top - title.content_height - 2 * s - subtitle.content_height - 18 * s
        for i, kind in enumerate(self.kinds):
            self._card(i, kind, left, cards_top - i * (card_h + gap), card_w, card_h, s)
        cards_bottom = cards_top - cards_h
        _place(footer, width / 2, cards_bottom - 16 * s)
        _place(message, width / 2, cards_bottom - 16 * s - footer.content_height - 8 * s)
        self._panel(left + card_w + COLUMN_GAP * s, cards_bottom, panel_w, cards_h, s)
        wide = max([total_w] + [lab.content_width for name, lab in self.labels
                                if name in ("title", "subtitle")])
        return wide, used

    def _card(self, i: int, kind, x: float, top: float, w: float, h: float, s: float) -> None:
        selected = i == self.selected
        self._rect(x, top - h, w, h, CARD_SELECTED if selected else CARD)
        self.hits.append(Hit("card", i, (x, top - h, x + w, top)))
        title = self._label(f"card {i} title", f"{i + 1}   {kind.title}", 15 * s, bold=True,
                            fit=w - 28 * s)
        _place(title, x + 14 * s, top - 8 * s)
        paused = self.paused.get(kind.name)
        text, color = (f"Enter resumes: {paused}", WARN) if paused else \
            (kind.description, TEXT if selected else HINT)
        note = self._label(f"card {i} text", text, 11 * s, color=color, fit=w - 58 * s)
        _place(note, x + 44 * s, top - 8 * s - title.content_height - 3 * s)

    def _panel(self, x: float, bottom: float, w: float, h: float, s: float) -> None:
        self._rect(x, bottom, w, h, PANEL)
        if self.focus == "panel" and self._panel_items() > 0:
            self._drawn.append(shapes.Box(x, bottom, w, h, thickness=max(1.0, 2 * s),
                                          color=CARD_SELECTED, batch=self.batch,
                                          group=self._groups[3]))
        kind, top = self.kind, bottom + h
        heading = self._label("panel heading", "Ag", 14 * s, bold=True)
        _place(heading, x + 16 * s, top - 12 * s)
        first = top - 12 * s - heading.content_height - 10 * s
        button_top = bottom + 14 * s + BUTTON_H * s
        note_top = button_top + 10 * s + _line_height(10 * s)
        if kind.watches:
            note = self._runs(x, w, first, note_top + 6 * s, s, heading)
        else:
            heading.text = f"{kind.title}: settings"
            note = self._settings(x, w, first, s)
            if kind.races:
                note = self._race_runs(x, w, first - len(self.rows) * ROW_H * s,
                                       note_top + 6 * s, s) or note
        _shorten(heading, w - 32 * s)
        if note:
            _place(self._label("panel note", note, 10 * s, color=HINT, fit=w - 32 * s),
                   x + 16 * s, note_top)
        if not kind.watches or self.runs:
            bx, bw = x + w - 16 * s - BUTTON_W * s, BUTTON_W * s
            self._rect(bx, bottom + 14 * s, bw, BUTTON_H * s, START, layer=3)
            self.hits.append(Hit("start", 0, (bx, bottom + 14 * s, bx + bw, button_top)))
            resumes = kind.name in self.paused and not self.settings.overrides(kind)
            word = "Resume" if resumes else "Watch" if kind.watches else "Start"
            label = self._label("start", f"{word}  (Enter)", 12 * s, bold=True,
                                color=START_TEXT, anchor="center", fit=bw - 12 * s)
            _place(label, bx + bw / 2, button_top - (BUTTON_H * s - label.content_height) / 2)

    def _settings(self, x: float, w: float, top: float, s: float) -> str:
        """The settings rows from ``top`` down; returns the focused row's help line."""
        rows, button = self.rows, 26 * s
        for j, setting in enumerate(rows):
            row_top, row_bottom = top - j * ROW_H * s, top - (j + 1) * ROW_H * s
            if self.focus == "panel" and j == self.row:
                self._rect(x + 8 * s, row_bottom + 3 * s, w - 16 * s, ROW_H * s - 6 * s,
                           CARD_SELECTED, layer=2)
            self.hits.append(Hit("row", j, (x, row_bottom, x + w, row_top)))
            plus_x = x + w - 16 * s - button
            minus_x = plus_x - 8 * s - button
            mid = (row_top + row_bottom) / 2
            for what, bx, sign in (("minus", minus_x, "-"), ("plus", plus_x, "+")):
                self._rect(bx, mid - button / 2, button, button, BUTTON, layer=3)
                self.hits.append(Hit(what, j, (bx, mid - button / 2, bx + button,
                                               mid + button / 2)))
                mark = self._label(f"row {j} {what}", sign, 13 * s, bold=True,
                                   anchor="center")
                _place(mark, bx + button / 2, mid + mark.content_height / 2)
            changed = self.settings.changed(setting)
            value = self._label(f"row {j} value", setting.show(self.settings.value(setting)),
                                12 * s, bold=True, color=CHANGED if changed else TEXT,
                                anchor="right")
            _place(value, minus_x - 12 * s, mid + value.content_height / 2)
            name = self._label(f"row {j} name", setting.label, 12 * s,
                               fit=minus_x - 12 * s - value.content_width - 12 * s
                               - (x + 16 * s))
            _place(name, x + 16 * s, mid + name.content_height / 2)
        if self.focus == "panel" and self.row < len(rows):
            return f"{rows[self.row].label}: {rows[self.row].help}"
        return "Tab or Right: change these" if rows else "nothing to set"

    def _race_runs(self, x: float, w: float, top: float, bottom: float, s: float) -> str:
        """The race card's saved runs from ``top`` down to ``bottom``, each marked in or
        out of the race; returns the focused one's line (or "")."""
        heading = self._label("race runs heading", "Saved runs that race" if self.runs else
                              "No saved run yet: the pursuit driver and you race", 12 * s,
                              bold=True, fit=w - 32 * s)
        _place(heading, x + 16 * s, top - 10 * s)
        top -= 10 * s + heading.content_height + 6 * s
        fits = max(1, int((top - bottom) // (ROW_H * s)))
        focused = self.race_row if self.focus == "panel" else None
        first = min(max(0, (focused or 0) - fits + 1), max(len(self.runs) - fits, 0))
        raced = set(self.race_models())
        for j in range(first, min(len(self.runs), first + fits)):
            run = self.runs[j]
            row_top = top - (j - first) * ROW_H * s
            if j == focused:
                self._rect(x + 8 * s, row_top - ROW_H * s + 3 * s, w - 16 * s,
                           ROW_H * s - 6 * s, CARD_SELECTED, layer=2)
            self.hits.append(Hit("race run", j, (x, row_top - ROW_H * s, x + w, row_top)))
            mark = "[x]" if run.path in raced else "[  ]"
            name = model_name(run.path)
            label = self._label(f"race run {j}", f"{mark}  {name}   {run.path.name}", 12 * s,
                                bold=run.path in raced, fit=w - 32 * s,
                                color=TEXT if run.path in raced else HINT)
            _place(label, x + 16 * s, row_top - (ROW_H * s - label.content_height) / 2)
        if focused is not None:
            return "Left / Right or a click: in or out of the race"
        return ""

    def _runs(self, x: float, w: float, top: float, bottom: float, s: float,
              heading: pyglet.text.Label) -> str:
        """The runs list from ``top`` down to ``bottom``; returns the line under it."""
        runs = self.runs
        if not runs:
            heading.text = "No saved model yet"
            lines = (f"none found in {self.runs_path}/", "train one:  racer train --brain ea",
                     "or press S in a race to save one")
            for j, text in enumerate(lines):
                label = self._label(f"runs none {j}", text, 12 * s, color=HINT,
                                    fit=w - 32 * s)
                _place(label, x + 16 * s, top - j * 26 * s)
            return ""
        fits = max(1, int((top - bottom) // (RUN_H * s)))
        self.first_run = min(max(self.first_run, self.run - fits + 1), self.run,
                             max(len(runs) - fits, 0))
        shown = runs[self.first_run:self.first_run + fits]
        heading.text = "Saved runs, newest first" + (
            f"  ({self.first_run + 1}-{self.first_run + len(shown)} of {len(runs)})"
            if len(shown) < len(runs) else "")
        now = time.time()
        for j, run in enumerate(shown, start=self.first_run):
            row_top = top - (j - self.first_run) * RUN_H * s
            if j == self.run:
                self._rect(x + 8 * s, row_top - RUN_H * s + 3 * s, w - 16 * s,
                           RUN_H * s - 4 * s, CARD_SELECTED if self.focus == "panel" else CHOSEN,
                           layer=2)
            self.hits.append(Hit("run", j, (x, row_top - RUN_H * s, x + w, row_top)))
            name = self._label(f"run {j} name", run.path.name, 12 * s, bold=j == self.run,
                               fit=w - 32 * s)
            _place(name, x + 16 * s, row_top - 5 * s)
            done = f"{run.rows} {run.unit or 'row'}{'' if run.rows == 1 else 's'}"
            about = ", ".join((run.brain or "?", done, run.model.name, _age(now - run.mtime)))
            detail = self._label(f"run {j} detail", about, 10 * s, color=HINT, fit=w - 48 * s)
            _place(detail, x + 28 * s, row_top - 7 * s - name.content_height)
        chosen = runs[self.run]
        return f"Enter watches {chosen.model.name} of {chosen.path.name}"

    def _footer_text(self) -> str:
        kind, n = self.kind, min(len(self.kinds), 9)
        if self.focus == "panel" and self._panel_items():
            if kind.watches:
                return "Up/Down: choose a run    Enter: watch it    Tab: back to the cards"
            if kind.races:
                return ("Up/Down: a setting or a run    Left/Right: change, or in / out"
                        "    Tab: cards    Enter: start")
            return ("Up/Down: a setting    Left/Right or - +: change    Backspace: default"
                    "    Tab: cards    Enter: start")
        into = "" if not self._panel_items() else \
            "    Tab: choose a run" if kind.watches else "    Tab: settings"
        return (f"Up/Down + Enter, 1-{n} or a second click: start{into}    E: track editor"
                "    F1: keys    Esc: quit")

    def _rect(self, x: float, y: float, w: float, h: float, color, layer: int = 1) -> None:
        self._drawn.append(shapes.Rectangle(x, y, w, h, color=color, batch=self.batch,
                                            group=self._groups[layer]))

    def _label(self, name: str, text: str, size: float, bold: bool = False,
               color=TEXT, anchor: str = "left", fit: float | None = None) -> pyglet.text.Label:
        label = pyglet.text.Label(text, font_size=max(size, 1.0), weight="bold" if bold
                                  else "normal", color=color, anchor_x=anchor, anchor_y="top",
                                  batch=self.batch, group=self._groups[4])
        if fit is not None:
            _shorten(label, fit)
        self._drawn.append(label)
        self.labels.append((name, label))
        return label



class PickerPage(Menu):
    """The picker as the window's page: the Menu of the registry's brains, over the
    window's config and runs folder, whose picks ``app`` starts."""

    name, animated = "picker", False

    def __init__(self, app: App) -> None:
        super().__init__(registry.BRAINS, app.options.config, app.options.runs)
        self.app = app

    def update(self, dt: float) -> None:
        pass

    def on_key_press(self, symbol: int, modifiers: int):
        app = self.app
        if symbol == key.ESCAPE:
            if app.overlay.visible:
                app.overlay.hide()
            else:
                app.close()
        elif symbol == key.F1:
            app.toggle_help()
        elif symbol == key.E:
            app.open_editor(None)
        else:
            pick = self.key(symbol, modifiers)
            if pick is not None:
                app.start(pick)
        return EVENT_HANDLED

    def on_mouse_press(self, x: float, y: float, button: int, modifiers: int):
        if button == mouse.LEFT:
            pick = self.click(x, y)
            if pick is not None:
                self.app.start(pick)
        return EVENT_HANDLED

def _line_height(size: float) -> float:
    """The height of one line of text of font size ``size``."""
    label = pyglet.text.Label("Ag", font_size=max(size, 1.0))
    height = label.content_height
    label.delete()
    return height


def _place(label: pyglet.text.Label, x: float, top: float) -> None:
    label.x, label.y = round(x), round(top)


def _shorten(label: pyglet.text.Label, width: float) -> None:
    """Cut the label's text, with "...", to at most width px."""
    text = label.text
    if label.content_width <= width:
        return
    low, high = 0, len(text)
    while low < high:  # the longest prefix that fits with the dots
        mid = (low + high + 1) // 2
        label.text = text[:mid].rstrip() + "..."
        low, high = (mid, high) if label.content_width <= width else (low, mid - 1)
    label.text = text[:low].rstrip() + "..." if low else ""


def _box(label: pyglet.text.Label) -> tuple[float, float, float, float]:
    w, h = label.content_width, label.content_height
    left = {"left": label.x, "center": label.x - w / 2, "right": label.x - w}[label.anchor_x]
    return left, label.y - h, left + w, label.y


def _number(symbol: int) -> int | None:
    """0 for key 1 (or keypad 1) ... 8 for 9; None for other keys."""
    for first in (key._1, key.NUM_1):
        if first <= symbol <= first + 8:
            return symbol - first
    return None


def _clamp(index: int, count: int) -> int:
    """index within 0 .. count - 1 (0 when count is 0)."""
    return min(max(index, 0), max(count - 1, 0))


def _age(seconds: float) -> str:
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= size:
            return f"{int(seconds // size)} {unit} ago"
    return "just now"
