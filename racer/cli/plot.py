"""`racer plot RUN_DIR`: redraw a run's history.png from its history.csv."""

from __future__ import annotations

import argparse

from racer.cli.common import PathArgument
from racer.errors import RacerError


def add_parser(sub) -> None:
    plot = sub.add_parser("plot", help="redraw a run's history.png",
                          description="Redraw RUN_DIR/history.png from its history.csv.")
    plot.add_argument("run_dir", metavar="RUN_DIR", action=PathArgument)
    plot.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from racer.training.history import History, plot_history

    run_dir = Path(args.run_dir)
    if not run_dir.is_dir():
        raise RacerError(f"{run_dir}: no such run directory")
    history = History.read_csv(run_dir / "history.csv")
    if not len(history):
        raise RacerError(f"{run_dir / 'history.csv'}: no rows to plot yet")
    figure = run_dir / "history.png"
    plot_history(history, figure, title=run_dir.name)
    print(figure)
    return 0
