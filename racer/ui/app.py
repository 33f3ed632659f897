"""The desktop app: one pyglet window, the picker of brains, and the fixed-step loop.

The simulation runs at a fixed 40 ticks per simulated second, decoupled from drawing: each
frame adds ``dt * speed`` to an accumulator and runs one ``Session.tick()`` per 1/40 s in
it; at "max" it runs as many ticks as fit in a frame's budget. The window holds no
simulation or learning logic of its own: it draws the Session's world and sends it keys.

Import this module only after ``pyglet.options["headless"]`` is set (``racer.ui.launch``
does it).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyglet
from pyglet.math import Mat4
from pyglet.window import key, mouse

from racer.agents import registry
from racer.config import Config
from racer.errors import RacerError
from racer.track import Track, generate_track
from racer.training import Session
from racer.training.rundir import RunDir, newest_run
from racer.ui.camera import Camera
from racer.ui.display import gl_config
from racer.ui.hud import Hud, Overlay, race_status
from racer.ui.menu import Menu
from racer.ui.render import ASSETS, CarsView, DebugView, TrackView, load_image
from racer.world import TICKS_PER_SECOND

TICK = 1.0 / TICKS_PER_SECOND
SPEEDS: tuple[float | str, ...] = (0.5, 1, 2, 4, 8, 16, 32, 64, "max")
MAX_BUDGET = 0.014
"""Seconds of a frame that "max" speed may spend on ticks, so the window stays responsive."""
MAX_TICKS_PER_FRAME = 400

DRIVING_KEYS = {key.LEFT, key.RIGHT, key.UP, key.DOWN}
"""In "Drive yourself" the arrows drive the car instead."""


@dataclass
class AppOptions:
    brain: str | None = None
    """A brain of the registry to start at once; None: the picker."""
    load: str | None = None
    """The model of "watch": a run directory, model.npz or an original-game save."""
    final: bool = False
    """Watch a run directory's latest model, not its best by validation."""
    config: Config = field(default_factory=Config)
    """The settings every brain is built from (racer play --config), its seed run.seed."""
    speed: float | str = 1
    track: Track | None = None
    """Race this track every generation instead of seeded ones."""
    runs: Path = Path("runs")
    width: int = 1280
    height: int = 720


class App(pyglet.window.Window):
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
        self.menu = Menu([(k.title, k.description) for k in registry.BRAINS])
        self.hud = Hud()
        self.overlay = Overlay()
        self.camera = Camera()
        self.page = "menu"
        self.kind: registry.BrainKind | None = None
        self.session: Session | None = None
        self.speed_index = SPEEDS.index(options.speed) if options.speed in SPEEDS else 1
        self.paused = self.debug = self.labels = self.training_view = False
        self.follow_leader = True
        self.selected = 0
        self.ticks_run = 0
        """Ticks simulated since the race began (what P stops)."""
        self.message, self._message_until = "", 0.0
        self.run_dir: Path | None = None
        self._accumulator = 0.0
        self._frame_times: list[float] = []
        self._views_track = None
        self._track_view = self._cars_view = self._debug_view = None
        self._rng = np.random.default_rng(options.config.run.seed)
        if options.brain is not None:
            self.start(options.brain)

    # ------------------------------------------------------------------ brains

    def start(self, name: str) -> None:
        """Leave the picker and race the brain of the registry called ``name``."""
        kind = registry.kind(name)
        config = self.options.config.with_overrides("run", brain=name)
        model = self.options.load or newest_run(self.options.runs)
        try:
            shown = registry.model_path(model, self.options.final) if kind.watches and model \
                else None
            brain = kind.build(config, config.run.seed, registry.Inputs(
                read_keys=self._read_driving_keys, model=model, final=self.options.final))
        except RacerError as error:
            self.menu.message = str(error)
            self.page = "menu"
            return
        self.kind, self.run_config = kind, config
        self.session = Session(brain, config.run.seed, track=self.options.track,
                               max_ticks=config.run.max_ticks)
        self.page = "race"
        self.selected, self.follow_leader, self.ticks_run = 0, True, 0
        self.run_dir, self.paused = None, False
        self.overlay.hide()
        self._accumulator = 0.0
        self._sync_views(jump=True)
        self.camera.zoom = 0.55
        if shown is not None:
            self.say(f"watching {shown}", seconds=6.0)

    def _read_driving_keys(self) -> tuple[float, float]:
        steer = float(self.keys[key.LEFT]) - float(self.keys[key.RIGHT])
        return steer, float(self.keys[key.UP])

    def back_to_menu(self) -> None:
        self._delete_views()
        self.session, self.kind, self.page = None, None, "menu"
        self.overlay.hide()

    # ------------------------------------------------------------------ the loop

    def update(self, dt: float) -> None:
        """One frame of simulation: as many fixed ticks as the accumulator holds."""
        self._frame_times = (self._frame_times + [dt])[-60:]
        if self.page != "race" or self.paused:
            return
        speed = SPEEDS[self.speed_index]
        ticks = 0
        if speed == "max":
            start = time.perf_counter()
            while time.perf_counter() - start < MAX_BUDGET and ticks < MAX_TICKS_PER_FRAME:
                self._tick()
                ticks += 1
        else:
            self._accumulator = min(self._accumulator + dt * speed, MAX_TICKS_PER_FRAME * TICK)
            while self._accumulator >= TICK - 1e-9:  # the epsilon absorbs float sums of dt
                self._tick()
                self._accumulator -= TICK
                ticks += 1
        self._sync_views()
        world = self.session.world
        if self.follow_leader:
            self.selected = world.leader
        self.selected %= world.n_cars
        self.camera.follow(world.x[self.selected], world.y[self.selected], dt)

    def _tick(self) -> None:
        self.session.tick()
        self.ticks_run += 1

    def _sync_views(self, jump: bool = False) -> None:
        """Rebuild the static geometry when the world has moved to another track."""
        world = self.session.world
        if self._views_track is world.track and not jump:
            return
        self._delete_views()
        self._track_view = TrackView(world.track)
        self._cars_view = CarsView(world.n_cars)
        self._debug_view = DebugView(world.track)
        self._views_track = world.track
        if jump:
            self.camera.jump(world.x[0], world.y[0])

    def _delete_views(self) -> None:
        for view in (self._track_view, self._cars_view, self._debug_view):
            if view is not None:
                view.delete()
        self._track_view = self._cars_view = self._debug_view = None
        self._views_track = None

    # ------------------------------------------------------------------ drawing

    def on_draw(self) -> None:
        self.clear()
        width, height = self.width, self.height
        if self.page == "menu":
            self.view = Mat4()
            self.menu.draw(width, height)
            self.overlay.draw(width, height)
            return
        world = self.session.world
        if not self.training_view:
            self.view = self.camera.view(width, height)
            self._track_view.draw()
            labels = [str(s) for s in world.score] if self.labels else None
            self._cars_view.update(world.x, world.y, world.angle, world.alive, self.selected,
                                   labels)
            self._cars_view.draw()
            if self.debug:
                self._debug_view.update(world, self.selected)
                self._debug_view.draw()
        self.view = Mat4()
        if time.perf_counter() > self._message_until:
            self.message = ""
        self.hud.update(self.status_lines(), self.session.history.rows, self.message, width,
                        height)
        self.hud.draw()
        self.overlay.draw(width, height)

    def status_lines(self) -> list[str]:
        speed = SPEEDS[self.speed_index]
        return race_status(self.kind.title, self.kind.unit, self.session, self.selected,
                           speed if speed == "max" else f"{speed:g}x", self.fps, self.paused,
                           self.debug, self.run_dir)

    @property
    def fps(self) -> float:
        frames = self._frame_times
        return len(frames) / sum(frames) if frames and sum(frames) > 0 else 0.0

    def say(self, message: str, seconds: float = 4.0) -> None:
        self.message, self._message_until = message, time.perf_counter() + seconds

    # ------------------------------------------------------------------ input

    def on_key_press(self, symbol: int, modifiers: int):
        if self.page == "menu":
            return self._menu_key(symbol)
        if self.kind.keyboard and symbol in DRIVING_KEYS:
            return pyglet.event.EVENT_HANDLED
        for binding in KEYMAP:
            if symbol in binding.keys:
                binding.action(self)
                return pyglet.event.EVENT_HANDLED
        return None

    def _menu_key(self, symbol: int):
        if symbol == key.ESCAPE:
            if self.overlay.visible:
                self.overlay.hide()
            else:
                self.close()
        elif symbol == key.F1:
            self.toggle_help()
        elif symbol in (key.UP, key.DOWN):
            self.menu.move(-1 if symbol == key.UP else 1)
        elif symbol in (key.ENTER, key.RETURN, key.SPACE):
            self.start(registry.BRAINS[self.menu.selected].name)
        elif key._1 <= symbol < key._1 + len(registry.BRAINS):
            self.start(registry.BRAINS[symbol - key._1].name)
        return pyglet.event.EVENT_HANDLED

    def on_mouse_press(self, x, y, button, modifiers):
        if self.page == "menu" and button == mouse.LEFT:
            hit = self.menu.hit(x, y)
            if hit is not None:
                self.start(registry.BRAINS[hit].name)

    def on_mouse_drag(self, x, y, dx, dy, buttons, modifiers):
        if self.page == "race":
            self.camera.drag(dx, dy)

    def on_mouse_scroll(self, x, y, scroll_x, scroll_y):
        if self.page == "race":
            self.camera.zoom_by(1.15 ** scroll_y)

    # ------------------------------------------------------------------ actions

    def toggle_help(self) -> None:
        if self.overlay.visible == "help":
            self.overlay.hide()
        else:
            self.overlay.show_text("help", help_text())

    def toggle_debug(self) -> None:
        self.debug = not self.debug

    def toggle_pause(self) -> None:
        self.paused = not self.paused

    def new_track(self) -> None:
        seed = int(self._rng.integers(2**30))
        self.session.restart(generate_track(seed))
        self.session.tick()  # the new round begins now, so the views follow at once
        self._sync_views(jump=True)
        self.say(f"new track: seed {seed}")

    def toggle_fullscreen(self) -> None:
        try:
            self.set_fullscreen(not self.fullscreen)
        except Exception as error:  # no screen to go fullscreen on (headless)
            self.say(f"fullscreen is not available here ({type(error).__name__})")

    def toggle_free_camera(self) -> None:
        self.camera.free = not self.camera.free
        self.say("free camera: drag with the mouse" if self.camera.free else "camera follows")

    def previous_car(self) -> None:
        self.follow_leader = False
        self.selected = (self.selected - 1) % self.session.world.n_cars

    def next_car(self) -> None:
        self.follow_leader = False
        self.selected = (self.selected + 1) % self.session.world.n_cars

    def follow_the_leader(self) -> None:
        self.follow_leader, self.camera.free = True, False

    def zoom_in(self) -> None:
        self.camera.zoom_by(1.25)

    def zoom_out(self) -> None:
        self.camera.zoom_by(0.8)

    def slower(self) -> None:
        self.speed_index = max(0, self.speed_index - 1)

    def faster(self) -> None:
        self.speed_index = min(len(SPEEDS) - 1, self.speed_index + 1)

    def toggle_labels(self) -> None:
        self.labels = not self.labels

    def toggle_training_view(self) -> None:
        self.training_view = not self.training_view

    def back(self) -> None:
        if self.overlay.visible:
            self.overlay.hide()
        else:
            self.back_to_menu()

    def save(self) -> None:
        brain = self.session.brain
        if brain.model_file is None:
            self.say(f"nothing to save: {self.kind.title} has no model")
            return
        if not brain.can_save:
            self.say(f"nothing to save yet: no {self.kind.unit} has finished")
            return
        model = RunDir.snapshot(self._run_path(), self.run_config, self.session.history, brain)
        self.say(f"saved {model}")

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
        """This session's run directory in runs/, named when first needed."""
        if self.run_dir is None:
            stamp = time.strftime("%Y%m%d-%H%M%S")
            self.run_dir = self.options.runs / f"window-{self.kind.name}-{stamp}"
        return self.run_dir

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
            if self.page != "race" and ticks is not None and frames is None:
                break  # the picker does not tick
        pyglet.gl.glFinish()
        wall = time.perf_counter() - start
        return {"frames": count, "ticks": self.ticks_run, "wall_s": round(wall, 3),
                "frames_per_s": round(count / wall, 1) if wall else 0.0,
                "real_time_factor": round(self.ticks_run * TICK / wall, 1) if wall else 0.0}

    def screenshot(self, path: str | Path) -> None:
        self.switch_to()
        self.on_draw()
        pyglet.image.get_buffer_manager().get_color_buffer().save(str(path))


@dataclass(frozen=True)
class Binding:
    keys: tuple[int, ...]
    name: str
    action: Callable[[App], None]
    help: str


KEYMAP = (
    Binding((key.F1,), "F1", App.toggle_help, "show or hide this help"),
    Binding((key.D,), "D", App.toggle_debug,
            "debug view: rays, walls, checkpoints, inputs, outputs"),
    Binding((key.S,), "S", App.save, "save the model and config into the run directory"),
    Binding((key.H,), "H", App.show_history, "reward-history plot: writes history.png, shows it"),
    Binding((key.P,), "P", App.toggle_pause, "pause or resume"),
    Binding((key.T,), "T", App.new_track, "a new track (the current round starts over)"),
    Binding((key.F,), "F", App.toggle_fullscreen, "fullscreen on or off"),
    Binding((key.C,), "C", App.toggle_free_camera, "free camera: drag the world with the mouse"),
    Binding((key.LEFT,), "Left", App.previous_car, "select the previous car"),
    Binding((key.RIGHT,), "Right", App.next_car, "select the next car"),
    Binding((key.UP,), "Up", App.follow_the_leader, "follow the leader"),
    Binding((key.PLUS, key.EQUAL, key.NUM_ADD), "+", App.zoom_in, "zoom in (or the wheel)"),
    Binding((key.MINUS, key.NUM_SUBTRACT), "-", App.zoom_out, "zoom out"),
    Binding((key.BRACKETLEFT,), "[", App.slower, "slower: 1/2x to 64x and max"),
    Binding((key.BRACKETRIGHT,), "]", App.faster, "faster"),
    Binding((key.L,), "L", App.toggle_labels, "car labels (scores) on or off"),
    Binding((key.N,), "N", App.toggle_training_view, "training view: skip drawing the track"),
    Binding((key.ESCAPE,), "Esc", App.back, "back to the picker, or quit"),
)
"""Every key of the race screen, bound to the App method it calls: the dispatch, the help
overlay and the README's key table are made from this."""


def help_text() -> str:
    lines = ["Keys", ""] + [f"  {b.name:<6} {b.help}" for b in KEYMAP]
    lines += ["", "  Drive yourself: Up accelerates, Left / Right steer.", "  Mouse wheel: zoom."]
    return "\n".join(lines)


def keys_markdown() -> str:
    """The README's table of keys, made from KEYMAP."""
    rows = ["| key | what it does |", "|---|---|"]
    rows += [f"| `{b.name}` | {b.help} |" for b in KEYMAP]
    return "\n".join(rows)
