"""The desktop app: one pyglet window, a mode picker, and the fixed-step loop.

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
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyglet
from pyglet.math import Mat4
from pyglet.window import key, mouse

from racer.agents.base import Brain
from racer.agents.driver import PursuitBrain
from racer.agents.evolution import Evolution, rank
from racer.agents.human import HumanBrain
from racer.agents.models import load_driver
from racer.agents.td3 import TD3Brain
from racer.config import Config, write_config
from racer.errors import RacerError
from racer.track import Track, generate_track
from racer.training import Session
from racer.training.history import HistoryWriter, plot_history
from racer.training.rundir import brain_model_name
from racer.ui.camera import Camera
from racer.ui.hud import Hud, Overlay
from racer.ui.menu import Menu
from racer.ui.render import ASSETS, CarsView, DebugView, TrackView
from racer.world import TICKS_PER_SECOND

TICK = 1.0 / TICKS_PER_SECOND
SPEEDS: tuple[float | str, ...] = (0.5, 1, 2, 4, 8, 16, 32, 64, "max")
MAX_BUDGET = 0.014
"""Seconds of a frame that "max" speed may spend on ticks, so the window stays responsive."""
MAX_TICKS_PER_FRAME = 400


@dataclass(frozen=True)
class Mode:
    key: str
    title: str
    description: str


MODES = (
    Mode("ea", "Evolution (EA)", "40 networks learn to drive, generation after generation"),
    Mode("human", "Drive yourself", "arrow keys: Up to accelerate, Left / Right to steer"),
    Mode("pursuit", "Pursuit", "the scripted reference driver"),
    Mode("td3", "TD3", "one car learns by reinforcement, episode after episode"),
    Mode("ddpg", "DDPG", "TD3's simpler parent: one critic, no smoothing, no delay"),
    Mode("watch", "Watch a saved model", "the newest model in runs/, or play --load PATH"),
)


@dataclass(frozen=True)
class Binding:
    keys: tuple[int, ...]
    name: str
    action: str
    help: str


KEYMAP = (
    Binding((key.F1,), "F1", "help", "show or hide this help"),
    Binding((key.D,), "D", "debug", "debug view: rays, walls, checkpoints, inputs, outputs"),
    Binding((key.S,), "S", "save", "save the model and config into the run directory"),
    Binding((key.H,), "H", "history", "reward-history plot: writes history.png, shows it"),
    Binding((key.P,), "P", "pause", "pause or resume"),
    Binding((key.T,), "T", "new_track", "a new track (the current round starts over)"),
    Binding((key.F,), "F", "fullscreen", "fullscreen on or off"),
    Binding((key.C,), "C", "free_camera", "free camera: drag the world with the mouse"),
    Binding((key.LEFT,), "Left", "previous_car", "select the previous car"),
    Binding((key.RIGHT,), "Right", "next_car", "select the next car"),
    Binding((key.UP,), "Up", "follow_leader", "follow the leader"),
    Binding((key.PLUS, key.EQUAL, key.NUM_ADD), "+", "zoom_in", "zoom in (or the wheel)"),
    Binding((key.MINUS, key.NUM_SUBTRACT), "-", "zoom_out", "zoom out"),
    Binding((key.BRACKETLEFT,), "[", "slower", "slower: 1/2x to 64x and max"),
    Binding((key.BRACKETRIGHT,), "]", "faster", "faster"),
    Binding((key.L,), "L", "labels", "car labels (scores) on or off"),
    Binding((key.N,), "N", "training_view", "training view: skip drawing the track"),
    Binding((key.ESCAPE,), "Esc", "back", "back to the picker, or quit"),
)
"""Every key of the race screen: the help overlay and the README are made from this."""

DRIVING_KEYS = {key.LEFT, key.RIGHT, key.UP, key.DOWN}
"""In "Drive yourself" the arrows drive the car instead."""


def help_text() -> str:
    lines = ["Keys", ""] + [f"  {b.name:<6} {b.help}" for b in KEYMAP]
    lines += ["", "  Drive yourself: Up accelerates, Left / Right steer.", "  Mouse wheel: zoom."]
    return "\n".join(lines)


@dataclass
class AppOptions:
    mode: str | None = None
    """A mode key of MODES to start at once; None: the picker."""
    load: str | None = None
    """The model of "watch": a run directory, model.npz or an original-game save."""
    seed: int = 0
    speed: float | str = 1
    track: Track | None = None
    """Race this track every generation instead of seeded ones."""
    runs: Path = Path("runs")
    width: int = 1280
    height: int = 720


class App(pyglet.window.Window):
    """The window. ``page`` is "menu" or "race"; ``session`` drives the race."""

    def __init__(self, options: AppOptions, visible: bool = True) -> None:
        super().__init__(options.width, options.height, caption="racer", resizable=True,
                         visible=visible, vsync=False, config=gl_config())
        self.options = options
        pyglet.gl.glClearColor(0.11, 0.13, 0.15, 1.0)
        icon = ASSETS / "icon.png"
        if icon.is_file():
            with open(icon, "rb") as file:
                self.set_icon(pyglet.image.load(str(icon), file=file))
        self.keys = key.KeyStateHandler()
        self.push_handlers(self.keys)
        self.menu = Menu([(m.title, m.description) for m in MODES])
        self.hud = Hud()
        self.overlay = Overlay()
        self.camera = Camera()
        self.page = "menu"
        self.mode: Mode | None = None
        self.session: Session | None = None
        self.speed_index = SPEEDS.index(options.speed) if options.speed in SPEEDS else 1
        self.paused = self.debug = self.labels = self.training_view = False
        self.follow_leader = True
        self.selected = 0
        self.ticks_run = 0
        """Ticks simulated since the race began (what P stops)."""
        self.ticks_last_frame = 0
        self.message, self._message_until = "", 0.0
        self.run_dir: Path | None = None
        self._accumulator = 0.0
        self._frame_times: list[float] = []
        self._views_track = None
        self._track_view = self._cars_view = self._debug_view = None
        self._rng = np.random.default_rng(options.seed)
        if options.mode is not None:
            self.start(options.mode)

    # ------------------------------------------------------------------ modes

    def start(self, mode_key: str) -> None:
        """Leave the picker and race in mode ``mode_key``."""
        mode = next(m for m in MODES if m.key == mode_key)
        try:
            brain, config = self._brain_for(mode)
        except RacerError as error:
            self.menu.message = str(error)
            self.page = "menu"
            return
        self.mode, self.run_config = mode, config
        self.session = Session(brain, self.options.seed, track=self.options.track)
        self.page = "race"
        self.selected, self.follow_leader, self.ticks_run = 0, True, 0
        self.run_dir, self.paused = None, False
        self.overlay.hide()
        self._accumulator = 0.0
        self._sync_views(jump=True)
        self.camera.zoom = 0.55

    def _brain_for(self, mode: Mode) -> tuple[Brain, Config]:
        config = Config()
        if mode.key == "ea":
            return Evolution(config.evolution, self.options.seed, config.car), config
        if mode.key == "human":
            return HumanBrain(self._read_driving_keys), config
        if mode.key == "pursuit":
            return PursuitBrain(1), config
        if mode.key in ("td3", "ddpg"):
            import torch

            torch.set_num_threads(1)
            td3 = config.td3.as_ddpg() if mode.key == "ddpg" else config.td3
            return TD3Brain(td3, self.options.seed, config.car, name=mode.key), config
        path = self.options.load or newest_model(self.options.runs)
        if path is None:
            raise RacerError(f"no saved model in {self.options.runs}/: train one first "
                             "(racer train), or start racer play --load PATH")
        return load_driver(path), config

    def _read_driving_keys(self) -> tuple[float, float]:
        steer = float(self.keys[key.LEFT]) - float(self.keys[key.RIGHT])
        return steer, float(self.keys[key.UP])

    def back_to_menu(self) -> None:
        self._delete_views()
        self.session, self.mode, self.page = None, None, "menu"
        self.overlay.hide()

    # ------------------------------------------------------------------ the loop

    def update(self, dt: float) -> None:
        """One frame of simulation: as many fixed ticks as the accumulator holds."""
        self._frame_times = (self._frame_times + [dt])[-60:]
        self.ticks_last_frame = 0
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
        self.ticks_last_frame = ticks
        self._sync_views()
        world = self.session.world
        if self.follow_leader:
            self.selected = leader(world)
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
        s, world = self.session, self.session.world
        speed = SPEEDS[self.speed_index]
        rows = s.history.rows
        best = max((r["max"] for r in rows), default=0)
        last = f"{_num(rows[-1]['max'])} / {rows[-1]['mean']:.1f}" if rows else "-"
        rounds = getattr(s.brain, "config", None)
        per_gen = getattr(rounds, "tracks_per_generation", 1)
        unit = {"ea": "generation", "td3": "episode", "ddpg": "episode"}.get(self.mode.key,
                                                                            "race")
        lines = [
            f"{self.mode.title}" + ("   PAUSED" if self.paused else ""),
            f"{unit} {s.index + 1}" + (f", track {s.round + 1} of {per_gen}"
                                       if per_gen > 1 else ""),
            f"time {world.tick / TICKS_PER_SECOND:4.1f} / "
            f"{world.max_ticks / TICKS_PER_SECOND:.0f} s",
            f"cars alive {world.n_alive} of {world.n_cars}",
            f"best so far {_num(best)}   last max / mean {last}",
            f"car {self.selected + 1}: {int(world.score[self.selected])} checkpoints",
            f"speed {speed if speed == 'max' else f'{speed:g}x'}   {self.fps:.0f} fps",
        ]
        if isinstance(s.brain, TD3Brain):
            memory = s.brain.learner.memory
            lines.append(f"replay {len(memory):,} transitions, {s.brain.learner.critic_updates:,}"
                         " updates")
        if self.debug:
            obs = world.observe()[self.selected]
            lines.append("in  " + " ".join(f"{v:.2f}" for v in obs))
            if s.last_actions is not None:
                steer, throttle = s.last_actions[self.selected]
                lines.append(f"out steer {steer:+.2f} throttle {throttle:.2f}")
        if self.run_dir is not None:
            lines.append(f"run dir {self.run_dir}")
        return lines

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
        if self.mode.key == "human" and symbol in DRIVING_KEYS:
            return pyglet.event.EVENT_HANDLED
        for binding in KEYMAP:
            if symbol in binding.keys:
                getattr(self, f"do_{binding.action}")()
                return pyglet.event.EVENT_HANDLED
        return None

    def _menu_key(self, symbol: int):
        if symbol == key.ESCAPE:
            if self.overlay.visible:
                self.overlay.hide()
            else:
                self.close()
        elif symbol == key.F1:
            self.do_help()
        elif symbol in (key.UP, key.DOWN):
            self.menu.move(-1 if symbol == key.UP else 1)
        elif symbol in (key.ENTER, key.RETURN, key.SPACE):
            self.start(MODES[self.menu.selected].key)
        elif key._1 <= symbol < key._1 + len(MODES):
            self.start(MODES[symbol - key._1].key)
        return pyglet.event.EVENT_HANDLED

    def on_mouse_press(self, x, y, button, modifiers):
        if self.page == "menu" and button == mouse.LEFT:
            hit = self.menu.hit(x, y)
            if hit is not None:
                self.start(MODES[hit].key)

    def on_mouse_drag(self, x, y, dx, dy, buttons, modifiers):
        if self.page == "race":
            self.camera.drag(dx, dy)

    def on_mouse_scroll(self, x, y, scroll_x, scroll_y):
        if self.page == "race":
            self.camera.zoom_by(1.15 ** scroll_y)

    # ------------------------------------------------------------------ actions

    def do_help(self) -> None:
        if self.overlay.visible == "help":
            self.overlay.hide()
        else:
            self.overlay.show_text("help", help_text())

    def do_debug(self) -> None:
        self.debug = not self.debug

    def do_pause(self) -> None:
        self.paused = not self.paused

    def do_new_track(self) -> None:
        seed = int(self._rng.integers(2**30))
        self.session.restart(generate_track(seed))
        self.session.tick()  # the new round begins now, so the views follow at once
        self._sync_views(jump=True)
        self.say(f"new track: seed {seed}")

    def do_fullscreen(self) -> None:
        try:
            self.set_fullscreen(not self.fullscreen)
        except Exception as error:  # no screen to go fullscreen on (headless)
            self.say(f"fullscreen is not available here ({type(error).__name__})")

    def do_free_camera(self) -> None:
        self.camera.free = not self.camera.free
        self.say("free camera: drag with the mouse" if self.camera.free else "camera follows")

    def do_previous_car(self) -> None:
        self.follow_leader = False
        self.selected = (self.selected - 1) % self.session.world.n_cars

    def do_next_car(self) -> None:
        self.follow_leader = False
        self.selected = (self.selected + 1) % self.session.world.n_cars

    def do_follow_leader(self) -> None:
        self.follow_leader, self.camera.free = True, False

    def do_zoom_in(self) -> None:
        self.camera.zoom_by(1.25)

    def do_zoom_out(self) -> None:
        self.camera.zoom_by(0.8)

    def do_slower(self) -> None:
        self.speed_index = max(0, self.speed_index - 1)

    def do_faster(self) -> None:
        self.speed_index = min(len(SPEEDS) - 1, self.speed_index + 1)

    def do_labels(self) -> None:
        self.labels = not self.labels

    def do_training_view(self) -> None:
        self.training_view = not self.training_view

    def do_back(self) -> None:
        if self.overlay.visible:
            self.overlay.hide()
        else:
            self.back_to_menu()

    def do_save(self) -> None:
        brain = self.session.brain
        if brain.name not in ("ea", "network", "td3", "ddpg"):
            self.say(f"nothing to save: {self.mode.title} has no model")
            return
        if brain.name == "ea" and brain.best is None:
            self.say("nothing to save yet: no generation has finished")
            return
        run_dir = self._run_dir()
        write_config(self.run_config.with_overrides("run", agent=brain.name if brain.name in
                                                    ("ea", "td3", "ddpg") else None),
                     run_dir / "config.toml")
        model = run_dir / brain_model_name(brain)
        brain.save(model)
        HistoryWriter.rewrite(run_dir / "history.csv", self.session.history)
        self.say(f"saved {model}")

    def do_history(self) -> None:
        if self.overlay.visible == "history":
            self.overlay.hide()
            return
        if not len(self.session.history):
            self.say("no history yet: the first generation has not finished")
            return
        path = self._run_dir() / "history.png"
        x_label = {"ea": "generation", "td3": "episode", "ddpg": "episode"}.get(self.mode.key,
                                                                               "race")
        plot_history(self.session.history, path, title=f"{self.mode.title} - {path.parent.name}",
                     x_label=x_label)
        with open(path, "rb") as file:
            self.overlay.show_image("history", pyglet.image.load(str(path), file=file))
        self.say(f"wrote {path}")

    def _run_dir(self) -> Path:
        if self.run_dir is None:
            stamp = time.strftime("%Y%m%d-%H%M%S")
            self.run_dir = self.options.runs / f"window-{self.mode.key}-{stamp}"
            self.run_dir.mkdir(parents=True, exist_ok=True)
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


def gl_config() -> pyglet.gl.Config | None:
    """8 bits a colour (headless EGL defaults to 5-6-5) and 4x multisampling where the
    driver has them; else whatever it offers."""
    display = pyglet.display.get_display()
    screen = display.get_default_screen()
    for samples in (4, 0):
        wanted = pyglet.gl.Config(red_size=8, green_size=8, blue_size=8, alpha_size=8,
                                  double_buffer=True, sample_buffers=int(samples > 0),
                                  samples=samples)
        try:
            return screen.get_best_config(wanted)
        except pyglet.window.NoSuchConfigException:
            continue
    return None


def leader(world) -> int:
    """The car in front: alive cars first, then checkpoints, then closest to the next."""
    order = rank(world.score + world.alive * (10**9), world.next_checkpoint_distance)
    return int(order[0])


def newest_model(runs: Path) -> Path | None:
    models = [p for p in runs.glob("*/model.*") if p.suffix in (".npz", ".pt") and p.is_file()]
    return max(models, key=lambda p: p.stat().st_mtime).parent if models else None


def _num(value: float) -> str:
    return f"{value:g}" if isinstance(value, int) or float(value).is_integer() else f"{value:.1f}"


def keys_markdown() -> str:
    """The README's table of keys, made from KEYMAP."""
    rows = ["| key | what it does |", "|---|---|"]
    rows += [f"| `{b.name}` | {b.help} |" for b in KEYMAP]
    return "\n".join(rows)
