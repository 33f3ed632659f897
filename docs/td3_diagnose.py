"""What a trained TD3 / DDPG run's actor does on the unseen tracks, and what its critics
think of it: the numbers behind docs/RESULTS.md's account of why some seeds failed.

    .venv/bin/python docs/td3_diagnose.py runs/sweeps/td3_default/runs/setting0-seed1*

For each run and model (best.pt, model.pt): racer eval's score and crashes on the tracks of
seeds 0..29; the actor's mean steer and throttle; the share of ticks whose actions sit in
tanh's flat tail (|pre-activation| > 3, where the actor's gradient has all but vanished);
the critics' mean Q1(s, mu(s)) along the drive and Q1 - Q2 (their disagreement); and the
readings just before each crash (which sensor saw the wall: the failure's shape).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from racer.agents.learner import TD3, load_actor_state, load_critics_state
from racer.agents.td3 import load_payload
from racer.config import TD3Config
from racer.training.evaluate import evaluation_tracks
from racer.world import EPISODE_TICKS, World


def learner(path) -> TD3:
    payload = load_payload(path)
    config = TD3Config(actor_hidden=tuple(payload["actor_hidden"]),
                       critic_hidden=tuple(payload["critic_hidden"]),
                       twin_critics=payload["twin_critics"], memory=1)
    td3 = TD3(config)
    load_actor_state(td3.actor, payload["actor"])  # any version: the optimizers are not read
    load_critics_state(td3.critics, payload["critics"])
    return td3


def drive(td3: TD3, tracks) -> dict:
    scores, crashes, before_crash = [], [], []
    actions, saturated, q1, gap = [], [], [], []
    for track in tracks:
        world = World(track, 1, max_ticks=EPISODE_TICKS)
        obs, done, last = world.observe(), False, None
        while not done:
            s = obs.astype(np.float32)
            pre = td3.actor.nets[0].forward(s)
            a = np.tanh(pre)
            q = [float(net.forward(np.concatenate([s, a], axis=1))[0, 0])
                 for net in td3.critics.nets]
            q1.append(q[0])
            gap.append(q[0] - q[-1])
            saturated.append(float((np.abs(pre) > 3).any()))
            actions.append(a[0])
            last = obs[0].copy()
            obs, _, crashed, done = world.step(np.stack([a[:, 0], (a[:, 1] + 1) / 2], axis=1))
            if crashed[0]:
                before_crash.append(last)
        scores.append(int(world.score[0]))
        crashes.append(not world.alive[0])
    acts = np.array(actions)
    walls = np.array(before_crash) if before_crash else np.zeros((0, 6))
    return {"mean": np.mean(scores), "crashes": np.mean(crashes),
            "steer": acts[:, 0].mean(), "abs_steer": np.abs(acts[:, 0]).mean(),
            "throttle": ((acts[:, 1] + 1) / 2).mean(), "saturated": np.mean(saturated),
            "q1": np.mean(q1), "q1_minus_q2": np.mean(gap),
            "crash_readings": walls[:, :5].mean(axis=0) if len(walls) else None,
            "crash_speed": walls[:, 5].mean() if len(walls) else None}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--tracks", type=int, default=30)
    args = parser.parse_args()
    tracks = evaluation_tracks(args.tracks)
    print("run model | mean crashes | steer |steer| throttle saturated | Q1 Q1-Q2 | "
          "readings before a crash (left..right), speed")
    for run in args.runs:
        for name in ("best.pt", "model.pt"):
            try:
                r = drive(learner(f"{run}/{name}"), tracks)
            except Exception as error:  # a run without this file
                print(f"{run} {name}: {error}", file=sys.stderr)
                continue
            walls = ("" if r["crash_readings"] is None else
                     " ".join(f"{v:.2f}" for v in r["crash_readings"])
                     + f", {r['crash_speed']:.2f}")
            print(f"{run.rstrip('/').split('/')[-1]} {name} | {r['mean']:.1f} {r['crashes']:.0%} "
                  f"| {r['steer']:+.2f} {r['abs_steer']:.2f} {r['throttle']:.2f} "
                  f"{r['saturated']:.0%} | {r['q1']:.1f} {r['q1_minus_q2']:+.2f} | {walls}")


if __name__ == "__main__":
    main()
