"""`racer race MODEL [MODEL ...] [--pursuit] [--human] [--track FILE | --seed N] [--laps N]
[--grace SECONDS]`: what you trained, the pursuit driver and you, one car each on one
track. In the window by default (a start countdown, the leaderboard, the finish screen);
``--headless`` races at once and prints the results (``--json``: one object, the race's
``duration_s`` and ``results`` per car: position, name, checkpoints, laps, best_lap,
finish_s, crashed). A finished car stops at the line; the race ends when every car has
finished or crashed, or ``--grace`` s after the winner finished."""

from __future__ import annotations

import argparse
import json

from racer.errors import RacerError

GRACE_S = 10.0
"""--grace's default: racer.race.race.GRACE_S (not imported here: `racer --help` stays quick;
tests/test_race.py holds the two equal)."""


def add_parser(sub) -> None:
    race = sub.add_parser("race", help="race saved models, the pursuit driver and you",
                          description="Saved models of every kind, the pursuit driver and "
                          "you, one car each on one track, over some laps: in the window, or "
                          "with --headless at once, printing the results.")
    race.add_argument("models", nargs="*", metavar="MODEL",
                      help="run directories, model files of any kind, original-game JSON saves")
    race.add_argument("--pursuit", action="store_true", help="the scripted driver races too")
    race.add_argument("--human", action="store_true", help="you race too (arrow keys; the "
                      "window only)")
    where = race.add_mutually_exclusive_group()
    where.add_argument("--track", metavar="FILE", help="a track JSON or gates CSV")
    where.add_argument("--seed", type=int, default=0, help="the track's seed (default 0)")
    race.add_argument("--laps", type=int, default=3, help="laps to race (default 3)")
    race.add_argument("--grace", type=float, default=GRACE_S, metavar="SECONDS",
                      help="seconds the race goes on after the winner finishes (default "
                      f"{GRACE_S:g})")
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


def run(args: argparse.Namespace) -> int:
    from racer.race.lineup import lineup
    from racer.race.race import HeadlessRace, results_table

    if args.laps < 1:
        raise RacerError(f"--laps {args.laps}: must be a whole number of at least 1")
    if not 0 <= args.grace < float("inf"):
        raise RacerError(f"--grace {args.grace}: must be a number of seconds, 0 or more")
    track = race_track(args.track, args.seed)
    if not args.headless:
        from racer.ui.launch import launch_race

        launch_race(models=args.models, pursuit=args.pursuit, human=args.human, track=track,
                    laps=args.laps, grace_s=args.grace)
        return 0
    if args.human:
        raise RacerError("--human drives with the window's arrow keys: leave out --headless")
    race = HeadlessRace(lineup(args.models, args.pursuit), track, args.laps, args.grace)
    results = race.run()
    if args.json:
        print(json.dumps({"track_seed": track.seed, "laps": args.laps, "grace_s": args.grace,
                          "duration_s": race.duration_s, "results": results}))
    else:
        print(results_table(results) + f"\n\nthe race lasted {race.duration_s:.2f} s")
    return 0
