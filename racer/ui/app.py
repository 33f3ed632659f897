"""The desktop app: one pyglet window, the picker of brains, and the fixed-step loop.

The simulation runs at a fixed 40 ticks per simulated second, decoupled from drawing
(racer/ui/pace.py: each frame runs the ticks due at the chosen speed, within a frame's time
budget). The window holds no simulation or learning logic of its own: it draws the
Session's world and sends it keys (racer/ui/actions.py, bound in racer/ui/keys.py).
Going back to the picker keeps a training run (pick it again: it resumes where it was)
and saves it into its run directory; closing the window saves every run kept.

Import this module only after ``pyglet.options["headless"]`` is set (``racer.ui.launch``
does it).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pyglet
from pyglet.math import Mat4
from pyglet.window import key, mouse

from racer.agents import registry
from racer.config import Config
from racer.errors import RacerError
from racer.race.ghost import GhostRecorder
from racer.race.lap_times import LapTimes
from racer.race.lineup import lineup
from racer.race.race import RaceRecord, results_table, time_limit
from racer.training import Session
from racer.training.rundir import newest_run
from racer.ui.actions import RaceActions
from racer.ui.display import gl_config
from racer.ui.keys import KEYMAP, help_text, keys_markdown
from racer.ui.options import AppOptions, KeptRun, RaceSetup
from racer.ui.pace import SPEEDS, TICK, Pacer, speed_text
from racer.ui.pages.editor import Editor
from racer.ui.pages.picker import Menu, Pick
from racer.ui.panels.hud import race_status
from racer.ui.panels.overlay import Overlay, ui_scale
from racer.ui.panels.race_panels import RacePanels
from racer.ui.runs import new_run_dir, save_run
from racer.ui.world.camera import Camera
from racer.ui.world.render import ASSETS, load_image
from racer.ui.world.scene import RaceScene
from racer.ui.world.worldtext import TextClock

__all__ = ["App", "AppOptions", "KEYMAP", "RaceSetup", "SPEEDS", "help_text", "keys_markdown"]

DRIVING_KEYS = {key.LEFT, key.RIGHT, key.UP, key.DOWN}
"""In "Drive yourself" the arrows drive the car instead."""
RACE_MODELS = 3
"""A race from the picker: the newest saved models it lines up, besides pursuit and you."""


class App(RaceActions, pyglet.window.Window):
    """The window. ``page`` is "menu" or "race"; ``session`` drives the race of ``kind``."""

    def __init__(self, options: AppOptions, visible: bool = True) -> None:
        super().__init__(options.width, options.height, caption="racer", resizable=True,
                         visible=visible, vsync=False, config=gl_config())
        self.options = options
        pyglet.gl.glClearColor(0.11, 0.13, 0.15, 1.0)
        if (ASSETS / "icon.png").is_file():
            self.set_icon(load_image("icon.png"))
        self.keys = key.KeyStateHandler()
        self.push_handlers(self.keys)
        self.menu = Menu(registry.BRAINS, options.config, options.runs)
        self.panels = RacePanels()
        self.hud, self.chart = self.panels.hud, self.panels.chart
        self.leaderboard = self.panels.leaderboard
        self.editor: Editor | None = None
        """The track editor's page (kept when left, so its draft is there next time)."""
        self.overlay, self.camera, self.scene = Overlay(), Camera(), RaceScene()
        self.pacer = Pacer()
        self.page = "menu"
        self.kind: registry.BrainKind | None = None
        self.session: Session | None = None
        self.kept: dict[str, KeptRun] = {}
        """Training runs left for the picker, by brain name."""
        self.speed_index = SPEEDS.index(options.speed) if options.speed in SPEEDS else 1
        self.paused = self.debug = self.labels = self.training_view = False
        self.follow_leader = True
        self.selected = 0
        self.ticks_run = 0
        """Ticks simulated since the race began (what P stops)."""
        self.waiting = ""
        """Why the race waits for a key ("crashed": Drive yourself after a crash), or ""."""
        self.typing: str | None = None
        """The track seed being typed (G), or None."""
        self.message, self._message_until = "", 0.0
        self.run_dir: Path | None = None
        self.model: Path | None = None
        """The saved model the race drives, shown on screen."""
        self.lap_times = LapTimes()
        self.ghost: GhostRecorder | None = None
        self.record: RaceRecord | None = None
        """A race of several drivers: who finished, when (None for other brains)."""
        self.countdown = 0.0
        self._dirty = True
        self._status: list[str] = []
        self._status_clock, self._dirty_status = TextClock(), True
        self._rng = np.random.default_rng(options.config.run.seed)
        if options.brain is not None:
            self.start(options.brain)

    # ------------------------------------------------------------------ brains

    def start(self, choice: str | Pick) -> None:
        """Leave the picker and race a brain of the registry: a name or the picker's Pick
        (its model and settings). A kept run of that brain resumes unless the pick changes
        its settings."""
        pick = choice if isinstance(choice, Pick) else Pick(choice)
        kind = registry.kind(pick.brain)
        kept = self.kept.pop(kind.name, None)
        self.menu.paused.pop(kind.name, None)
        if kept is not None and not pick.overrides:
            self._race(kept.kind, kept.run_config, kept.session, kept.lap_times)
            self.run_dir, self.model = kept.run_dir, kept.model
            self.say(f"resumed at {kind.unit} {kept.session.index + 1}")
            return
        config = self.options.config
        for section, values in pick.overrides.items():
            config = config.with_overrides(section, **values)
        config = config.with_overrides("run", brain=kind.name)
        model = pick.model or self.options.load or newest_run(self.options.runs)
        inputs = registry.Inputs(read_keys=self._read_driving_keys, model=model,
                                 final=self.options.final)
        setup = None
        if kind.races:
            setup = self.options.race or RaceSetup(tuple(str(r.path) for r in
                                                         self.menu.runs[:RACE_MODELS]))
            config = config.with_overrides("run", max_ticks=time_limit(setup.laps))
        try:
            config.check()
            if kind.races:
                inputs = replace(inputs, lineup=lineup(
                    setup.models, setup.pursuit,
                    self._read_driving_keys if setup.human else None))
            shown = registry.model_path(model, self.options.final) if kind.watches and model \
                else None
            brain = kind.build(config, config.run.seed, inputs)
        except RacerError as error:
            self.menu.message = str(error)
            self.page = "menu"
            return
        session = Session(brain, config.run.seed, track=self.options.track,
                          max_ticks=config.run.max_ticks)
        self._race(kind, config, session, LapTimes())
        self.run_dir, self.model = None, shown
        if kind.races:
            self.record = RaceRecord(brain.names, setup.laps)
            self.lap_times = self.record.lap_times
            self.record.start(session.world)
            self.start_countdown()
        if shown is not None:
            self.say(f"watching {shown}", seconds=6.0)

    def _race(self, kind, config: Config, session: Session, lap_times: LapTimes) -> None:
        self.kind, self.run_config, self.session, self.lap_times = kind, config, session, lap_times
        self.page = "race"
        self.selected, self.follow_leader, self.ticks_run = 0, True, 0
        self.paused, self.waiting, self.typing = False, "", None
        self.record, self.countdown = None, 0.0
        self._dirty_status = True
        car = getattr(session.brain, "keyboard_car", 0) if kind.keyboard else None
        self.ghost = GhostRecorder(car) if car is not None else None
        """Records your laps and replays your best as a ghost (None: you do not drive)."""
        if not session.begun:  # (a kept run goes on in its round, its lap clocks kept)
            session.begin()
            self.race_begins()
        self.overlay.hide()
        self.pacer.reset()
        self.scene.sync(session.world)
        self.camera.jump(session.world.x[0], session.world.y[0])
        self.camera.zoom = 0.55

    def _read_driving_keys(self) -> tuple[float, float]:
        steer = float(self.keys[key.LEFT]) - float(self.keys[key.RIGHT])
        return steer, float(self.keys[key.UP])

    def back_to_menu(self) -> None:
        """To the picker. A run that learns is kept, to resume, and saved (when a generation
        or episode has finished) into its run directory."""
        kind, session = self.kind, self.session
        self.menu.message = ""
        if kind.trains and (len(session.history) or session.world.tick):
            self.kept[kind.name] = KeptRun(kind, self.run_config, session, self.run_dir,
                                           self.model, self.lap_times)
            saved = self.save() if session.brain.can_save else None
            self.kept[kind.name].run_dir = self.run_dir
            where = f"; saved in {self.run_dir}" if saved else ""
            self.menu.paused[kind.name] = f"{kind.unit} {session.index + 1}, paused{where}"
            self.menu.message = (f"{kind.title} kept at {kind.unit} {session.index + 1}"
                                 f"{where}: pick it again to resume")
        self.scene.delete()
        self.session, self.kind, self.page = None, None, "menu"
        self.overlay.hide()
        self.menu.refresh_runs()

    def on_close(self) -> None:
        """Save every run that learns, the current one and those kept, then close."""
        if self.page == "race":
            self.back_to_menu()
        for kept in self.kept.values():  # each into its own directory, none another's
            if kept.session.brain.can_save and kept.run_dir is None:
                kept.run_dir = new_run_dir(self.options.runs, kept.kind.name)
                save_run(kept.run_dir, kept.run_config, kept.session)
        super().on_close()

    # ------------------------------------------------------------------ the loop

    def update(self, dt: float) -> None:
        """One frame: the ticks due (none while paused or waiting), then the camera."""
        if self.page != "race":
            return
        if self.countdown > 0 and not self.paused:
            self._count_down(dt)
        self.pacer.frame(dt, SPEEDS[self.speed_index], self._tick,
                         paused=self.paused or bool(self.waiting) or self.countdown > 0)
        world = self.session.world
        if self.follow_leader:
            self.selected = world.leader
        self.selected %= world.n_cars
        self.camera.follow(world.x[self.selected], world.y[self.selected], dt)

    def _tick(self) -> None:
        if self.waiting:
            return
        if self.session.finishing:  # the round has ended: the brain's work on it, a slice
            self.session.tick()
            return
        if not self.session.begun:
            self.session.begin()
            self.race_begins()
        races = len(self.session.races)
        self.session.tick()
        self.ticks_run += 1
        world = self.session.world
        (self.record or self.lap_times).update(world)
        if self.ghost is not None:
            if self.ghost.update(world):
                self.say(f"a new best lap: {self.ghost.ghost.lap_s:.2f} s, your ghost now")
        if self.record is not None and self.record.over(world):
            self.waiting, self.message = "finished", ""
            self.overlay.show_text("results", "Race over\n\n" + results_table(
                self.record.results(world)) + "\n\nR: again on this track   any key: a "
                "new track   Esc: the picker")
            return
        if len(self.session.races) > races and self.kind.keyboard and not world.alive.all():
            self.waiting = "crashed"
            self.say(f"crashed after {self.session.races[-1]['max']} checkpoints: any key for "
                     "the next race, R for the same track", seconds=3600.0)

    def draw(self, dt: float) -> None:
        """The event loop's redraw: the picker only when something changed (so an idle
        picker costs nothing), a race every frame after its ticks."""
        self.update(dt)
        if self.page != "race" and not self._dirty and not self.overlay.visible:
            return
        self._dirty = False
        super().draw(dt)

    # ------------------------------------------------------------------ drawing

    @property
    def ui_scale(self) -> float:
        """Text and panel scale: 1 at 1280 x 720, with the window's size (overlay.ui_scale)
        and the screen's pixel ratio (HiDPI)."""
        return max(0.6, ui_scale(self.width, self.height)) * self.get_pixel_ratio()

    def on_draw(self) -> None:
        self.clear()
        width, height, scale = self.width, self.height, self.ui_scale
        if self.page != "race":
            self.view = Mat4()
            (self.menu if self.page == "menu" else self.editor).draw(width, height, scale)
            self.overlay.draw(width, height, scale)
            return
        world = self.session.world
        if not self.training_view:
            self.view = self.camera.view(width, height)
            ghost = self.ghost.pose(world) if self.ghost is not None else None
            self.scene.draw(world, self.selected, self.labels, self.debug, self.camera.zoom,
                            ghost)
        self.view = Mat4()
        if time.perf_counter() > self._message_until:
            self.message = ""
        if self._status_clock.due(self._dirty_status):  # words 10 times a second
            self._status, self._dirty_status = self.status_lines(), False
        self.panels.draw(self, self._status, width, height, scale)
        self.overlay.draw(width, height, scale)

    def _standings(self) -> list[dict]:
        return self.panels.standings(self)

    def status_lines(self) -> list[str]:
        speed = speed_text(SPEEDS[self.speed_index], self.pacer.real_factor)
        return race_status(self.kind.title, self.kind.unit, self.session, self.selected,
                           speed, self.fps, self.paused, self.debug, self.run_dir,
                           self.model)

    @property
    def fps(self) -> float:
        return self.pacer.fps

    def say(self, message: str, seconds: float = 4.0) -> None:
        self.message, self._message_until = message, time.perf_counter() + seconds

    def on_resize(self, width: int, height: int):
        self._dirty = True
        return super().on_resize(width, height)

    def on_expose(self) -> None:
        self._dirty = True

    # ------------------------------------------------------------------ input

    def on_key_press(self, symbol: int, modifiers: int):
        self._dirty = self._dirty_status = True
        if self.page == "menu":
            return self._menu_key(symbol, modifiers)
        if self.page == "editor":
            if symbol == key.F1:
                self.toggle_help()
            else:
                self.editor_action(self.editor.on_key_press(symbol, modifiers))
            return pyglet.event.EVENT_HANDLED
        if self.typing is not None:
            self.seed_key(symbol)
            return pyglet.event.EVENT_HANDLED
        if self.waiting == "finished" and symbol not in (key.ESCAPE, key.F1, key.R):
            self.new_track()
            return pyglet.event.EVENT_HANDLED
        if self.waiting and symbol not in (key.ESCAPE, key.F1, key.R):
            self.waiting, self.message = "", ""  # the next race begins
            return pyglet.event.EVENT_HANDLED
        if self.kind.keyboard and symbol in DRIVING_KEYS:
            return pyglet.event.EVENT_HANDLED
        for binding in KEYMAP:
            if symbol in binding.keys:
                getattr(self, binding.action)()
                return pyglet.event.EVENT_HANDLED
        return None

    def _menu_key(self, symbol: int, modifiers: int):
        if symbol == key.ESCAPE:
            if self.overlay.visible:
                self.overlay.hide()
            else:
                self.close()
        elif symbol == key.F1:
            self.toggle_help()
        elif symbol == key.E:
            self.open_editor(None)
        else:
            pick = self.menu.key(symbol, modifiers)
            if pick is not None:
                self.start(pick)
        return pyglet.event.EVENT_HANDLED

    def on_mouse_press(self, x, y, button, modifiers):
        self._dirty = True
        if self.page == "editor":
            self.editor_action(self.editor.on_mouse_press(x, y, button, modifiers))
        elif self.page == "menu" and button == mouse.LEFT:
            pick = self.menu.click(x, y)
            if pick is not None:
                self.start(pick)
        elif self.page == "race" and button == mouse.LEFT:
            point = self.panels.map_click(x, y)
            if point is not None:  # a click on the minimap: the camera goes there
                self.camera.free = True
                self.camera.jump(*point)

    def on_mouse_release(self, x, y, button, modifiers):
        if self.page == "editor":
            self._dirty = True
            self.editor.on_mouse_release(x, y)

    def on_mouse_drag(self, x, y, dx, dy, buttons, modifiers):
        self._dirty = True
        if self.page == "editor":
            self.editor.on_mouse_drag(x, y, buttons)
        elif self.page == "race" and self.panels.map_click(x - dx, y - dy) is None:
            self.camera.drag(dx, dy)

    def on_mouse_scroll(self, x, y, scroll_x, scroll_y):
        self._dirty = True
        if self.page == "race":
            self.camera.zoom_by(1.15 ** scroll_y)

    def back(self) -> None:
        if self.overlay.visible:
            self.overlay.hide()
        else:
            self.back_to_menu()

    # ------------------------------------------------------------------ headless

    def run_frames(self, ticks: int | None = None, frames: int | None = None,
                   fps: float = 60.0, on_frame: Callable[[], None] | None = None) -> dict:
        """Drive the window without an event loop: frames of 1/fps simulated seconds until
        ``ticks`` ticks or ``frames`` frames; returns what it measured."""
        dt = 1.0 / fps
        start, count = time.perf_counter(), 0
        while (ticks is None or self.ticks_run < ticks) and (frames is None or count < frames):
            self.dispatch_events()  # the queued input events, as the event loop would
            self.update(dt)
            self.switch_to()
            self.on_draw()
            self.flip()
            if on_frame is not None:
                on_frame()
            count += 1
            if (self.page != "race" or self.waiting) and ticks is not None and frames is None:
                break  # the picker does not tick, nor a race that waits for a key
        pyglet.gl.glFinish()
        wall = time.perf_counter() - start
        result = {"frames": count, "ticks": self.ticks_run, "wall_s": round(wall, 3),
                  "frames_per_s": round(count / wall, 1) if wall else 0.0,
                  "real_time_factor": round(self.ticks_run * TICK / wall, 1) if wall else 0.0}
        if self.session is not None:
            result["races"] = list(self.session.races)
        return result

    def screenshot(self, path: str | Path) -> None:
        self.switch_to()
        self.on_draw()
        pyglet.image.get_buffer_manager().get_color_buffer().save(str(path))
