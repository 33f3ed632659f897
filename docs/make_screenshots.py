"""The README's pictures of the window at 1280 x 720, made in pyglet's headless mode:
`.venv/bin/python docs/make_screenshots.py` writes into docs/

- picker.png: the picker, the Evolution card's settings;
- race.png: a race of generation 13: rank labels, the leaderboard, the chart, the minimap;
- window.png: the same race in the debug view: the rays with their readings, the inputs;
- network.png: the selected car's network, live (V);
- window_640x360.png, window_3840x2160.png: the same run resumed in a window of that size
  (the least and 4K), every panel on (the debug view, the network panel, the minimap);
- finish.png: the finish screen of a race of a saved model against the pursuit driver;
- editor.png: the track editor on a loop laid on the tile grid, ports moved.

Multisampled (antialias "on"), which `racer play` leaves off on a software renderer
for its frame rate: the pictures are smooth-edged as on a machine with a GPU.
"""

import os
import tempfile
from pathlib import Path

import pyglet

pyglet.options["headless"] = True

from pyglet.window import key  # noqa: E402

from racer.agents import registry  # noqa: E402
from racer.track.edit import cells_around_the_border  # noqa: E402
from racer.ui.app import SPEEDS, App, AppOptions, RaceSetup  # noqa: E402

DOCS = Path(__file__).resolve().parent
SIZES = ((640, 360), (3840, 2160))
"""The other window sizes shown: the least (layout.MIN_WIDTH x MIN_HEIGHT) and 4K."""


def press(window: App, symbol: int) -> None:
    window.dispatch_event("on_key_press", symbol, 0)
    window.dispatch_event("on_key_release", symbol, 0)
    window.dispatch_events()


def at_max(window: App, until) -> None:
    window.race.speed_index, window.race.training_view = len(SPEEDS) - 1, True
    while not until():
        window.run_frames(frames=10)
    window.race.speed_index, window.race.training_view = SPEEDS.index(1), False


def evolution(runs: Path) -> tuple[Path, dict]:
    """picker.png, race.png, window.png and network.png; returns the run it saved and the
    window's kept runs (Esc keeps it, to resume)."""
    window = App(AppOptions(runs=runs, antialias="on"), visible=False)
    window.screenshot(DOCS / "picker.png")
    press(window, key._1)  # Evolution
    at_max(window, lambda: len(window.race.session.history) >= 12)  # some learning first
    press(window, key.L)  # rank labels
    window.run_frames(frames=700)
    window.screenshot(DOCS / "race.png")
    press(window, key.D)
    window.run_frames(frames=30)  # the rates in the HUD are over the last second
    window.screenshot(DOCS / "window.png")
    press(window, key.D)
    press(window, key.V)
    window.run_frames(frames=30)
    window.race.panels.network.catch_up()
    window.screenshot(DOCS / "network.png")
    press(window, key.S)
    run = window.race.run_dir
    press(window, key.ESCAPE)  # back to the picker: the run is kept, to resume
    kept = dict(window.kept)
    window.kept.clear()  # (closing would save it again)
    window.close()
    return run, kept


def sizes(runs: Path, kept: dict) -> None:
    """window_WxH.png for each of SIZES: the run kept at 1280 x 720 resumed in a window of
    that size (picked again on the picker, as after Esc), every panel on."""
    for width, height in SIZES:
        window = App(AppOptions(runs=runs, width=width, height=height, antialias="on"),
                     visible=False)
        window.kept.update(kept)
        press(window, key._1)  # Evolution: resumes where it was left
        press(window, key.D)
        press(window, key.V)  # the minimap and the chart are on already
        window.run_frames(frames=150)  # the camera on its car, the rates over a second
        while window.race.message:  # "resumed at generation 13" said and gone
            window.run_frames(frames=10)
        window.race.panels.network.catch_up()
        window.screenshot(DOCS / f"window_{width}x{height}.png")
        press(window, key.ESCAPE)
        kept = dict(window.kept)
        window.kept.clear()
        window.close()


def finish(runs: Path, model: Path) -> None:
    race = next(k.name for k in registry.BRAINS if k.races)
    setup = RaceSetup((str(model),), True, False, 2)
    window = App(AppOptions(runs=runs, antialias="on", brain=race, race=setup), visible=False)
    window.run_frames(frames=200)  # the countdown
    at_max(window, lambda: window.race.waiting == "finished")
    window.run_frames(frames=90)  # the camera glides to the winner, beside the results
    window.screenshot(DOCS / "finish.png")
    window.close()


def editor(runs: Path) -> None:
    window = App(AppOptions(runs=runs, antialias="on"), visible=False)
    press(window, key.E)
    draft = window.editor.draft
    for cell in cells_around_the_border():
        draft.add(cell)
    draft.set_port(2, 0)
    draft.set_port(7, 2)
    window.screenshot(DOCS / "editor.png")
    window.close()


def main() -> None:
    with tempfile.TemporaryDirectory() as home:
        os.environ["RACER_HOME"] = home  # no ghost of a real user's laps
        os.chdir(home)  # the HUD names the run directory as a user's: runs/window-ea-...
        runs = Path("runs")
        model, kept = evolution(runs)
        sizes(runs, kept)
        finish(runs, model)
        editor(runs)
    names = ("picker", "race", "window", "network",
             *(f"window_{w}x{h}" for w, h in SIZES), "finish", "editor")
    print("wrote " + ", ".join(f"docs/{n}.png" for n in names))


if __name__ == "__main__":
    main()
