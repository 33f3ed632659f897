"""The README's pictures of the window, made in pyglet's headless mode:
`.venv/bin/python docs/make_screenshots.py` writes docs/window.png and docs/picker.png."""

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
    window.speed_index = 1  # 1x
    window.run_frames(frames=400)
    press(window, key.D)
    window.run_frames(frames=2)
    window.screenshot(DOCS / "window.png")
    window.close()
    print(f"wrote {DOCS / 'picker.png'} and {DOCS / 'window.png'}")


if __name__ == "__main__":
    main()
