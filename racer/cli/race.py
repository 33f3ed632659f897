"""`racer race MODEL [MODEL ...] [--pursuit] [--human] [--track FILE | --seed N] [--laps N]
[--grace SECONDS] [--time-limit SECONDS] [--config TOML]`: what you trained, the pursuit
driver and you, one car each on one track. In the window by default (a start countdown,
the leaderboard, the finish screen); ``--headless`` races at once and prints the results
(``--json``: one object, the race's ``duration_s``, ``time_limit_s``, ``grace_s`` and
``results`` per car: position, name, checkpoints, laps, best_lap, finish_s, crashed). A
finished car stops at the line; the race ends when every car has finished or crashed,
``--grace`` s after the winner finished, or at the time limit. The time limit and grace
are the options', else the ``[race]`` table's of ``--config`` (the window's Race card's
settings), else 45 s a lap and 10 s."""

from __future__ import annotations

import argparse
import json
import sys

from racer.cli.common import PathArgument
from racer.errors import RacerError

GRACE_S = 10.0
"""--grace's default: racer.race.race.GRACE_S (not imported here: `racer --help` stays quick;
tests/test_race.py holds the two equal)."""
TIME_PER_LAP, MAX_TIME_LIMIT_S = 45.0, 3600.0
"""--time-limit's default a lap, and its most: racer.race.race's (held equal the same way)."""


def add_parser(sub) -> None:
    race = sub.add_parser("race", help="race saved models, the pursuit driver and you",
                          description="Saved models of every kind, the pursuit driver and "
                          "you, one car each on one track, over some laps: in the window, or "
                          "with --headless at once, printing the results.")
    race.add_argument("models", nargs="*", metavar="MODEL", action=PathArgument,
                      help="run directories, model files of any kind, original-game JSON saves")
    race.add_argument("--pursuit", action="store_true", help="the scripted driver races too")
    race.add_argument("--human", action="store_true", help="you race too (arrow keys; the "
                      "window only)")
    where = race.add_mutually_exclusive_group()
    where.add_argument("--track", metavar="FILE", action=PathArgument,
                       help="a track JSON or gates CSV")
    where.add_argument("--seed", type=int, default=0, help="the track's seed (default 0)")
    race.add_argument("--laps", type=int, default=3, help="laps to race (default 3)")
    race.add_argument("--grace", type=float, metavar="SECONDS",
                      help="seconds the race goes on after the winner finishes (default: "
                      f"--config's [race] grace_s, else {GRACE_S:g})")
    race.add_argument("--time-limit", type=float, metavar="SECONDS",
                      help="seconds the race may last, at most "
                      f"{MAX_TIME_LIMIT_S:g} (default: --config's [race] time_limit_s, else "
                      f"{TIME_PER_LAP:g} a lap)")
    race.add_argument("--config", metavar="NAME|TOML", action=PathArgument,
                      help="settings, a preset's name or a TOML file: its [race] table gives "
                      "the time limit and grace (the window's Race card's settings)")
    race.add_argument("--headless", action="store_true",
                      help="no window: race at once and print the results")
    race.add_argument("--json", action="store_true", help="--headless: print one JSON object")
    race.set_defaults(run=run)


def race_track(track_file: str | None, seed: int):
    from racer.track import Track, generate_track

    if track_file:
        return Track.from_file(track_file)
    if not 0 <= seed < 2**31:
        raise RacerError(f"--seed {seed}: must be a whole number in [0, 2**31)")
    return generate_track(seed)


def limits(args: argparse.Namespace) -> tuple[float | None, float]:
    """(time limit, grace), s: the options', else --config's [race] table's, else None (45
    s a lap) and GRACE_S; each checked (RacerError naming the option or the config's key)."""
    from racer.race.race import limit_ticks

    time_limit_s, grace_s = args.time_limit, args.grace
    if time_limit_s is not None:
        limit_ticks(time_limit_s)
    if args.config is not None:
        from racer.config import load_config

        race = load_config(args.config).race  # checked: [race] within its ranges
        time_limit_s = race.time_limit_s if time_limit_s is None else time_limit_s
        grace_s = race.grace_s if grace_s is None else grace_s
    grace_s = GRACE_S if grace_s is None else grace_s
    if not 0 <= grace_s < float("inf"):
        raise RacerError(f"--grace {grace_s:g}: must be a number of seconds, 0 or more")
    return time_limit_s, grace_s


def run(args: argparse.Namespace) -> int:
    from racer.race.lineup import lineup
    from racer.race.race import HeadlessRace, lasted, results_table

    if args.laps < 1:
        raise RacerError(f"--laps {args.laps}: must be a whole number of at least 1")
    time_limit_s, grace_s = limits(args)
    track = race_track(args.track, args.seed)
    if not args.headless:
        from racer.ui.launch import launch_race

        launch_race(models=args.models, pursuit=args.pursuit, human=args.human, track=track,
                    laps=args.laps, grace_s=grace_s, time_limit_s=time_limit_s)
        return 0
    if args.human:
        raise RacerError("--human drives with the window's arrow keys: leave out --headless")
    race = HeadlessRace(lineup(args.models, args.pursuit), track, args.laps, grace_s,
                        time_limit_s=time_limit_s)
    results = run_with_progress(race)
    if args.json:
        print(json.dumps({"track_seed": track.seed, "laps": args.laps, "grace_s": grace_s,
                          "time_limit_s": race.time_limit_s, "duration_s": race.duration_s,
                          "results": results}))
    else:
        print(results_table(results) + "\n\n" + lasted(race.duration_s, race.time_limit_s))
    return 0


def run_with_progress(race) -> list[dict]:
    """Race to the end, with a bar of the race's time on stderr where that is a terminal (a
    race of 100,000 laps runs to its time limit, 3600 s: a minute or more)."""
    from tqdm import tqdm

    world = race.world
    with tqdm(total=world.max_ticks, unit=" ticks", disable=None, leave=False,
              dynamic_ncols=True, file=sys.stderr, desc="racing") as bar:
        while not race.step():
            if world.tick % 200 == 0:
                bar.update(world.tick - bar.n)
    return race.record.results(world)
