"""`racer train`: train a brain headless into a run directory, with a progress bar; Ctrl+C,
SIGTERM or SIGHUP stops after the current generation or episode, and --resume goes on."""

from __future__ import annotations

import argparse
import sys

from racer.cli.common import PathArgument, brain_argument, cars, off_the_terminal, positive, seed
from racer.errors import RacerError


def add_parser(sub) -> None:
    from racer.agents import registry

    train = sub.add_parser("train", help="train a brain headless, recording a run directory",
                           description="Train headless. Ctrl+C (or SIGTERM, or SIGHUP: a closed "
                           "terminal) stops after the "
                           "current generation or episode with everything saved; --resume DIR "
                           "continues it. One live run per directory.")
    brain_argument(train, [k for k in registry.BRAINS if k.trains],
                   "the brain that learns (default: the config's, else ea; --agent is the "
                   "old name)")
    train.add_argument("--config", metavar="NAME|TOML", action=PathArgument,
                       help="settings: a preset's name (ea_paper; see --list-configs) or a "
                       "TOML file (default: the preset named as --brain, else ea's)")
    train.add_argument("--list-configs", action="store_true",
                       help="list the presets that --config NAME takes, and stop")
    train.add_argument("--generations", type=int, help="EA generations (default 1000)")
    train.add_argument("--episodes", type=int, help="TD3 / DDPG episodes (default: the "
                       "config's; the td3 and ddpg presets: 300)")
    train.add_argument("--cars", type=int,
                       help="cars (EA: the population, 40; TD3 / DDPG: cars sharing a memory, 1)")
    train.add_argument("--seed", type=int, help="run seed: tracks, networks, mutations")
    train.add_argument("--out", metavar="DIR", action=PathArgument,
                       help="run directory (default runs/AGENT-seedN-TIME)")
    train.add_argument("--resume", metavar="DIR", action=PathArgument,
                       help="continue the run in DIR")
    train.add_argument("--track", metavar="FILE", action=PathArgument,
                       help="train on this track JSON or gates CSV")
    train.add_argument("--force", action="store_true",
                       help="delete the run in --out (every file of it) and start afresh")
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from racer.agents import registry
    from racer.config import load_config
    from racer.training import train
    from racer.training.rundir import default_run_dir

    if args.list_configs:
        from racer import presets

        width = max(map(len, presets.names()))
        for name in presets.names():
            print(f"{name:<{width}}  {presets.summary(name)}")
        return 0
    for name in ("generations", "episodes"):
        if getattr(args, name) is not None:
            positive(getattr(args, name), name)
    if args.cars is not None:
        cars(args.cars)
    seed(args.seed)
    if args.resume is not None:
        if (args.config or args.seed is not None or args.cars or args.out is not None or args.force
                or args.track or args.brain):
            raise RacerError("--resume takes the run's own settings: drop --config, --brain, "
                             "--seed, --cars, --track, --out and --force (--generations or "
                             "--episodes sets the total)")
        run = train.resume(args.resume, args.generations, args.episodes)
    else:
        from racer import presets

        # --brain td3 without --config trains the td3 preset (configs/td3.toml), and so on
        config_file = args.config or (args.brain if args.brain in presets.names() else None)
        source = config_file or "command line"
        config = load_config(config_file).with_overrides(
            "run", brain=args.brain, seed=args.seed, generations=args.generations,
            episodes=args.episodes, track=args.track)
        config = train.settled(config, source)
        if args.cars is not None:
            kind = registry.of_config(config)
            if kind.cars is None:
                raise RacerError(f"--cars: the brain {kind.name} has no setting for its cars")
            table, key = kind.cars
            config = config.with_overrides(table, **{key: args.cars}).check(source)
        out = default_run_dir(config.run.brain, config.run.seed) if args.out is None else args.out
        run = train.start(config, out, force=args.force)
    return train_loop(run, args.quiet)


def train_loop(run, quiet: bool) -> int:
    """racer train's loop: a progress bar, and Ctrl+C, SIGTERM or SIGHUP (a closed
    terminal) stopping after the current unit (a second Ctrl+C or SIGTERM stops at once)."""
    import signal

    from tqdm import tqdm

    from racer.files import os_reason
    from racer.training import train

    session, unit = run.session, run.unit
    stop = {"asked": False}

    hangup = getattr(signal, "SIGHUP", None)  # none on Windows

    def on_signal(signum, frame):
        if signum == hangup:
            off_the_terminal()
        if stop["asked"]:
            if signum == hangup:  # one hang-up, told by the kernel and by the shell
                return
            raise KeyboardInterrupt
        stop["asked"] = True
        name = "Ctrl+C" if signum == signal.SIGINT else signal.Signals(signum).name
        again = "SIGTERM" if signum == hangup else name
        print(f"\nracer: {name}: stopping after this {unit} ({again} again to stop now)",
              file=sys.stderr)

    stoppers = [signal.SIGINT, signal.SIGTERM] + ([hangup] if hangup is not None else [])
    previous = {s: signal.signal(s, on_signal) for s in stoppers}
    bar = tqdm(total=run.total, initial=session.index, disable=quiet, unit=f" {unit}s",
               dynamic_ncols=True, file=sys.stderr)
    column = session.brain.best_column
    best = max((r[column] for r in session.history.rows), default=0)

    def on_row(row: dict) -> None:
        nonlocal best
        best = max(best, row[column])
        bar.set_postfix_str(f"best {best}, max {row['max']}, mean {row['mean']:.1f}, "
                            f"{row['car_steps'] / max(row['wall_s'], 1e-9):,.0f} car-steps/s")
        bar.update(1)

    try:
        path = train.go(run, on_row, should_stop=lambda: stop["asked"])
    except OSError as error:
        raise RacerError(f"{os_reason(error)}; the run up to its last saved {unit} stays in "
                         f"{run.run_dir.path}: racer train --resume continues it") from None
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        bar.close()
    rows = session.history.rows
    print(f"{path}: {len(rows)} {unit}s, best {best}, last max {rows[-1]['max']} mean "
          f"{rows[-1]['mean']:.1f}" if rows else f"{path}: no {unit} finished")
    return 0
