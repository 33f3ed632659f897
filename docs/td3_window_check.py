"""Does TD3 learn as much in the window as headless? N episodes of the td3 preset (warm-up
1000 transitions, so that 50 episodes learn) run headless, in racer train's order
(Session.run), or on the window's schedule (Session.defer_learning: an episode's owed
updates run during the next one, at most U a tick, as a window's spare frame time would
allow), same seeds; the actor scored on eval tracks 0..19 (mean checkpoints) every 10
episodes. One JSON line a run: the numbers of docs/training.md#td3-in-the-window.

    .venv/bin/python docs/td3_window_check.py 50 0 0 1 2 3 4     # headless
    .venv/bin/python docs/td3_window_check.py 50 16 0 1 2 3 4    # window, 16 a tick

U = 0 runs headless. 16 owed updates a tick at 1x is a 60 fps window whose frames have
about 11 ms to spare, at about 1 ms an update.
"""

import json
import sys
import time

from racer.agents import registry
from racer.config import load_config
from racer.training import Session
from racer.training.evaluate import evaluate, evaluation_tracks


def score(brain, tracks) -> float:
    driver = brain.driver()
    return round(float(evaluate(driver, tracks)["mean"]), 2) if driver is not None else 0.0


def run(n: int, per_tick: int, seed: int, tracks) -> dict:
    config = load_config("td3").with_overrides("run", seed=seed).with_overrides(
        "td3", warmup=1000)
    brain = registry.build(config)
    session = Session(brain, seed)
    session.defer_learning = per_tick > 0
    start, scores = time.perf_counter(), []
    while len(session.history) < n:
        if not session.defer_learning:
            session.run(1)
        else:
            done = len(session.history)
            while len(session.history) == done:
                session.tick()
                for _ in range(per_tick):  # learn(0.0): one owed update
                    if not session.owed:
                        break
                    session.learn(0.0)
        if len(session.history) % 10 == 0:
            scores.append(score(brain, tracks))
    return {"seed": seed, "schedule": "window" if per_tick else "headless",
            "per_tick": per_tick, "episodes": n, "updates": brain.learner.critic_updates,
            "owed_episodes": session.owed, "scores_every_10": scores, "final": scores[-1],
            "wall_s": round(time.perf_counter() - start)}


def main() -> None:
    n, per_tick, seeds = int(sys.argv[1]), int(sys.argv[2]), map(int, sys.argv[3:])
    tracks = evaluation_tracks(20)
    for seed in seeds:
        print(json.dumps(run(n, per_tick, seed, tracks)), flush=True)


if __name__ == "__main__":
    main()
