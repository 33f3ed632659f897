"""The command line: `racer [play]`, `train`, `eval`, `race`, `plot`, `sweep`, `bench`, one
module a sub-command (each with ``add_parser(sub)`` and ``run(args)``). Every command has
--help.

User errors (RacerError) print one line, `racer: error: ...`, and exit with status 2; so do
the system's (OSError: a full disk, a read-only file system), naming the file and the reason.
"""

from __future__ import annotations

import argparse
import sys

from racer.errors import RacerError


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)  # a PathArgument refuses an empty path here
        if args.command is None:
            args = parser.parse_args(["play", *(argv or [])])
        return args.run(args)
    except RacerError as error:
        print(f"racer: error: {error}", file=sys.stderr)
        return 2
    except OSError as error:
        from racer.files import os_reason

        print(f"racer: error: {os_reason(error)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("racer: interrupted", file=sys.stderr)
        return 130


def build_parser() -> argparse.ArgumentParser:
    """The whole command line (the docs' command reference is made from it)."""
    from racer import __version__
    from racer.cli import bench, evaluate, play, plot, race, sweep, train

    parser = argparse.ArgumentParser(
        prog="racer",
        description="Cars learn to race on random tile tracks. With no command: play.",
    )
    parser.add_argument("--version", action="version", version=f"racer {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in (play, train, evaluate, race, plot, sweep, bench):
        command.add_parser(sub)
    return parser
