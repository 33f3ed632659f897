"""Does TD3 (or DDPG) learn as much in the real window as `racer train` does? (issue 26 §1)

window: the App in pyglet's headless mode (EGL), 1280 x 720, started as a user starts it:
the picker, the brain's number key, "]" up to the chosen speed, then frames as the event
loop runs them (App.run_frames(real_time=True): at most 60 a wall second, each of the wall
time since the last), the real page's frame-budget schedule (ticks, then the owed updates
in the frame's spare time) and the real drawing, until N episodes have ended; then S
saves the run (settling the updates still owed) into its own run directory.
headless: racer train's own code (train.start and train.go: Session.run, validation every
10 episodes into best.pt) on the same config, seed and episodes.

Both: the preset (td3 or ddpg) with td3.warmup = 1000, so that 50 episodes learn. The
actor is copied at the end of every 10th episode and of the last (the window's as it
drives then, its owed updates not all done); every copy, the saved final model (model.pt)
and, headless, the validation's best.pt are scored on evaluation tracks 0..19 (racer
eval's mean checkpoints). One JSON line a run: the numbers of docs/training.md#td3-in-the-window.

    .venv/bin/python docs/window_learning_check.py td3 window --episodes 50 --speed 4 0 1 2 3 4
    .venv/bin/python docs/window_learning_check.py td3 headless --episodes 50 0 1 2 3 4
    .venv/bin/python docs/window_learning_check.py summary window.jsonl headless.jsonl

The learning budget of a frame is wall-clock time, so the speed sets how many updates an
episode gets: at 4x an episode's drive takes a quarter of its 1x wall time, with a quarter
of its spare frame time for the updates it owes, where the machine keeps 4x (the JSON's
real_time_factor says what it kept; on a loaded 2-core machine, neither 4x nor 1x).
"""

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import pyglet

pyglet.options["headless"] = True

from pyglet.window import key  # noqa: E402

from racer.agents import registry  # noqa: E402
from racer.config import load_config  # noqa: E402
from racer.training import train  # noqa: E402
from racer.training.evaluate import evaluate, evaluation_tracks  # noqa: E402
from racer.ui.app import SPEEDS, App, AppOptions  # noqa: E402
from racer.ui.pace import TICK  # noqa: E402

EVERY = 10
"""Episodes between two copies of the actor that are scored."""


def config_of(brain: str, seed: int, episodes: int):
    return load_config(brain).with_overrides("run", seed=seed, episodes=episodes) \
        .with_overrides("td3", warmup=1000)


def marks_of(n: int) -> set[int]:
    """The episodes after which the actor is copied: every EVERY-th and the last."""
    return set(range(EVERY, n + 1, EVERY)) | {n}


def score(driver, tracks) -> float:
    return round(float(evaluate(driver, tracks)["mean"]), 2)


def press(window: App, symbol: int) -> None:
    """A key pressed and let go, through the window's event queue (tests/test_window.py)."""
    window.dispatch_event("on_key_press", symbol, 0)
    window.dispatch_event("on_key_release", symbol, 0)
    window.dispatch_events()


def window_run(brain: str, seed: int, n: int, speed, tracks, runs: Path) -> dict:
    config = config_of(brain, seed, n)
    app = App(AppOptions(runs=runs, config=config), visible=False)
    press(app, key._1 + [k.name for k in registry.BRAINS].index(brain))  # the picker's card
    race = app.race
    assert app.page is race and race.kind.name == brain, app.picker.message
    while SPEEDS[race.speed_index] != speed:  # "]" from the 1x a new mode starts at
        press(app, key.BRACKETRIGHT)
    session, learner = race.session, race.session.brain.learner
    copies, marks, due = [], [], marks_of(n)
    watch = {"pose": None, "since": time.perf_counter(), "still": 0.0, "owed": 0,
             "frame_at": time.perf_counter(), "longest_frame": 0.0}

    def on_frame() -> None:
        now, world = time.perf_counter(), session.world
        watch["longest_frame"] = max(watch["longest_frame"], now - watch["frame_at"])
        watch["frame_at"] = now
        pose = (len(session.races), world.tick)
        if pose != watch["pose"]:  # the pose drawn before lasted since it was first drawn
            watch["still"] = max(watch["still"], now - watch["since"])
            watch["pose"], watch["since"] = pose, now
        watch["owed"] = max(watch["owed"], session.owed)
        done = len(session.history)
        if done in due and done not in (m["episode"] for m in marks):
            copies.append(session.brain.driver())
            marks.append({"episode": done, "updates": learner.critic_updates,
                          "transitions": session.brain.transitions, "owed": session.owed})
            print(f"seed {seed}: episode {done}, {marks[-1]}", file=sys.stderr, flush=True)

    start, cpu, frames = time.perf_counter(), time.process_time(), 0
    while len(session.history) < n:
        frames += app.run_frames(frames=30, real_time=True, on_frame=on_frame)["frames"]
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    ticks = race.ticks_run  # (the pose drawn last lasted until now)
    watch["still"] = max(watch["still"], time.perf_counter() - watch["since"])
    settle = time.perf_counter()
    press(app, key.S)  # saves once the owed updates are done, frame by frame
    while race.pending:
        frames += app.run_frames(frames=1, real_time=True, on_frame=on_frame)["frames"]
    settle = time.perf_counter() - settle
    run_dir = race.run_dir
    assert run_dir is not None and (run_dir / "model.pt").is_file(), race.message
    app.close()
    scores = [score(d, tracks) for d in copies]
    final = score(registry.load_brain(run_dir, final=True), tracks)
    return {"brain": brain, "seed": seed, "schedule": "window", "speed": speed,
            "episodes": n, "updates": learner.critic_updates,
            "transitions_at_n": marks[-1]["transitions"],
            "updates_at_n": marks[-1]["updates"], "wall_s": round(wall), "cpu_s": round(cpu),
            "frames": frames, "fps": round(frames / wall, 1),
            "real_time_factor": round(ticks * TICK / wall, 2),
            "longest_still_s": round(watch["still"], 3), "max_owed_episodes": watch["owed"],
            "longest_frame_s": round(watch["longest_frame"], 3),
            "owed_at_marks": [m["owed"] for m in marks], "save_s": round(settle, 2),
            "scores_every_10": scores, "best": max(scores), "final": final,
            "load_1min": round(os.getloadavg()[0], 2), "run_dir": str(run_dir)}


def headless_run(brain: str, seed: int, n: int, tracks, runs: Path) -> dict:
    config = config_of(brain, seed, n)
    out = runs / f"{brain}-seed{seed}"
    run = train.start(train.settled(config, "check"), out)
    learner, copies, due = run.session.brain.learner, [], marks_of(n)

    def on_row(row: dict) -> None:
        if row["index"] + 1 in due:
            copies.append(run.session.brain.driver())

    start, cpu = time.perf_counter(), time.process_time()
    train.go(run, on_row=on_row)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    scores = [score(d, tracks) for d in copies]
    final = score(registry.load_brain(out, final=True), tracks)
    best_val = score(registry.load_brain(out), tracks)  # best.pt, by validation
    return {"brain": brain, "seed": seed, "schedule": "headless", "episodes": n,
            "updates": learner.critic_updates, "transitions": run.session.brain.transitions,
            "wall_s": round(wall), "cpu_s": round(cpu),
            "scores_every_10": scores, "best": max(scores), "final": final,
            "best_by_validation": best_val, "load_1min": round(os.getloadavg()[0], 2),
            "run_dir": str(out)}


def welch(a: list[float], b: list[float]) -> tuple[float, float, float]:
    """Welch's t of mean(a) - mean(b), its degrees of freedom and two-sided p (the t
    distribution's density integrated numerically: no scipy here)."""
    va, vb = statistics.variance(a) / len(a), statistics.variance(b) / len(b)
    t = (statistics.mean(a) - statistics.mean(b)) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)
    steps, x = 20000, abs(t)
    inner = sum(c * (1 + (x * (i + 0.5) / steps) ** 2 / df) ** (-(df + 1) / 2)
                for i in range(steps)) * x / steps
    return t, df, max(0.0, 1.0 - 2.0 * inner)


def summary(files: list[str]) -> None:
    """Per brain and schedule: the runs' best and final scores, mean and sd; window
    against headless (Welch's t), and whether the window's mean best lies within the
    headless runs' mean +- 1 sd."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for file in files:
        for line in Path(file).read_text().splitlines():
            if line.strip():
                run = json.loads(line)
                groups.setdefault((run["brain"], run["schedule"]), []).append(run)
    for (brain, schedule), runs in sorted(groups.items()):
        runs.sort(key=lambda r: r["seed"])
        for what in ("best", "final"):
            values = [r[what] for r in runs]
            print(f"{brain} {schedule} {what}: seeds {[r['seed'] for r in runs]} {values} "
                  f"mean {statistics.mean(values):.1f} sd {statistics.stdev(values):.1f}")
    for brain in sorted({b for b, _ in groups}):
        window, headless = groups.get((brain, "window")), groups.get((brain, "headless"))
        if not window or not headless:
            continue
        for what in ("best", "final"):
            a, b = [r[what] for r in window], [r[what] for r in headless]
            t, df, p = welch(a, b)
            low = statistics.mean(b) - statistics.stdev(b)
            high = statistics.mean(b) + statistics.stdev(b)
            print(f"{brain} {what}: window mean {statistics.mean(a):.1f}, headless "
                  f"{statistics.mean(b):.1f} +- sd {statistics.stdev(b):.1f} "
                  f"({low:.1f} .. {high:.1f}): within {low <= statistics.mean(a) <= high}; "
                  f"Welch t {t:.2f}, df {df:.1f}, p {p:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("brain", choices=("td3", "ddpg", "summary"),
                        help="summary: read the JSON lines files named instead")
    parser.add_argument("schedule", help="window or headless (summary: a JSON lines file)")
    parser.add_argument("seeds", nargs="+", help="run seeds (summary: more files)")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--speed", default="4", help="the window's speed: " +
                        ", ".join(map(str, SPEEDS)) + " (default 4)")
    args = parser.parse_args()
    if args.brain == "summary":
        summary([args.schedule, *args.seeds])
        return
    if args.schedule not in ("window", "headless"):
        parser.error(f"schedule {args.schedule!r}: allowed: window, headless")
    speed = next((s for s in SPEEDS if str(s) == args.speed), None)
    if speed is None:
        parser.error(f"--speed {args.speed}: allowed: {', '.join(map(str, SPEEDS))}")
    tracks = evaluation_tracks(20)
    for seed in map(int, args.seeds):
        runs = Path(tempfile.mkdtemp(prefix=f"racer-{args.brain}-{args.schedule}-{seed}-"))
        result = (window_run(args.brain, seed, args.episodes, speed, tracks, runs)
                  if args.schedule == "window"
                  else headless_run(args.brain, seed, args.episodes, tracks, runs))
        print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
