"""The README's pictures of the window at 1280 x 720, made in pyglet's headless mode:
`.venv/bin/python docs/make_screenshots.py` writes docs/picker.png (the picker, the
Evolution card's settings), docs/race.png (a race of generation 13 with the leaderboard,
rank labels and the live chart) and docs/window.png (the same race in the debug view: the
selected car's rays with their readings, its inputs and outputs)."""

from pathlib import Path

import pyglet

pyglet.options["headless"] = True

from pyglet.window import key  # noqa: E402

from racer.ui.app import SPEEDS, App, AppOptions  # noqa: E402

DOCS = Path(__file__).parent


def press(window: App, symbol: int) -> None:
    window.dispatch_event("on_key_press", symbol, 0)
    window.dispatch_event("on_key_release", symbol, 0)
    window.dispatch_events()


def main() -> None:
    window = App(AppOptions(runs=Path("/tmp/racer-docs-runs")), visible=False)
    window.screenshot(DOCS / "picker.png")
    press(window, key._1)  # Evolution
    window.speed_index = len(SPEEDS) - 1  # "max"
    window.training_view = True
    while len(window.session.history) < 12:  # some learning first, fast
        window.run_frames(frames=10)
    window.training_view = False
    window.speed_index = SPEEDS.index(1)
    press(window, key.L)  # rank labels
    window.run_frames(frames=700)
    window.screenshot(DOCS / "race.png")
    press(window, key.D)
    window.run_frames(frames=2)
    window.screenshot(DOCS / "window.png")
    window.close()
    print(f"wrote {DOCS / 'picker.png'}, {DOCS / 'race.png'} and {DOCS / 'window.png'}")


if __name__ == "__main__":
    main()
