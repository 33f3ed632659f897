"""The window's frame rate at 1x with 40 cars (EA), the debug view, the network panel (V)
and the minimap on, in a 1280 x 720 window in pyglet's headless mode (EGL over Mesa's
software renderer), 3 runs: frames per second, and frames per CPU-second (the process's
CPU time, all its threads: the renderer's too), which a busy machine changes far less
than the wall clock. What docs/performance.md quotes (issue 26: >= 60 frames per second on
a quiet machine). Timing lives here, not in the tests (DESIGN.md: benchmarks are never
timed tests).

    .venv/bin/python docs/window_fps.py [--frames 300] [--runs 3] [--size 1280x720]
"""

import argparse
import json
import os
import time
from pathlib import Path

import pyglet

pyglet.options["headless"] = True

from racer.ui.app import App, AppOptions  # noqa: E402

WARM_UP = 30
"""Frames drawn before the clock starts (the first ones build every panel)."""


def one_run(frames: int, width: int, height: int) -> dict:
    window = App(AppOptions(runs=Path("/tmp/racer-fps-runs"), brain="ea", width=width,
                            height=height), visible=False)
    window.race.debug = True
    window.race.panels.show_network = True
    window.race.panels.show_minimap = True
    window.run_frames(frames=WARM_UP)
    wall, cpu = time.perf_counter(), time.process_time()
    window.run_frames(frames=frames)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    window.close()
    return {"frames_per_s": round(frames / wall, 1), "frames_per_cpu_s": round(frames / cpu, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--size", default="1280x720")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    runs = [one_run(args.frames, width, height) for _ in range(args.runs)]
    print(json.dumps({"size": args.size, "cars": 40, "runs": runs,
                      "load_1min": round(os.getloadavg()[0], 2),
                      "cores": os.cpu_count()}))


if __name__ == "__main__":
    main()
