"""The window's frame rate at 1x with 40 cars and the debug view on, with and without the
network panel (V), the minimap on, in pyglet's headless mode (EGL over Mesa's software
renderer): what the README's window section and issue 15's target (>= 60 fps) quote.
Timing lives here, not in the tests (DESIGN.md: benchmarks are never timed tests).

    .venv/bin/python docs/window_fps.py [--ticks 600]
"""

import argparse
import json
from pathlib import Path

import pyglet

pyglet.options["headless"] = True

from racer.ui.app import App, AppOptions  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=600)
    args = parser.parse_args()
    result = {}
    for brain in ("ea", "td3"):
        for network in (False, True):
            window = App(AppOptions(runs=Path("/tmp/racer-fps-runs"), brain=brain),
                         visible=False)
            window.race.debug = True
            window.race.panels.show_network = network
            measured = window.run_frames(ticks=args.ticks)
            result[f"{brain}{'_network' if network else ''}_fps"] = measured["frames_per_s"]
            window.close()
    print(json.dumps(result))


if __name__ == "__main__":
    main()
