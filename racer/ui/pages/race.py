"""The race page: a brain's run going on in the window, whether it trains (EA, TD3,
DDPG), watches a saved model, is driven by you or the pursuit driver, or is a race of
several drivers.

Each frame runs the ticks due at the chosen speed (racer/ui/pace.py) on the run's Session,
one tick at a time: the page holds no simulation or learning of its own. It draws the
world through the camera (racer/ui/world/) and the panels over it (racer/ui/panels/).
Its keys are KEYMAP's (racer/ui/keys.py): each binding names the RacePage method it
calls, so the table, the F1 help and the docs' key table cannot drift apart. The run
itself (session, config, lap clocks, run directory) is a WindowRun (racer/ui/runs.py):
the page drives one at a time, from ``begin`` until ``leave`` hands it back to the App
(which keeps a run that learns for the picker).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyglet
from pyglet.event import EVENT_HANDLED, EVENT_UNHANDLED
from pyglet.math import Mat4
from pyglet.window import key, mouse

from racer.agents.registry import BrainKind
from racer.race.ghost import GhostRecorder
from racer.race.lap_times import LapTimes
from racer.race.race import RaceRecord, lasted, results_table
from racer.track import generate_track
from racer.training import Session
from racer.ui.keys import KEYMAP
from racer.ui.pace import FRAME_BUDGET, MAX_TICKS_PER_FRAME, SPEEDS, Pacer, speed_text
from racer.ui.panels.hud import plural, race_status
from racer.ui.panels.minimap import fit_track
from racer.ui.panels.overlay import ui_scale
from racer.ui.panels.race_panels import RacePanels
from racer.ui.runs import WindowRun
from racer.ui.world.camera import Camera
from racer.ui.world.render import FLAG_RADII
from racer.ui.world.scene import RaceScene
from racer.ui.world.worldtext import TextClock
from racer.world import TICKS_PER_SECOND

if TYPE_CHECKING:
    from racer.ui.app import App

DRIVING_KEYS = {key.LEFT, key.RIGHT, key.UP, key.DOWN}
"""Where you drive a car (Drive yourself, a race you are in) the arrows drive it instead
of choosing cars: they go on down to the window's KeyStateHandler, which the car reads,
and the camera stays on your car."""
WAITING_KEYS = {key.ESCAPE, key.F1, key.R}
"""The keys that keep their KEYMAP meaning while a race waits for a key."""
MAX_SEED_DIGITS = 10
LEARN_MIN_S = 0.004
"""Seconds of owed learning (TD3's updates after a crash) a frame does at least, however
busy its ticks: up to FRAME_BUDGET with them, so at 1x nearly all of it (Session.learn)."""
LEARN_BEHIND_S = 0.05
"""Seconds of owed learning a frame does while the learner is behind: when two ended
episodes owe updates (a busy machine, a high speed), the drive slows to a tick a frame;
past MOST_OWED, the car waits. Without this bound the real window fell 19 to 34 episodes
behind on a busy machine and its runs scored half of racer train's
(docs/training.md#td3-in-the-window). The view is drawn on meanwhile, the HUD saying why."""
MOST_OWED = 2
"""Ended episodes that may owe updates while the car drives."""
LEARN_WAITING_S = 0.05
"""Seconds of owed learning a frame does while a save or Esc waits for it (the car waits,
the view is drawn on, the HUD counts the episodes down)."""
COUNTDOWN = 3.0
"""Seconds of "3, 2, 1" before a race of several drivers, or yours, starts."""
GO_SHOWN = 0.8
"""Seconds "GO!" stays on screen after the countdown."""
COUNTDOWN_FONT = 110
"""The countdown's font size at scale 1 (a third of a 720 px window's height)."""
FINISH_FONT = 44
"""The size, in world px, of a finished car's place and time over it."""
FINISH_HOLD_S = 2.0
"""Seconds of race time the camera, following the leader, stays on a car that has just
finished (its place and time over it), before it goes on to the leader still racing."""


class RacePage:
    """The page of ``app`` that drives a WindowRun (``run``; None between runs). What the
    viewer chose (speed, debug view, labels, training view, the panels shown) stays from
    run to run; the rest starts anew with each run."""

    name, animated = "race", True

    def __init__(self, app: App) -> None:
        self.app = app
        self.run: WindowRun | None = None
        self.panels = RacePanels()
        self.camera, self.scene, self.pacer = Camera(), RaceScene(), Pacer()
        speed = app.options.speed
        self.speed_index = SPEEDS.index(speed) if speed in SPEEDS else 1
        self.debug = self.labels = self.training_view = False
        self.paused = False
        self.follow_leader = True
        self.selected = 0
        self.ticks_run = 0
        """Ticks simulated since the run began here (what P stops)."""
        self.waiting = ""
        """Why the race waits for a key ("crashed": Drive yourself after a crash;
        "finished": the results of a race of several drivers), or ""."""
        self.pending = ""
        """What waits for the learner's owed updates ("save": S; "leave": Esc), or "": a
        save records the run as racer train would, every ended episode learnt."""
        self.typing: str | None = None
        """The track seed being typed (G), or None."""
        self.message, self._message_until = "", 0.0
        self.ghost: GhostRecorder | None = None
        """Records your laps and replays your best as a ghost (None: you do not drive)."""
        self.countdown = 0.0
        """Seconds left of the start's "3, 2, 1" (0: none); nothing moves before GO."""
        self._go_until = 0.0
        self.countdown_label = pyglet.text.Label("", font_size=COUNTDOWN_FONT, weight="bold",
                                                 anchor_x="center", anchor_y="center",
                                                 color=(255, 215, 70, 255))
        """The countdown, large in the middle of the window ("3", "2", "1", "GO!")."""
        self._finish_labels: dict[int, pyglet.text.Label] = {}
        self.driver_car: int | None = None
        """The car you drive (Drive yourself, a race you are in), or None."""
        self._speeds: dict[str, int] = {}
        """The speed each mode was left at (a mode keeps its own; a new one starts at 1x)."""
        self._first_speed = self.speed_index
        self._status: list[str] = []
        self._status_clock, self._dirty_status = TextClock(), True
        self._rng = np.random.default_rng(app.options.config.run.seed)

    # ------------------------------------------------------------------ the run

    @property
    def session(self) -> Session:
        return self.run.session

    @property
    def kind(self) -> BrainKind:
        return self.run.kind

    @property
    def record(self) -> RaceRecord | None:
        return self.run.record

    @property
    def lap_times(self) -> LapTimes:
        return self.run.lap_times

    @property
    def run_dir(self) -> Path | None:
        return self.run.run_dir

    @property
    def model(self) -> Path | None:
        return self.run.model

    def begin(self, run: WindowRun) -> None:
        """Drive ``run``: a new one from its start, a kept one where it was left (in its
        round, its lap clocks kept)."""
        self.run = run
        self.speed_index = self._speeds.get(
            run.kind.name, self._first_speed if run.kind.name == self.app.options.brain
            else SPEEDS.index(1))
        self.selected, self.follow_leader, self.ticks_run = 0, True, 0
        self.paused, self.waiting, self.typing = False, "", None
        self.message, self._message_until = "", 0.0
        self.countdown, self._dirty_status = 0.0, True
        car = getattr(run.session.brain, "keyboard_car", 0) if run.kind.keyboard else None
        self.ghost = GhostRecorder(car) if car is not None else None
        self.driver_car = car
        if car is not None:  # the camera follows your car, not the leader
            self.selected, self.follow_leader = car, False
        run.session.defer_learning = True  # owed updates in spare time: the car drives on
        if not run.session.begun:
            run.session.begin()
            self.race_begins()
        self.pacer.reset()
        world = run.session.world
        self.scene.sync(world)
        self.camera.jump(world.x[self.selected], world.y[self.selected])
        self.camera.zoom = 0.55
        self.start_countdown()
        skipped = getattr(run.session.brain, "skipped", ())
        if skipped:  # a saved run that does not load sits this race out, said so
            self.say(f"left out {len(skipped)} saved run{'s' if len(skipped) > 1 else ''} "
                     f"that would not load: {'; '.join(skipped)}", seconds=8.0)

    def leave(self) -> WindowRun:
        """Stop driving the run (its world's drawing freed) and hand it back."""
        run, self.run = self.run, None
        self._speeds[run.kind.name] = self.speed_index
        self.countdown, self.waiting, self.pending = 0.0, "", ""
        self.scene.delete()
        return run

    def _owed_text(self) -> str:
        return f"{plural(self.session.owed, 'ended episode')} to learn from"

    def _settle_pending(self) -> None:
        """A frame of the owed learning that a save or Esc waits for; the action once done."""
        if self.session.learn(LEARN_WAITING_S):
            what = "saving" if self.pending == "save" else "back to the picker"
            self.say(f"{what} once the learner has caught up: {self._owed_text()}")
            return
        action, self.pending = self.pending, ""
        if action == "save":
            self.save()
        else:
            self.app.back_to_picker()

    # ------------------------------------------------------------------ the loop

    def update(self, dt: float) -> None:
        """One frame: the ticks due (none while paused or waiting), the learning owed in
        the frame's time left (Session.learn), then the camera."""
        if self.countdown > 0 and not self.paused:
            self._count_down(dt)
        start, owed = time.perf_counter(), self.session.owed
        self.pacer.frame(dt, SPEEDS[self.speed_index], self._tick,
                         paused=self.paused or bool(self.waiting) or self.countdown > 0
                         or bool(self.pending) or owed > MOST_OWED,
                         most=1 if owed > 1 else MAX_TICKS_PER_FRAME)
        if self.pending:
            self._settle_pending()
            if self.run is None:  # Esc's wait is over: the picker shows
                return
        elif owed > 1 and not self.paused:  # behind: slowed, or (far behind) waiting
            self.session.learn(LEARN_BEHIND_S)
            what = "waits" if owed > MOST_OWED else "slows to a tick a frame"
            self.say(f"the car {what} for the learner: {self._owed_text()}", seconds=0.5)
        elif self.session.owed and not self.paused:
            self.session.learn(max(LEARN_MIN_S, FRAME_BUDGET - (time.perf_counter() - start)))
        if self.waiting == "finished" and not self.app.overlay.visible:
            self.show_results()  # after F1's help: the finish screen again, not half of it
        world = self.session.world
        if self.follow_leader:
            self.selected = self.leader()
        self.selected %= world.n_cars
        self.camera.follow(world.x[self.selected], world.y[self.selected], dt)

    def _tick(self) -> None:
        if self.waiting or self.countdown > 0:
            return
        session = self.session
        if not session.begun:
            session.begin()
            self.race_begins()
            if self.countdown > 0:  # the next round of yours waits for its GO
                return
        races = len(session.races)
        session.tick()
        self.ticks_run += 1
        world = session.world
        (self.record or self.lap_times).update(world)
        if self.ghost is not None and self.ghost.update(world):
            self.say(f"a new best lap: {self.ghost.ghost.lap_s:.2f} s, your ghost now")
        if self.record is not None and self.record.over(world):
            self.waiting, self.message = "finished", ""
            self.show_results()
            return
        if len(session.races) > races and self.kind.keyboard and not world.alive.all():
            self.waiting = "crashed"
            self.say(f"crashed after {session.races[-1]['max']} checkpoints: any key for "
                     "the next race, R for the same track", seconds=3600.0)

    # ------------------------------------------------------------------ drawing

    def draw(self, width: int, height: int, scale: float) -> None:
        """The world through the camera (unless the training view skips it), then the
        panels in window px."""
        world = self.session.world
        # The same stretch of track in every window, larger in a larger one: the window's
        # own ratio, not the text's scale, which stops at MIN_SCALE to stay readable.
        self.camera.screen = ui_scale(width, height) * self.app.get_pixel_ratio()
        if not self.training_view:
            self.app.view = self.camera.view(width, height)
            ghost = self.ghost.pose(world) if self.ghost is not None else None
            self.scene.draw(world, self.selected, self.labels, self.debug,
                            self.camera.magnification, ghost, scale=scale,
                            finished=self.finished())
            self.draw_finished(world)
            self.app.view = Mat4()
        if time.perf_counter() > self._message_until:
            self.message = ""
        if self._status_clock.due(self._dirty_status):  # words 10 times a second
            self._status, self._dirty_status = self.status_lines(), False
        self.panels.draw(self, self._status, width, height, scale)
        self.draw_countdown(width, height, scale)

    def finished(self) -> np.ndarray | None:
        """(N,) bool: the cars that have finished this race of several drivers; None in
        other runs (or before the race's record has begun)."""
        record = self.record
        if record is None or len(record.finished_at) != self.session.world.n_cars:
            return None
        return record.finished

    def draw_finished(self, world) -> None:
        """Over each car parked at the finish, in world px: its place and time, "1  12.3 s"."""
        record = self.record
        if record is None or not record.finished.any():
            self._finish_labels.clear()
            return
        order = record.order(world)
        for car in np.flatnonzero(record.finished).tolist():
            text = (f"{order.index(car) + 1}   "
                    f"{record.finished_at[car] / TICKS_PER_SECOND:.1f} s")
            label = self._finish_labels.get(car)
            if label is None or label.text != text:
                label = self._finish_labels[car] = pyglet.text.Label(
                    text, font_size=FINISH_FONT, weight="bold", anchor_x="center",
                    anchor_y="bottom", color=(255, 215, 70, 255))
            label.x, label.y = float(world.x[car]), float(world.y[car]) + FLAG_RADII[-1] + 6
            label.draw()

    def draw_countdown(self, width: int, height: int, scale: float) -> None:
        """The start's "3, 2, 1", then "GO!", large in the middle of the window."""
        label = self.countdown_label
        go = time.perf_counter() < self._go_until
        label.text = str(math.ceil(self.countdown)) if self.countdown > 0 else "GO!" if go \
            else ""
        if not label.text:
            return
        label.font_size = COUNTDOWN_FONT * scale
        label.x, label.y = width // 2, int(height * 0.6)
        label.draw()

    def show_results(self) -> None:
        """The finish screen: the results table and what the keys do."""
        world = self.session.world
        self.app.overlay.show_text("results", "Race over\n\n" + results_table(
            self.record.results(world)) + "\n\n" + lasted(
            world.tick / TICKS_PER_SECOND, world.max_ticks / TICKS_PER_SECOND) + "\n\n"
            "R: again on this track   any key: a new track   Esc: the picker")

    def status_lines(self) -> list[str]:
        """The HUD's lines (panels.hud.race_status), in a race of several drivers with the
        camera's line after the followed car's."""
        still = self.paused or bool(self.waiting) or self.countdown > 0
        speed = speed_text(SPEEDS[self.speed_index], None if still else self.pacer.real_factor)
        lines = race_status(self.kind.title, self.kind.unit, self.session, self.selected,
                            speed, self.pacer.fps, self.paused,
                            self.debug and not self.panels.show_network,  # (it shows them)
                            self.run_dir, self.model, self.finished())
        if self.finished() is not None:
            car = f"car {self.selected + 1}:"
            at = next((i + 1 for i, line in enumerate(lines) if line.startswith(car)),
                      len(lines))
            lines.insert(at, self.camera_line())
        return lines

    def leader(self) -> int:
        """The car "follow the leader" follows: the world's leader; in a race of several
        drivers the leading car still racing (a finished car is parked: the race goes on
        behind it), but a car it followed that has just finished for FINISH_HOLD_S, and
        once the race is over (no car races, or the grace or the time limit ran out), the
        winner."""
        world, finished = self.session.world, self.finished()
        if finished is None:
            return world.leader
        record, car = self.record, self.selected % world.n_cars
        order = record.order(world)
        racing = [c for c in order if world.alive[c]]  # parked cars are not alive
        if not racing or self.waiting == "finished":  # the race is over: its winner
            return order[0]
        if (finished[car] and world.tick - record.finished_at[car]
                < FINISH_HOLD_S * TICKS_PER_SECOND):
            return car  # its finish, seen
        return racing[0]

    def camera_line(self) -> str:
        """What the camera shows, in words: the HUD's line in a race of several drivers."""
        car, world, finished = self.selected, self.session.world, self.finished()
        if self.camera.free:
            return "camera: free (drag it; C follows again)"
        if not self.follow_leader:
            return ("camera: your car" if car == self.driver_car
                    else f"camera: car {car + 1} (Up: the leader)")
        if finished[car]:
            place = self.record.order(world).index(car) + 1
            if (world.alive & ~finished).any() and self.waiting != "finished":
                return (f"camera: car {car + 1}, finished {ordinal(place)}; next the leader "
                        "still racing")
            return f"camera: car {car + 1}, the winner" if place == 1 else \
                f"camera: car {car + 1}, finished {ordinal(place)}"
        return f"camera: car {car + 1}, the leader" + (
            " still racing" if finished.any() else "")

    def standings(self) -> list[dict]:
        """The leaderboard's rows (RacePanels.standings)."""
        return self.panels.standings(self)

    def say(self, message: str, seconds: float = 4.0) -> None:
        """A line at the bottom of the window for ``seconds``."""
        self.message, self._message_until = message, time.perf_counter() + seconds

    # ------------------------------------------------------------------ input

    def on_key_press(self, symbol: int, modifiers: int):
        """A seed being typed takes every key; a race that waits, any key (but Esc, F1,
        R); else KEYMAP's binding. Drive yourself's arrows are left to the KeyStateHandler
        below."""
        self._dirty_status = True
        driving = self.driver_car is not None and symbol in DRIVING_KEYS
        consumed = EVENT_UNHANDLED if driving else EVENT_HANDLED
        if self.typing is not None:
            self.seed_key(symbol)
            return consumed
        if self.waiting and symbol not in WAITING_KEYS:
            if self.waiting == "finished":
                self.new_track()
            else:
                self.waiting, self.message = "", ""  # the next race begins
            return consumed
        if driving:
            return EVENT_UNHANDLED
        for binding in KEYMAP:
            if symbol in binding.keys:
                getattr(self, binding.action)()
                return EVENT_HANDLED
        return EVENT_UNHANDLED

    def on_mouse_press(self, x: float, y: float, button: int, modifiers: int):
        point = self.panels.map_click(x, y) if button == mouse.LEFT else None
        if point is not None:  # a click on the minimap: the camera goes there
            self.camera.free = True
            self.camera.jump(*point)
        return EVENT_HANDLED

    def on_mouse_drag(self, x: float, y: float, dx: float, dy: float, buttons: int,
                      modifiers: int):
        if self.panels.map_click(x - dx, y - dy) is None:
            self.camera.drag(dx, dy)
        return EVENT_HANDLED

    def on_mouse_scroll(self, x: float, y: float, scroll_x: float, scroll_y: float):
        self.camera.zoom_by(1.15 ** scroll_y)
        return EVENT_HANDLED

    # ------------------------------------------------------------------ KEYMAP: views

    def toggle_help(self) -> None:
        self.app.toggle_help()

    def toggle_debug(self) -> None:
        self.debug = not self.debug

    def toggle_pause(self) -> None:
        self.paused = not self.paused

    def toggle_fullscreen(self) -> None:
        try:
            self.app.set_fullscreen(not self.app.fullscreen)
        except Exception as error:  # no screen to go fullscreen on (headless)
            self.say(f"fullscreen is not available here ({type(error).__name__})")

    def toggle_free_camera(self) -> None:
        self.camera.free = not self.camera.free
        self.say("free camera: drag with the mouse" if self.camera.free else "camera follows")

    def toggle_labels(self) -> None:
        self.labels = not self.labels

    def toggle_training_view(self) -> None:
        self.training_view = not self.training_view

    def toggle_network(self) -> None:
        self.panels.show_network = not self.panels.show_network

    def toggle_minimap(self) -> None:
        self.panels.show_minimap = not self.panels.show_minimap

    def zoom_in(self) -> None:
        self.camera.zoom_by(1.25)

    def zoom_out(self) -> None:
        self.camera.zoom_by(0.8)

    def fit_whole_track(self) -> None:
        self.camera.free = True
        x, y, magnification = fit_track(self.session.world.track, self.app.width,
                                        self.app.height)
        self.camera.x, self.camera.y = x, y
        self.camera.zoom = magnification / self.camera.screen

    def slower(self) -> None:
        self.speed_index = max(0, self.speed_index - 1)

    def faster(self) -> None:
        self.speed_index = min(len(SPEEDS) - 1, self.speed_index + 1)

    def back(self) -> None:
        """Esc: hide the overlay shown (help, a plot), else back to the picker (a run that
        learns kept): from the countdown and from the finish screen at once."""
        if self.app.overlay.visible not in ("", "results"):
            self.app.overlay.hide()
        elif self.session.owed:  # the run is kept and saved: once its episodes are learnt
            self.pending = "leave"
            self._settle_pending()
        else:
            self.app.back_to_picker()

    # ------------------------------------------------------------------ KEYMAP: cars

    def previous_car(self) -> None:
        self.follow_leader = False
        self.selected = (self.selected - 1) % self.session.world.n_cars

    def next_car(self) -> None:
        self.follow_leader = False
        self.selected = (self.selected + 1) % self.session.world.n_cars

    def follow_the_leader(self) -> None:
        self.follow_leader, self.camera.free = True, False
        self.selected = self.leader()

    # ------------------------------------------------------------------ KEYMAP: tracks

    def retry_track(self) -> None:
        track = self.session.world.track
        self.race_on(track, f"the same track again: {track_name(track)}")

    def new_track(self) -> None:
        seed = int(self._rng.integers(2**30))
        self.race_on(generate_track(seed), f"new track: seed {seed}")

    def type_seed(self) -> None:
        self.typing = ""
        self.say("type a track seed, then Enter (Esc cancels)", seconds=30.0)

    def seed_key(self, symbol: int) -> None:
        """A key while a seed is typed: digits, Backspace, Enter, Esc."""
        if symbol == key.ESCAPE:
            self.typing = None
            self.say("no new track")
        elif symbol == key.BACKSPACE:
            self.typing = self.typing[:-1]
        elif symbol in (key.ENTER, key.RETURN, key.NUM_ENTER):
            text, self.typing = self.typing, None
            if text:
                self.race_on(generate_track(int(text)), f"track seed {int(text)}")
            else:
                self.say("no new track: no seed typed")
        elif key._0 <= symbol <= key._9 or key.NUM_0 <= symbol <= key.NUM_9:
            digit = symbol - (key._0 if symbol <= key._9 else key.NUM_0)
            if len(self.typing) < MAX_SEED_DIGITS:
                self.typing += str(digit)
        if self.typing is not None:
            self.say(f"track seed: {self.typing}_   (Enter races it, Esc cancels)", 30.0)

    def edit_track(self) -> None:
        self.app.open_editor(self.session.world.track)

    def race_on(self, track, message: str) -> None:
        """Start the current round over on ``track``, at once (the views follow)."""
        self.waiting = ""
        self.app.overlay.hide()
        self.session.restart(track)
        self.session.begin()
        self.race_begins()
        self.camera.jump(self.session.world.x[0], self.session.world.y[0])
        self.start_countdown()
        self.say(message)

    # ------------------------------------------------------------------ KEYMAP: files

    def save(self) -> Path | None:
        """S: the run into its own run directory; the model's path, or None (and why)."""
        brain = self.session.brain
        if brain.model_file is None:
            self.say(f"nothing to save: {self.kind.title} has no model")
            return None
        if not brain.can_save:
            self.say(f"nothing to save yet: no {self.kind.unit} has finished")
            return None
        if self.session.owed:  # saved by update() once its episodes are learnt
            self.pending = self.pending or "save"
            self._settle_pending()
            return None
        model = self.run.save()
        self.say(f"saved {model}")
        return model

    def show_history(self) -> None:
        overlay = self.app.overlay
        if overlay.visible == "history":
            overlay.hide()
            return
        if not len(self.session.history):
            self.say(f"no history yet: the first {self.kind.unit} has not finished")
            return
        figure = self.run.plot()
        with open(figure, "rb") as file:
            overlay.show_image("history", pyglet.image.load(str(figure), file=file))
        self.say(f"wrote {figure}")

    # ------------------------------------------------------------------ races

    def race_begins(self) -> None:
        """A round has begun on a world just reset: the lap clocks start (at GO, where
        there is a countdown)."""
        world = self.session.world
        (self.record or self.lap_times).start(world)
        if self.ghost is not None:
            self.ghost.start(world)
        self.start_countdown()

    def start_countdown(self) -> None:
        """A race of several drivers, or one you drive, starts after "3, 2, 1": no tick
        runs before GO, so its clocks start there."""
        if self.record is not None or self.driver_car is not None:
            self.countdown = COUNTDOWN
            self._go_until = 0.0

    def _count_down(self, dt: float) -> None:
        self.countdown = max(0.0, self.countdown - dt)
        if self.countdown == 0:
            self._go_until = time.perf_counter() + GO_SHOWN


def ordinal(n: int) -> str:
    """1st, 2nd, 3rd, 4th ... 11th, 12th, 13th ... 21st."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def track_name(track) -> str:
    return f"seed {track.seed}" if track.seed is not None else track.name
