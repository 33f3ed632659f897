"""`racer bench sim|env|per|td3`: how fast the simulation, the vector env, prioritized
replay and TD3's updates run here, on one core (racer/bench/)."""

from __future__ import annotations

import argparse

from racer.cli.common import report


def add_parser(sub) -> None:
    bench = sub.add_parser("bench", help="measure the simulation's speed on one core",
                           description="Benchmarks, on one core.")
    bench.add_argument("what", choices=["sim", "env", "per", "td3"],
                       help="sim: 40 cars of random networks a track, car-steps and ticks per "
                       "second; env: the vector env against gymnasium's SyncVectorEnv, "
                       "env-steps per second; per: one prioritized sample + priority update "
                       "of 512, at 10k and 1M stored; td3: TD3 updates per second at batch 512")
    bench.add_argument("--cars", type=int, default=40, help="cars a track (default 40)")
    bench.add_argument("--tracks", type=int, default=1, help="sim: tracks in one World (1)")
    bench.add_argument("--envs", type=int, default=64, help="env: sub-envs (default 64)")
    bench.add_argument("--policy", choices=["steady", "random"], default="steady",
                       help="env: a reactive driver (long episodes) or random actions")
    bench.add_argument("--seconds", type=float, default=3.0, help="wall time (default 3)")
    bench.add_argument("--seed", type=int, default=0, help="first track and network seed")
    bench.add_argument("--backend", choices=["auto", "numba", "numpy"], default="auto",
                       help="the compiled tick (numba) or the numpy reference (default auto)")
    bench.add_argument("--breakdown", action="store_true",
                       help="sim: also split the time into a cost a tick and a cost a live "
                       "car, for World.step and the networks, and a fresh track's cost")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from racer import bench

    bench.checked(cars=args.cars, seconds=args.seconds, seed=args.seed, tracks=args.tracks,
                  envs=args.envs)
    result = bench.run(args.what, cars=args.cars, seconds=args.seconds, seed=args.seed,
                       backend=args.backend, tracks=args.tracks, envs=args.envs,
                       policy=args.policy, breakdown=args.breakdown)
    report(result, args.json)
    return 0
