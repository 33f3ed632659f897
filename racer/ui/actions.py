"""What the race screen's keys do (racer/ui/keys.py names them): the App's methods that
KEYMAP binds, kept apart from the window's loop and drawing. A mixin of App: it uses the
App's session, camera, overlay and messages."""

from __future__ import annotations

import math
from pathlib import Path

import pyglet

from racer.agents import registry
from racer.errors import RacerError
from racer.track import generate_track
from racer.training.rundir import RunDir
from racer.ui.keys import help_text
from racer.ui.pace import SPEEDS
from racer.ui.pages.editor import Editor
from racer.ui.panels.minimap import fit_track
from racer.ui.runs import new_run_dir, save_run

MAX_SEED_DIGITS = 10
COUNTDOWN = 3.0
"""Seconds of "3, 2, 1" before a race of several drivers starts."""


class RaceActions:
    # ------------------------------------------------------------------ views

    def toggle_help(self) -> None:
        if self.overlay.visible == "help":
            self.overlay.hide()
        else:
            self.overlay.show_text("help", help_text())

    def toggle_debug(self) -> None:
        self.debug = not self.debug

    def toggle_pause(self) -> None:
        self.paused = not self.paused

    def toggle_fullscreen(self) -> None:
        try:
            self.set_fullscreen(not self.fullscreen)
        except Exception as error:  # no screen to go fullscreen on (headless)
            self.say(f"fullscreen is not available here ({type(error).__name__})")

    def toggle_free_camera(self) -> None:
        self.camera.free = not self.camera.free
        self.say("free camera: drag with the mouse" if self.camera.free else "camera follows")

    def toggle_labels(self) -> None:
        self.labels = not self.labels

    def toggle_training_view(self) -> None:
        self.training_view = not self.training_view

    def zoom_in(self) -> None:
        self.camera.zoom_by(1.25)

    def zoom_out(self) -> None:
        self.camera.zoom_by(0.8)

    def slower(self) -> None:
        self.speed_index = max(0, self.speed_index - 1)

    def faster(self) -> None:
        self.speed_index = min(len(SPEEDS) - 1, self.speed_index + 1)

    # ------------------------------------------------------------------ cars

    def previous_car(self) -> None:
        self.follow_leader = False
        self.selected = (self.selected - 1) % self.session.world.n_cars

    def next_car(self) -> None:
        self.follow_leader = False
        self.selected = (self.selected + 1) % self.session.world.n_cars

    def follow_the_leader(self) -> None:
        self.follow_leader, self.camera.free = True, False
        self.selected = self.session.world.leader

    # ------------------------------------------------------------------ tracks

    def race_on(self, track, message: str) -> None:
        """Start the current round over on ``track``, at once (the views follow)."""
        self.waiting = ""
        self.overlay.hide()
        self.session.restart(track)
        self.session.begin()
        self.race_begins()
        self.camera.jump(self.session.world.x[0], self.session.world.y[0])
        self.start_countdown()
        self.say(message)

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
        key = pyglet.window.key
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

    def toggle_network(self) -> None:
        self.panels.show_network = not self.panels.show_network

    def toggle_minimap(self) -> None:
        self.panels.show_minimap = not self.panels.show_minimap

    def fit_whole_track(self) -> None:
        self.camera.free = True
        self.camera.x, self.camera.y, self.camera.zoom = fit_track(
            self.session.world.track, self.width, self.height)

    def edit_track(self) -> None:
        self.open_editor(self.session.world.track)

    # ------------------------------------------------------------------ races

    def race_begins(self) -> None:
        """A round has begun on a world just reset: the lap clocks start."""
        world = self.session.world
        (self.record or self.lap_times).start(world)
        if self.ghost is not None:
            self.ghost.start(world)

    def start_countdown(self) -> None:
        """A race of several drivers starts after "3, 2, 1"."""
        if self.record is not None:
            self.countdown = COUNTDOWN
            self._count_down(0.0)

    def _count_down(self, dt: float) -> None:
        self.countdown = max(0.0, self.countdown - dt)
        if self.countdown > 0:
            self.overlay.show_text("countdown", f"  {math.ceil(self.countdown)}  ")
        elif self.overlay.visible == "countdown":
            self.overlay.hide()
            self.say("GO!", seconds=1.0)

    # ------------------------------------------------------------------ the editor

    def open_editor(self, track) -> None:
        """The track editor's page, on ``track`` (None: the draft kept, or an empty grid)."""
        if self.page == "race":
            self.back_to_menu()
        if self.editor is None:
            self.editor = Editor(track)
        elif track is not None:
            self.editor.open(track)
        self.page = "editor"

    def editor_action(self, action: str | None) -> None:
        """What the editor asked for: save the draft, race it, train on it, or go back."""
        editor = self.editor
        if action == "back":
            self.page = "menu"
        elif action == "save":
            path = fresh_path(self.options.runs.parent / "tracks", "track", ".json")
            try:
                editor.save(path)
                editor.message = f"saved {path}"
            except (RacerError, OSError) as error:
                editor.message = str(error)
        elif action in ("race", "train"):
            self.options.track = editor.track  # a kept run goes on, on its own track
            if action == "race":
                self.start(next(k.name for k in registry.BRAINS if k.races))
            else:  # the picker, to choose who learns on it (EA, TD3, DDPG)
                self.page = "menu"
                self.menu.message = ("the edited track: every brain started now races it "
                                     "(a paused run goes on, on its own)")

    # ------------------------------------------------------------------ files

    def save(self) -> Path | None:
        brain = self.session.brain
        if brain.model_file is None:
            self.say(f"nothing to save: {self.kind.title} has no model")
            return None
        if not brain.can_save:
            self.say(f"nothing to save yet: no {self.kind.unit} has finished")
            return None
        model = save_run(self._run_path(), self.run_config, self.session)
        self.say(f"saved {model}")
        return model

    def show_history(self) -> None:
        if self.overlay.visible == "history":
            self.overlay.hide()
            return
        if not len(self.session.history):
            self.say(f"no history yet: the first {self.kind.unit} has not finished")
            return
        path = self._run_path()
        path.mkdir(parents=True, exist_ok=True)
        figure = RunDir(path, self.run_config).plot(self.session.history)
        with open(figure, "rb") as file:
            self.overlay.show_image("history", pyglet.image.load(str(figure), file=file))
        self.say(f"wrote {figure}")

    def _run_path(self) -> Path:
        """This session's run directory in runs/, made when first needed (a new one)."""
        if self.run_dir is None:
            self.run_dir = new_run_dir(self.options.runs, self.kind.name)
        return self.run_dir


def track_name(track) -> str:
    return f"seed {track.seed}" if track.seed is not None else track.name


def fresh_path(folder: Path, stem: str, suffix: str) -> Path:
    """folder/stem-N.suffix with the first N not taken (nothing is overwritten)."""
    folder.mkdir(parents=True, exist_ok=True)
    n = 1
    while (folder / f"{stem}-{n}{suffix}").exists():
        n += 1
    return folder / f"{stem}-{n}{suffix}"
