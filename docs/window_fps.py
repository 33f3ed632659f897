"""The window's frame rate at 1x with 40 cars (EA), the debug view, the network panel (V)
and the minimap on, in a 1280 x 720 window in pyglet's headless mode (EGL over Mesa's
software renderer), 3 runs: frames per second, and frames per CPU-second (the process's
CPU time, all its threads: the renderer's too), which a busy machine changes far less
than the wall clock; how long the frames took, ms (`frame_ms`: the median, the 95th
percentile, the longest), which says how smooth the view is; and the main thread's CPU
time a frame (`main_cpu_ms`, the same three), where the window's own long frames show
even on a busy machine. What docs/window.md's Frame
rate section quotes (issue 26: >= 60 frames per second on a quiet machine). Timing lives
here, not in the tests (DESIGN.md: benchmarks are never timed tests).

    .venv/bin/python docs/window_fps.py [--frames 300] [--runs 3] [--size 1280x720]
                                        [--antialias auto|on|off]
"""

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
import pyglet

pyglet.options["headless"] = True
pyglet.options["debug_gl"] = False  # as racer play's window (racer/ui/launch.py)

from racer.ui.app import App, AppOptions  # noqa: E402
from racer.ui.display import ANTIALIAS, renderer, samples_for  # noqa: E402

WARM_UP = 30
"""Frames drawn before the clock starts (the first ones build every panel)."""


def one_run(frames: int, width: int, height: int, antialias: str = "auto") -> dict:
    """One window's frames per second and per CPU-second, how long its frames took (ms:
    the median, the 95th percentile and the longest), which says how smooth it is, and
    the main thread's CPU time a frame (the same three), which the machine's other work
    changes far less (the renderer's threads draw beside it)."""
    window = App(AppOptions(runs=Path("/tmp/racer-fps-runs"), brain="ea", width=width,
                            height=height, antialias=antialias), visible=False)
    window.race.debug = True
    window.race.panels.show_network = True
    window.race.panels.show_minimap = True
    window.run_frames(frames=WARM_UP)
    ends, main = [time.perf_counter()], [time.thread_time()]

    def stamp() -> None:
        ends.append(time.perf_counter())
        main.append(time.thread_time())

    cpu = time.process_time()
    window.run_frames(frames=frames, on_frame=stamp)
    wall, cpu = ends[-1] - ends[0], time.process_time() - cpu
    window.close()
    return {"frames_per_s": round(frames / wall, 1), "frames_per_cpu_s": round(frames / cpu, 1),
            "frame_ms": spread(np.diff(ends)), "main_cpu_ms": spread(np.diff(main))}


def spread(seconds: np.ndarray) -> list[float]:
    """The median, the 95th percentile and the largest of ``seconds``, in ms."""
    return [round(float(np.percentile(seconds, q)) * 1e3, 1) for q in (50, 95, 100)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--antialias", default="auto", choices=ANTIALIAS,
                        help="as racer play --antialias (auto: off on a software renderer)")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    runs = [one_run(args.frames, width, height, args.antialias) for _ in range(args.runs)]
    print(json.dumps({"size": args.size, "cars": 40, "antialias": args.antialias,
                      "samples": samples_for(renderer(), args.antialias), "runs": runs,
                      "load_1min": round(os.getloadavg()[0], 2),
                      "cores": os.cpu_count()}))


if __name__ == "__main__":
    main()
