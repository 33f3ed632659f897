"""The desktop app's shell: one pyglet window, its pages, the fixed-step loop.

The window shows one page at a time (racer/ui/pages/): the picker of brains, a running
session or race, or the track editor. ``App.show`` swaps them on the window's event
stack: the page shown before is removed (``window.remove_handlers``), the new one pushed
(``window.push_handlers``), above the KeyStateHandler that the keyboard's car reads, so
each page's keys and clicks live with the page. The shell keeps what the pages share: the
options it was started with, the training runs kept for the picker, the overlay (help,
plots, results) and the keyboard.

The simulation runs at a fixed 40 ticks per simulated second, decoupled from drawing
(racer/ui/pace.py: each frame runs the ticks due at the chosen speed, within a frame's time
budget); the window holds no simulation or learning logic of its own. Going back to the
picker keeps a training run (pick it again: it resumes where it was) and saves it into its
own run directory (racer/ui/runs.py); closing the window saves every run kept.

Import this module only after ``pyglet.options["headless"]`` is set (``racer.ui.launch``
does it).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import pyglet
from pyglet.math import Mat4
from pyglet.window import key

from racer.agents import registry
from racer.errors import RacerError
from racer.track import Track
from racer.ui.display import gl_config
from racer.ui.keys import KEYMAP, help_text, keys_markdown
from racer.ui.options import AppOptions, RaceSetup
from racer.ui.pace import SPEEDS, TICK
from racer.ui.pages import Page
from racer.ui.pages.editor import EditorPage
from racer.ui.pages.picker import Pick, PickerPage
from racer.ui.pages.race import RacePage
from racer.ui.panels.layout import MIN_HEIGHT, MIN_SCALE, MIN_WIDTH
from racer.ui.panels.overlay import Overlay, ui_scale
from racer.ui.runs import WindowRun, new_run
from racer.ui.world.render import ASSETS, load_image

__all__ = ["App", "AppOptions", "KEYMAP", "RaceSetup", "SPEEDS", "help_text", "keys_markdown"]

INPUT_EVENTS = frozenset({"on_key_press", "on_mouse_press", "on_mouse_release",
                          "on_mouse_drag", "on_mouse_scroll"})
"""The events after which a page that is not animated is drawn again."""


class App(pyglet.window.Window):
    """The window. ``page`` is the page showing: ``picker``, ``race`` or ``editor`` (made
    when first opened; its draft is kept when left). ``kept``: the training runs left for
    the picker, by brain name, each to resume where it was."""

    def __init__(self, options: AppOptions, visible: bool = True) -> None:
        super().__init__(max(options.width, MIN_WIDTH), max(options.height, MIN_HEIGHT),
                         caption="racer", resizable=True, visible=visible, vsync=False,
                         config=gl_config(options.antialias))
        self.set_minimum_size(MIN_WIDTH, MIN_HEIGHT)  # the panels' least room (layout.py)
        self.options = options
        pyglet.gl.glClearColor(0.11, 0.13, 0.15, 1.0)
        if (ASSETS / "icon.png").is_file():
            self.set_icon(load_image("icon.png"))
        self.keys = key.KeyStateHandler()
        """The keys held now (what Drive yourself's car reads), at the stack's bottom."""
        self.push_handlers(self.keys)
        self.overlay = Overlay()
        self.kept: dict[str, WindowRun] = {}
        self.picker = PickerPage(self)
        self.race = RacePage(self)
        self.editor: EditorPage | None = None
        self.page: Page = self.picker
        self.push_handlers(self.picker)
        self._dirty = True
        if options.brain is not None:
            self.start(options.brain)

    # ------------------------------------------------------------------ pages

    def show(self, page: Page) -> None:
        """Make ``page`` the one drawn and handed the window's events (the overlay of the
        page before is hidden)."""
        self.overlay.hide()
        self._dirty = True
        if page is self.page:
            return
        self.remove_handlers(self.page)
        self.page = page
        self.push_handlers(page)

    def start(self, choice: str | Pick) -> None:
        """Race a brain of the registry: a name or the picker's Pick (its model and
        settings). A kept run of that brain resumes unless the pick changes its settings;
        a run that cannot be built leaves the picker showing, saying why."""
        pick = choice if isinstance(choice, Pick) else Pick(choice)
        kind = registry.kind(pick.brain)
        kept = self.kept.pop(kind.name, None)
        self.picker.paused.pop(kind.name, None)
        if kept is not None and not pick.overrides:
            self.show(self.race)
            self.race.begin(kept)
            self.race.say(f"resumed at {kind.unit} {kept.session.index + 1}")
            return
        try:
            run = new_run(self.options, kind.name, self.read_driving_keys, pick.model,
                          pick.overrides, self.picker.race_models())
        except RacerError as error:
            self.picker.message = str(error)
            self.show(self.picker)
            return
        self.show(self.race)
        self.race.begin(run)
        if run.model is not None:
            self.race.say(f"watching {run.model}", seconds=6.0)

    def back_to_picker(self) -> None:
        """From the race to the picker. A run that learns is kept, to resume, and saved
        (once a generation or episode has finished) into its own run directory."""
        run = self.race.leave()
        self.picker.message = ""
        if run.learning:
            kind = run.kind
            self.kept[kind.name] = run
            saved = run.save()
            where = f"; saved in {run.run_dir}" if saved else ""
            self.picker.paused[kind.name] = f"{kind.unit} {run.session.index + 1}, paused{where}"
            self.picker.message = (f"{kind.title} kept at {kind.unit} {run.session.index + 1}"
                                   f"{where}: pick it again to resume")
        self.show(self.picker)
        self.picker.refresh_runs()

    def open_editor(self, track: Track | None) -> None:
        """The track editor on ``track`` (None: the draft kept, or an empty grid); from a
        race, the run is left as Esc leaves it."""
        if self.page is self.race:
            self.back_to_picker()
        if self.editor is None:
            self.editor = EditorPage(self, track)
        elif track is not None:
            self.editor.open(track)
        self.show(self.editor)

    def toggle_help(self) -> None:
        """F1 on any page: the keys' help (KEYMAP's), or hide it."""
        if self.overlay.visible == "help":
            self.overlay.hide()
        else:
            self.overlay.show_text("help", help_text())

    def read_driving_keys(self) -> tuple[float, float]:
        """(steer, throttle) from the arrow keys held: what a car you drive reads."""
        steer = float(self.keys[key.LEFT]) - float(self.keys[key.RIGHT])
        return steer, float(self.keys[key.UP])

    def on_close(self) -> None:
        """Save every run that learns, the current one and those kept, each into its own
        run directory, then close."""
        if self.page is self.race:
            self.back_to_picker()
        for run in self.kept.values():
            if run.run_dir is None:  # (one saved when it was left has nothing new)
                run.save()
        super().on_close()

    # ------------------------------------------------------------------ the loop

    def update(self, dt: float) -> None:
        """One frame's work of the page showing (a race: the ticks due, the camera)."""
        self.page.update(dt)

    def draw(self, dt: float) -> None:
        """The event loop's redraw: a race every frame after its ticks, another page only
        when something changed (so an idle picker costs nothing)."""
        self.update(dt)
        if not self.page.animated and not self._dirty and not self.overlay.visible:
            return
        self._dirty = False
        super().draw(dt)

    def dispatch_event(self, event_type: str, *args):
        if event_type in INPUT_EVENTS:
            self._dirty = True  # whichever page takes it, it may change what shows
        return super().dispatch_event(event_type, *args)

    # ------------------------------------------------------------------ drawing

    @property
    def ui_scale(self) -> float:
        """Text, panel and world scale: 1 at 1280 x 720, with the window's size
        (overlay.ui_scale; never under layout.MIN_SCALE, where text stays readable) and the
        screen's pixel ratio (HiDPI)."""
        return max(MIN_SCALE, ui_scale(self.width, self.height)) * self.get_pixel_ratio()

    def on_draw(self) -> None:
        """The page showing, then the overlay on top, both in window px."""
        self.clear()
        width, height, scale = self.width, self.height, self.ui_scale
        self.view = Mat4()
        self.page.draw(width, height, scale)
        self.view = Mat4()
        self.overlay.draw(width, height, scale)

    def on_resize(self, width: int, height: int):
        self._dirty = True
        return super().on_resize(width, height)

    def on_expose(self) -> None:
        self._dirty = True

    def on_key_press(self, symbol: int, modifiers: int):
        """Keys no page took do nothing (not pyglet's default: Esc would close)."""
        return None

    # ------------------------------------------------------------------ headless

    def run_frames(self, ticks: int | None = None, frames: int | None = None,
                   fps: float = 60.0, on_frame: Callable[[], None] | None = None,
                   real_time: bool = False) -> dict:
        """Drive the window without an event loop: frames of 1/fps simulated seconds until
        the race has run ``ticks`` ticks or ``frames`` frames; returns what it measured.
        real_time: frames as the event loop runs them instead, at most fps a wall second,
        each of the wall time since the last (so --speed 1 is the wall clock's)."""
        dt, race = 1.0 / fps, self.race
        start, count = time.perf_counter(), 0
        last = start - dt
        while (ticks is None or race.ticks_run < ticks) and (frames is None or count < frames):
            self.dispatch_events()  # the queued input events, as the event loop would
            if real_time:
                time.sleep(max(0.0, last + 1.0 / fps - time.perf_counter()))
                now = time.perf_counter()
                dt, last = now - last, now
            self.update(dt)
            self.switch_to()
            self.on_draw()
            self.flip()
            if on_frame is not None:
                on_frame()
            count += 1
            if (self.page is not race or race.waiting) and ticks is not None \
                    and frames is None:
                break  # the picker does not tick, nor a race that waits for a key
        pyglet.gl.glFinish()
        wall = time.perf_counter() - start
        result = {"frames": count, "ticks": race.ticks_run, "wall_s": round(wall, 3),
                  "frames_per_s": round(count / wall, 1) if wall else 0.0,
                  "real_time_factor": round(race.ticks_run * TICK / wall, 1) if wall else 0.0}
        if race.run is not None:
            result["races"] = list(race.session.races)
        return result

    def screenshot(self, path: str | Path) -> None:
        self.switch_to()
        self.on_draw()
        pyglet.image.get_buffer_manager().get_color_buffer().save(str(path))
