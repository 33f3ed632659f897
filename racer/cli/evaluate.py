"""`racer eval`: score a model (or the pursuit driver) on tracks it never saw, one car a
track for 30 s."""

from __future__ import annotations

import argparse
import json

from racer.cli.common import PathArgument, brain_argument, load_model, report, seed
from racer.errors import RacerError


def add_parser(sub) -> None:
    from racer.agents import registry

    evaluate = sub.add_parser("eval", help="score a model on tracks it never saw",
                              description="One car, 30 s, on each of N seeded tracks (seeds "
                              "below those training uses). Prints mean, median, min, max "
                              "(checkpoints), lap_share, crash_share, tracks.")
    evaluate.add_argument("model", nargs="?", metavar="MODEL", action=PathArgument,
                          help="a run directory, a model.npz, or an original-game JSON save")
    brain_argument(evaluate, [k for k in registry.BRAINS
                              if not (k.trains or k.keyboard or k.watches)],
                   "a brain that needs no model: pursuit, the scripted driver")
    evaluate.add_argument("--final", action="store_true",
                          help="a run directory's latest model, not its best by validation")
    evaluate.add_argument("--tracks", type=int, default=30,
                          help="tracks (default 30, at most 10,000)")
    evaluate.add_argument("--seed", type=int, default=0, help="first track seed (default 0)")
    evaluate.add_argument("--track", metavar="FILE", action=PathArgument,
                          help="one track JSON or gates CSV instead")
    evaluate.add_argument("--json", action="store_true", help="print one JSON object")
    evaluate.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from racer.agents import registry
    from racer.config import Config
    from racer.track import Track
    from racer.training.evaluate import MAX_EVAL_TRACKS, evaluate, seeded_tracks

    if (args.model is None) == (args.brain is None):
        raise RacerError("eval takes a MODEL or --brain pursuit, one of the two")
    if not 1 <= args.tracks <= MAX_EVAL_TRACKS:
        raise RacerError(f"--tracks {args.tracks}: must be a whole number from 1 to "
                         f"{MAX_EVAL_TRACKS:,}")
    seed(args.seed)
    if args.track:
        tracks = [Track.from_file(args.track)]
    else:
        if not 0 <= args.seed or args.seed + args.tracks > 2**30:
            raise RacerError("--seed and --tracks: seeds must lie in [0, 2**30), below the "
                             "training seeds")
        tracks = seeded_tracks(args.tracks, args.seed)  # built as they race, 64 at a time
    if args.model is None:
        brain, model = registry.build(Config(), name=args.brain), None
    else:
        model, brain = load_model(args.model, args.final)
    result = evaluate(brain, tracks)
    if model is not None:
        result["model"] = str(model)
    if args.json:
        print(json.dumps(result))
    else:
        report({k: v for k, v in result.items() if k != "scores"}, False)
    return 0
