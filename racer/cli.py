"""The command line: `racer [play]`, `racer bench sim`. Every command has --help.

User errors (RacerError) print one line, `racer: error: ...`, and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys

from racer.errors import RacerError


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["play", *(argv or [])])
    try:
        return args.run(args)
    except RacerError as error:
        print(f"racer: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("racer: interrupted", file=sys.stderr)
        return 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="racer",
        description="Cars learn to race on random tile tracks. With no command: play.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    play = sub.add_parser("play", help="race on a track (headless demo until the window lands)",
                          description="Race one seeded track: the scripted pursuit driver and "
                          "random networks, headless. The desktop window comes with the app.")
    play.add_argument("--seed", type=int, default=0, help="track seed (default 0)")
    play.add_argument("--cars", type=int, default=40, help="cars on the track (default 40)")
    play.add_argument("--ticks", type=int, default=1200,
                      help="ticks to run, 40 per second (default 1200 = 30 s)")
    play.add_argument("--track", metavar="FILE", help="a track JSON or gates CSV instead of a seed")
    play.add_argument("--json", action="store_true", help="print one JSON object")
    play.set_defaults(run=_play)

    bench = sub.add_parser("bench", help="measure the simulation's speed on one core",
                           description="Benchmarks, on one core.")
    bench.add_argument("what", choices=["sim"],
                       help="sim: 40 cars of random networks, car-steps and ticks per second")
    bench.add_argument("--cars", type=int, default=40, help="cars per world (default 40)")
    bench.add_argument("--seconds", type=float, default=3.0, help="wall time (default 3)")
    bench.add_argument("--seed", type=int, default=0, help="first track and network seed")
    bench.add_argument("--backend", choices=["auto", "numba", "numpy"], default="auto",
                       help="the compiled tick (numba) or the numpy reference (default auto)")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.set_defaults(run=_bench)
    return parser


def _positive(value: int, name: str) -> int:
    if value < 1:
        raise RacerError(f"--{name} {value}: must be a whole number of at least 1")
    return value


def _bench(args: argparse.Namespace) -> int:
    from racer.bench import bench_sim

    _positive(args.cars, "cars")
    if not args.seconds > 0:
        raise RacerError(f"--seconds {args.seconds}: must be a positive number")
    result = bench_sim(cars=args.cars, seconds=args.seconds, seed=args.seed,
                       backend=args.backend)
    _report(result, args.json)
    return 0


def _play(args: argparse.Namespace) -> int:
    from racer.demo import headless_race

    _positive(args.cars, "cars")
    _positive(args.ticks, "ticks")
    result = headless_race(seed=args.seed, cars=args.cars, ticks=args.ticks, track_file=args.track)
    if args.json:
        print(json.dumps(result))
    else:
        print(result["summary"])
    return 0


def _report(result: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(result))
        return
    width = max(map(len, result))
    for key, value in result.items():
        shown = f"{value:,}" if isinstance(value, int) else value
        print(f"{key:<{width}}  {shown}")


if __name__ == "__main__":
    sys.exit(main())
