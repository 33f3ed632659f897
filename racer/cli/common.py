"""What several sub-commands share: the --brain option, checks of counts and seeds, loading
a model, printing a result, a hang-up (SIGHUP) survived."""

from __future__ import annotations

import argparse
import json
import signal
from collections.abc import Iterator
from contextlib import contextmanager

from racer.errors import RacerError


def brain_argument(parser: argparse.ArgumentParser, kinds, help: str) -> None:
    """--brain NAME (and its old name --agent), its choices from the registry."""
    parser.add_argument("--brain", "--agent", dest="brain", metavar="NAME",
                        choices=[k.name for k in kinds], help=help)


class PathArgument(argparse.Action):
    """An argument that names a file or directory (``action=PathArgument``; ``nargs`` as
    any): an empty one, which the system reads as no file or as the working directory
    ("" is falsy, so ``--config ""`` would read as no --config), or one holding a NUL byte
    (no file has such a name) is refused as it is parsed, a RacerError naming the option."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        name = option_string or self.metavar or self.dest
        for value in values if isinstance(values, list) else [values]:
            if value is None:
                continue
            if not value:
                raise RacerError(f"{name} '': an empty path; allowed: {self.metavar or 'a path'}"
                                 ", not empty (. is the working directory)")
            if "\0" in value:
                raise RacerError(f"{name} {value!r}: a path holding a NUL byte; allowed: "
                                 f"{self.metavar or 'a path'} without one")
        setattr(namespace, self.dest, values)


def positive(value: int, name: str) -> int:
    if value < 1:
        raise RacerError(f"--{name} {value}: must be a whole number of at least 1")
    return value


def cars(value: int) -> int:
    from racer.config import MAX_NETWORKS

    if not 1 <= value <= MAX_NETWORKS:
        raise RacerError(f"--cars {value}: must be a whole number of at least 1 and at most "
                         f"{MAX_NETWORKS:,}")
    return value


def seed(value: int | None) -> None:
    """Every --seed takes what a run seed takes (run.seed in a config)."""
    if value is not None and not 0 <= value < 2**31:
        raise RacerError(f"--seed {value}: must be a whole number in [0, 2**31)")


def load_model(path: str, final: bool):
    """(the model file MODEL names, a brain driving with it); the loaders refuse a damaged
    file, or one of NaN weights, in one line naming it."""
    from racer.agents import registry

    return registry.model_path(path, final), registry.load_brain(path, final=final)


def report(result: dict, as_json: bool) -> None:
    """A result as one JSON object, or as aligned ``key  value`` lines."""
    if as_json:
        print(json.dumps(result))
        return
    width = max(map(len, result))
    for key, value in result.items():
        shown = f"{value:,}" if isinstance(value, int) else value
        if isinstance(value, list):  # the races: one line each would flood; --json has them
            shown = f"{len(value)}" + (f" (maxima {', '.join(str(r['max']) for r in value)})"
                                       if value and isinstance(value[0], dict) else "")
        print(f"{key:<{width}}  {shown}")


def off_the_terminal() -> None:
    """Point stdout and stderr at /dev/null where they are a terminal (a character device):
    after a hang-up (a closed terminal or ssh session, SIGHUP) every write to it fails
    with EIO, and the run must still save, draw and print its end. A file or a pipe stays
    (the log of ``racer train > log 2>&1``)."""
    import os
    import stat

    for fd in (1, 2):  # what Python has buffered for them goes to /dev/null too
        try:
            if stat.S_ISCHR(os.fstat(fd).st_mode):
                null = os.open(os.devnull, os.O_WRONLY)
                os.dup2(null, fd)
                os.close(null)
        except OSError:  # already closed: nothing to write to
            pass


@contextmanager
def hang_up_as_ctrl_c() -> Iterator[None]:
    """Within: SIGHUP (a closed terminal or ssh session) does what Ctrl+C does, for a
    command whose Ctrl+C another library handles (Ray Tune stops a sweep gracefully on
    SIGINT): the terminal's streams go to /dev/null, then SIGINT is raised."""
    hangup = getattr(signal, "SIGHUP", None)
    if hangup is None:  # Windows
        yield
        return

    def on_hangup(signum, frame):
        off_the_terminal()
        signal.raise_signal(signal.SIGINT)

    previous = signal.signal(hangup, on_hangup)
    try:
        yield
    finally:
        signal.signal(hangup, previous)
