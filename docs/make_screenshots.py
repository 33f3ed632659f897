"""The README's pictures of the window at 1280 x 720, made in pyglet's headless mode:
`.venv/bin/python docs/make_screenshots.py` writes into docs/

- picker.png: the picker, the Evolution card's settings;
- race.png: a race of generation 13: rank labels, the leaderboard, the chart, the minimap;
- window.png: the same race in the debug view: the rays with their readings, the inputs;
- network.png: the selected car's network, live (V);
- finish.png: the finish screen of a race of a saved model against the pursuit driver;
- editor.png: the track editor on a loop laid on the tile grid, ports moved.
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

DOCS = Path(__file__).parent


def press(window: App, symbol: int) -> None:
    window.dispatch_event("on_key_press", symbol, 0)
    window.dispatch_event("on_key_release", symbol, 0)
    window.dispatch_events()


def at_max(window: App, until) -> None:
    window.race.speed_index, window.race.training_view = len(SPEEDS) - 1, True
    while not until():
        window.run_frames(frames=10)
    window.race.speed_index, window.race.training_view = SPEEDS.index(1), False


def evolution(runs: Path) -> Path:
    """picker.png, race.png, window.png and network.png; returns the run it saved."""
    window = App(AppOptions(runs=runs), visible=False)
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
    window.close()
    return run


def finish(runs: Path, model: Path) -> None:
    race = next(k.name for k in registry.BRAINS if k.races)
    window = App(AppOptions(runs=runs, brain=race, race=RaceSetup((str(model),), True, False,
                                                                   2)), visible=False)
    window.run_frames(frames=200)  # the countdown
    at_max(window, lambda: window.race.waiting == "finished")
    window.screenshot(DOCS / "finish.png")
    window.close()


def editor(runs: Path) -> None:
    window = App(AppOptions(runs=runs), visible=False)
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
        runs = Path(home) / "runs"
        model = evolution(runs)
        finish(runs, model)
        editor(runs)
    print("wrote " + ", ".join(f"docs/{n}.png" for n in
                               ("picker", "race", "window", "network", "finish", "editor")))


if __name__ == "__main__":
    main()
