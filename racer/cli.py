"""The command line: `racer [play]`, `train`, `eval`, `plot`, `sweep`, `bench`. Every command
has --help.

User errors (RacerError) print one line, `racer: error: ...`, and exit with status 2; so do
the system's (OSError: a full disk, a read-only file system), naming the file and the reason.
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
    except OSError as error:
        from racer.files import os_reason

        print(f"racer: error: {os_reason(error)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("racer: interrupted", file=sys.stderr)
        return 130


def build_parser() -> argparse.ArgumentParser:
    from racer import __version__, race_cli
    from racer.agents import registry

    parser = argparse.ArgumentParser(
        prog="racer",
        description="Cars learn to race on random tile tracks. With no command: play.",
    )
    parser.add_argument("--version", action="version", version=f"racer {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    play = sub.add_parser("play", help="open the window: pick a brain, watch cars learn",
                          description="Open the window. Without --brain or --load it starts "
                          "at the picker (--headless: races the config's brain, else ea). F1 "
                          "in the window lists the keys.")
    _brain_argument(play, registry.BRAINS, "start this brain at once (--agent is the old name): "
                    + ", ".join(f"{k.name} ({k.title})" for k in registry.BRAINS))
    play.add_argument("--load", metavar="PATH",
                      help="watch this model: a run directory, model.npz or original save")
    play.add_argument("--final", action="store_true",
                      help="--load RUN: its latest model, not its best by validation")
    play.add_argument("--config", metavar="NAME|TOML",
                      help="settings, a preset's name or a TOML file, as racer train takes them "
                      "(default: the built-in ones)")
    play.add_argument("--seed", type=int, help="run and track seed (default: the config's, 0)")
    play.add_argument("--speed", default="1", choices=["0.5", "1", "2", "4", "8", "16", "32",
                                                       "64", "max"],
                      help="simulation speed (default 1); [ and ] change it in the window")
    play.add_argument("--track", metavar="FILE", help="a track JSON or gates CSV to race on")
    play.add_argument("--debug", action="store_true", help="start with the debug view (D) on")
    play.add_argument("--headless", action="store_true",
                      help="no screen: run in pyglet's headless mode (EGL), for CI and pictures")
    play.add_argument("--ticks", type=int, default=1200,
                      help="--headless: ticks to run, 40 per second (default 1200 = 30 s)")
    play.add_argument("--screenshot", metavar="PNG", help="--headless: save the last frame")
    play.add_argument("--json", action="store_true", help="--headless: print one JSON object")
    play.set_defaults(run=_play)

    train = sub.add_parser("train", help="train a brain headless, recording a run directory",
                           description="Train headless. Ctrl+C (or SIGTERM) stops after the "
                           "current generation or episode with everything saved; --resume DIR "
                           "continues it. One live run per directory.")
    _brain_argument(train, [k for k in registry.BRAINS if k.trains],
                    "the brain that learns (default: the config's, else ea; --agent is the "
                    "old name)")
    train.add_argument("--config", metavar="NAME|TOML",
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
    train.add_argument("--out", metavar="DIR", help="run directory (default runs/AGENT-seedN-TIME)")
    train.add_argument("--resume", metavar="DIR", help="continue the run in DIR")
    train.add_argument("--track", metavar="FILE", help="train on this track JSON or gates CSV")
    train.add_argument("--force", action="store_true",
                       help="delete the run in --out (every file of it) and start afresh")
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.set_defaults(run=_train)

    evaluate = sub.add_parser("eval", help="score a model on tracks it never saw",
                              description="One car, 30 s, on each of N seeded tracks (seeds "
                              "below those training uses). Prints mean, median, min, max "
                              "(checkpoints), lap_share, crash_share, tracks.")
    evaluate.add_argument("model", nargs="?", metavar="MODEL",
                          help="a run directory, a model.npz, or an original-game JSON save")
    _brain_argument(evaluate, [k for k in registry.BRAINS
                               if not (k.trains or k.keyboard or k.watches)],
                    "a brain that needs no model: pursuit, the scripted driver")
    evaluate.add_argument("--final", action="store_true",
                          help="a run directory's latest model, not its best by validation")
    evaluate.add_argument("--tracks", type=int, default=30, help="tracks (default 30)")
    evaluate.add_argument("--seed", type=int, default=0, help="first track seed (default 0)")
    evaluate.add_argument("--track", metavar="FILE", help="one track JSON or gates CSV instead")
    evaluate.add_argument("--json", action="store_true", help="print one JSON object")
    evaluate.set_defaults(run=_eval)

    race_cli.add_parser(sub)

    plot = sub.add_parser("plot", help="redraw a run's history.png",
                          description="Redraw RUN_DIR/history.png from its history.csv.")
    plot.add_argument("run_dir", metavar="RUN_DIR")
    plot.set_defaults(run=_plot)

    sweep = sub.add_parser("sweep", help="train many seeds and settings on Ray, then report",
                           description="Run every setting of SPEC's grid for every seed as a "
                           "racer train run (DIR/runs/) and racer eval of its model, on Ray "
                           "Tune: a local Ray cluster of this machine's cores, or an existing "
                           "one with --address. Writes DIR/summary.csv, summary.md and "
                           "curves.png. Ctrl+C stops with the finished trials kept; --resume "
                           "continues.")
    sweep.add_argument("spec", metavar="SPEC", help="the sweep spec, TOML (configs/sweeps/)")
    sweep.add_argument("--out", metavar="DIR", required=True, help="the sweep's directory")
    sweep.add_argument("--address", metavar="ADDR",
                       help="an existing Ray cluster (default: RAY_ADDRESS, else a local one)")
    sweep.add_argument("--workers", type=int,
                       help="trials at a time (default: one per core here; on a cluster, as "
                       "many as it has cores for)")
    sweep.add_argument("--resume", action="store_true", help="continue the sweep in DIR")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.add_argument("--json", action="store_true", help="print one JSON object")
    sweep.set_defaults(run=_sweep)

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
    bench.set_defaults(run=_bench)
    return parser


def _brain_argument(parser: argparse.ArgumentParser, kinds, help: str) -> None:
    """--brain NAME (and its old name --agent), its choices from the registry."""
    parser.add_argument("--brain", "--agent", dest="brain", metavar="NAME",
                        choices=[k.name for k in kinds], help=help)


def _train(args: argparse.Namespace) -> int:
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
            _positive(getattr(args, name), name)
    if args.cars is not None:
        _cars(args.cars)
    _seed(args.seed)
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
    return _train_loop(run, args.quiet)


def _train_loop(run, quiet: bool) -> int:
    """racer train's loop: a progress bar, and Ctrl+C or SIGTERM stopping after the current
    unit (a second one stops at once)."""
    import signal

    from tqdm import tqdm

    from racer.files import os_reason
    from racer.training import train

    session, unit = run.session, run.unit
    stop = {"asked": False}

    def on_signal(signum, frame):
        if stop["asked"]:
            raise KeyboardInterrupt
        stop["asked"] = True
        name = "Ctrl+C" if signum == signal.SIGINT else signal.Signals(signum).name
        print(f"\nracer: {name}: stopping after this {unit} ({name} again to stop now)",
              file=sys.stderr)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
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


def _eval(args: argparse.Namespace) -> int:
    from racer.agents import registry
    from racer.config import Config
    from racer.track import Track
    from racer.training.evaluate import evaluate, evaluation_tracks

    if (args.model is None) == (args.brain is None):
        raise RacerError("eval takes a MODEL or --brain pursuit, one of the two")
    _positive(args.tracks, "tracks")
    _seed(args.seed)
    if args.track:
        tracks = [Track.from_file(args.track)]
    else:
        if not 0 <= args.seed or args.seed + args.tracks > 2**30:
            raise RacerError("--seed and --tracks: seeds must lie in [0, 2**30), below the "
                             "training seeds")
        tracks = evaluation_tracks(args.tracks, args.seed)
    if args.model is None:
        brain, model = registry.build(Config(), name=args.brain), None
    else:
        model, brain = _load_model(args.model, args.final)
    result = evaluate(brain, tracks)
    if model is not None:
        result["model"] = str(model)
    if args.json:
        print(json.dumps(result))
    else:
        _report({k: v for k, v in result.items() if k != "scores"}, False)
    return 0


def _plot(args: argparse.Namespace) -> int:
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


def _positive(value: int, name: str) -> int:
    if value < 1:
        raise RacerError(f"--{name} {value}: must be a whole number of at least 1")
    return value


def _cars(value: int) -> int:
    from racer.config import MAX_NETWORKS

    if not 1 <= value <= MAX_NETWORKS:
        raise RacerError(f"--cars {value}: must be a whole number of at least 1 and at most "
                         f"{MAX_NETWORKS:,}")
    return value


def _seed(value: int | None) -> None:
    """Every --seed takes what a run seed takes (run.seed in a config)."""
    if value is not None and not 0 <= value < 2**31:
        raise RacerError(f"--seed {value}: must be a whole number in [0, 2**31)")


def _load_model(path: str, final: bool):
    """(the model file MODEL names, a brain driving with it); the loaders refuse a damaged
    file, or one of NaN weights, in one line naming it."""
    from racer.agents import registry

    return registry.model_path(path, final), registry.load_brain(path, final=final)


def _bench(args: argparse.Namespace) -> int:
    from racer import bench

    bench.checked(cars=args.cars, seconds=args.seconds, seed=args.seed, tracks=args.tracks,
                  envs=args.envs)
    if args.what == "env":  # it times racer.env, a layer above racer.bench
        from racer.env.bench import bench_env

        result = bench_env(envs=args.envs, seconds=args.seconds, seed=args.seed,
                           policy=args.policy)
    else:
        result = bench.run(args.what, cars=args.cars, seconds=args.seconds, seed=args.seed,
                           backend=args.backend, tracks=args.tracks, breakdown=args.breakdown)
    _report(result, args.json)
    return 0


def _play(args: argparse.Namespace) -> int:
    from racer.agents import registry
    from racer.config import load_config
    from racer.track import Track
    from racer.ui.display import display_available
    from racer.ui.launch import launch

    _positive(args.ticks, "ticks")
    _seed(args.seed)
    source = args.config or "command line"
    config = load_config(args.config).with_overrides("run", seed=args.seed, track=args.track)
    config.check(source)
    if args.load:
        _load_model(args.load, args.final)  # a bad model fails here, in one line
    track = Track.from_file(config.run.track) if config.run.track else None
    brain = registry.watcher().name if args.load else args.brain
    if args.headless and brain is None:  # no one to click the picker: the config's brain
        brain = registry.trainer(config, source).name
    speed = args.speed if args.speed == "max" else float(args.speed)
    if speed != "max" and speed.is_integer():
        speed = int(speed)
    if not args.headless and not display_available():
        from racer.training.demo import headless_demo

        print("racer: no display here (DISPLAY is not set), so no window: running the "
              "headless training demo instead. For a picture: racer play --headless "
              "--brain ea --screenshot race.png", file=sys.stderr)
        print(headless_demo(seed=config.run.seed, track=track))
        return 0
    result = launch(brain=brain, load=args.load, final=args.final, config=config, speed=speed,
                    track=track,
                    headless=args.headless, ticks=args.ticks, screenshot=args.screenshot,
                    debug=args.debug)
    if result is not None:
        if "message" in result:
            raise RacerError(result["message"])
        _report(result, args.json)
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from racer.files import read_text
    from racer.training.sweep import load_spec

    if args.workers is not None:
        _positive(args.workers, "workers")
    spec = load_spec(args.spec)
    try:
        from racer.training.tune import run_sweep
    except ImportError as error:
        raise RacerError(f"racer sweep needs Ray Tune: pip install 'ray[tune]' ({error})"
                         ) from None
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
    return 0


def _report(result: dict, as_json: bool) -> None:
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


if __name__ == "__main__":
    sys.exit(main())
