"""Memory over a long run: the process's resident memory (VmRSS) and its peak (VmHWM) at
checkpoints of an EA run, a TD3 run or the window running headless, and the peak's growth
between the first checkpoint after the warm-up and the last (docs/reliability.md, Long
runs and memory, quotes it).

    python docs/memory_check.py ea --units 1000 --every 100          # the default preset
    python docs/memory_check.py td3 --units 300 --every 30
    python docs/memory_check.py window --ticks 72000 --speed 64 --every 7200

ea and td3 train into a temporary run directory exactly as `racer train` does
(racer.training.train.start and go: the run's files, history.png redrawn, the lock);
window drives the real App headless (pyglet's EGL) as `racer play --headless` does, its
session learning while it draws. Linux only (/proc/self/status).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path


def memory_mb() -> tuple[float, float]:
    """(VmRSS, VmHWM) of this process in MB: resident now, and its peak so far."""
    fields = {}
    for line in Path("/proc/self/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            fields[key] = int(value.split()[0]) / 1024
    return fields["VmRSS"], fields["VmHWM"]


class Checkpoints:
    """Prints one line each ``every`` units: the unit, the wall time, RSS and peak RSS."""

    def __init__(self, unit: str, every: int) -> None:
        self.unit, self.every, self.start, self.rows = unit, every, time.perf_counter(), []
        print(f"{unit:>10} {'wall_s':>8} {'rss_mb':>8} {'peak_mb':>8}", flush=True)

    def __call__(self, done: int) -> None:
        if done % self.every == 0:
            rss, peak = memory_mb()
            self.rows.append((done, rss, peak))
            print(f"{done:>10} {time.perf_counter() - self.start:>8.1f} {rss:>8.1f} "
                  f"{peak:>8.1f}", flush=True)

    def summary(self) -> None:
        (first, _, peak0), (last, _, peak1) = self.rows[0], self.rows[-1]
        print(f"peak RSS after {last} {self.unit}s: {peak1:.1f} MB, after {first}: "
              f"{peak0:.1f} MB ({100 * (peak1 / peak0 - 1):+.1f}%)")


def train(brain: str, units: int, every: int, config: str | None) -> None:
    from racer.config import load_config
    from racer.training import train as training

    key = "generations" if brain == "ea" else "episodes"
    cfg = load_config(config or brain).with_overrides("run", brain=brain, **{key: units})
    cfg = training.settled(cfg, "memory_check")
    check = Checkpoints("generation" if brain == "ea" else "episode", every)
    with tempfile.TemporaryDirectory() as folder:
        run = training.start(cfg, Path(folder) / "run")
        training.go(run, on_row=lambda row: check(row["index"] + 1))
    check.summary()


def window(ticks: int, speed: float, every: int, brain: str) -> None:
    import pyglet

    pyglet.options["headless"] = True
    pyglet.options["debug_gl"] = False
    from racer.ui.app import App, AppOptions

    app = App(AppOptions(brain=brain, speed=speed), visible=False)
    check = Checkpoints("tick", every)
    marks = iter(range(every, ticks + every, every))
    mark = next(marks)

    def on_frame() -> None:
        nonlocal mark
        while app.race.ticks_run >= mark:
            rss, peak = memory_mb()
            check.rows.append((mark, rss, peak))
            print(f"{mark:>10} {time.perf_counter() - check.start:>8.1f} {rss:>8.1f} "
                  f"{peak:>8.1f}", flush=True)
            mark = next(marks, ticks + every)

    result = app.run_frames(ticks=ticks, on_frame=on_frame)
    app.close()
    print(f"{result['frames']} frames, {result['ticks']} ticks "
          f"({result['ticks'] / 40 / 60:.1f} simulated minutes) in {result['wall_s']} s")
    check.summary()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=["ea", "td3", "window"])
    parser.add_argument("--units", type=int, help="ea: generations (1000), td3: episodes (300)")
    parser.add_argument("--every", type=int, help="a checkpoint every this many units or ticks")
    parser.add_argument("--config", help="a preset or TOML (default: the brain's preset)")
    parser.add_argument("--ticks", type=int, default=72_000,
                        help="window: ticks to run (72,000: 30 simulated minutes)")
    parser.add_argument("--speed", type=float, default=64.0, help="window: --speed")
    parser.add_argument("--brain", default="ea", help="window: the brain that drives")
    args = parser.parse_args()
    if args.what == "window":
        window(args.ticks, args.speed, args.every or args.ticks // 10, args.brain)
    else:
        units = args.units or (1000 if args.what == "ea" else 300)
        train(args.what, units, args.every or units // 10, args.config)


if __name__ == "__main__":
    sys.exit(main())
