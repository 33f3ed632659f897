"""`racer sweep SPEC --out DIR`: many seeds and settings as racer train runs on Ray Tune,
then a report."""

from __future__ import annotations

import argparse
import json
import sys

from racer.cli.common import PathArgument, hang_up_as_ctrl_c, positive
from racer.errors import RacerError

FAILED_TRIALS = 1
"""racer sweep's exit status when trials failed (the others' report is written all the
same); 2 is a user's mistake found before any trial ran, 0 a sweep whose trials all
finished (or that Ctrl+C stopped)."""


def add_parser(sub) -> None:
    sweep = sub.add_parser("sweep", help="train many seeds and settings on Ray, then report",
                           description="Run every setting of SPEC's grid for every seed as a "
                           "racer train run (DIR/runs/) and racer eval of its model, on Ray "
                           "Tune: a local Ray cluster of this machine's cores, or an existing "
                           "one with --address. Writes DIR/summary.csv, summary.md and "
                           "curves.png. Ctrl+C (or SIGHUP: a closed terminal) stops with the "
                           "finished trials kept; --resume "
                           "continues, running failed trials again. Exit status 1 when trials "
                           "failed (each named, the others reported), 2 for a spec, --address "
                           "or DIR that cannot run, before Ray starts.")
    sweep.add_argument("spec", metavar="SPEC", action=PathArgument,
                       help="the sweep spec, TOML (configs/sweeps/)")
    sweep.add_argument("--out", metavar="DIR", required=True, action=PathArgument,
                       help="the sweep's directory")
    sweep.add_argument("--address", metavar="ADDR",
                       help="an existing Ray cluster: auto (this machine's), HOST:PORT or "
                       "ray://HOST:PORT (default: RAY_ADDRESS, else a new local one)")
    sweep.add_argument("--workers", type=int,
                       help="trials at a time (default: one per core here; on a cluster, as "
                       "many as it has cores for)")
    sweep.add_argument("--resume", action="store_true", help="continue the sweep in DIR")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.add_argument("--json", action="store_true", help="print one JSON object")
    sweep.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from racer.files import read_text
    from racer.training.sweep import load_spec

    if args.workers is not None:
        positive(args.workers, "workers")
    spec = load_spec(args.spec)
    try:
        from racer.training.tune import run_sweep
    except ImportError as error:
        raise RacerError(f"racer sweep needs Ray Tune: pip install 'ray[tune]' ({error})"
                         ) from None
    with hang_up_as_ctrl_c():  # a closed terminal stops it as Ctrl+C does, gracefully
        summary = run_sweep(spec, read_text(args.spec, "a sweep spec"), Path(args.out),
                            address=args.address, workers=args.workers, resume=args.resume,
                            progress=not args.quiet)
    if args.json:
        print(json.dumps(summary))
    else:
        print(Path(summary["out"], "summary.md").read_text(), end="")
        print(f"{summary['finished']} of {summary['trials']} trials finished, "
              f"{summary['failed']} failed: {args.out}")
    if summary["finished"] + summary["failed"] < summary["trials"]:
        print(f"racer: the sweep stopped before its end; racer sweep {args.spec} --out "
              f"{args.out} --resume continues it", file=sys.stderr)
    if summary["failed"]:
        print(f"racer: {summary['failed']} of {summary['trials']} trials failed (each named "
              f"above); racer sweep {args.spec} --out {args.out} --resume runs them again",
              file=sys.stderr)
        return FAILED_TRIALS
    return 0
