"""`racer [play]`: the window, where you pick a brain and watch it learn or race (or, with
--headless, the same loop without a screen, for CI and pictures)."""

from __future__ import annotations

import argparse
import sys

from racer.cli.common import PathArgument, brain_argument, load_model, positive, report, seed
from racer.errors import RacerError
from racer.ui.display import ANTIALIAS


def add_parser(sub) -> None:
    from racer.agents import registry

    play = sub.add_parser("play", help="open the window: pick a brain, watch cars learn",
                          description="Open the window. Without --brain or --load it starts "
                          "at the picker (--headless: races the config's brain, else ea). F1 "
                          "in the window lists the keys.")
    brain_argument(play, registry.BRAINS, "start this brain at once (--agent is the old name): "
                   + ", ".join(f"{k.name} ({k.title})" for k in registry.BRAINS))
    play.add_argument("--load", metavar="PATH", action=PathArgument,
                      help="watch this model: a run directory, model.npz or original save")
    play.add_argument("--final", action="store_true",
                      help="--load RUN: its latest model, not its best by validation")
    play.add_argument("--config", metavar="NAME|TOML", action=PathArgument,
                      help="settings, a preset's name or a TOML file, as racer train takes them "
                      "(default: the built-in ones)")
    play.add_argument("--seed", type=int, help="run and track seed (default: the config's, 0)")
    play.add_argument("--speed", default="1", choices=["0.5", "1", "2", "4", "8", "16", "32",
                                                       "64", "max"],
                      help="simulation speed (default 1); [ and ] change it in the window")
    play.add_argument("--track", metavar="FILE", action=PathArgument,
                      help="a track JSON or gates CSV to race on")
    play.add_argument("--debug", action="store_true", help="start with the debug view (D) on")
    play.add_argument("--antialias", default="auto", choices=ANTIALIAS,
                      help="multisampling (smooth edges): auto (default: on unless the GL "
                      "renderer draws on the CPU, as Mesa's llvmpipe does, where it costs "
                      "half the frame rate), on or off")
    play.add_argument("--headless", action="store_true",
                      help="no screen: run in pyglet's headless mode (EGL), for CI and pictures")
    play.add_argument("--ticks", type=int, default=1200,
                      help="--headless: ticks to run, 40 per second (default 1200 = 30 s)")
    play.add_argument("--screenshot", metavar="PNG", action=PathArgument,
                      help="--headless: save the last frame")
    play.add_argument("--json", action="store_true", help="--headless: print one JSON object")
    play.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from racer.agents import registry
    from racer.config import load_config
    from racer.track import Track
    from racer.ui.display import display_available
    from racer.ui.launch import launch

    positive(args.ticks, "ticks")
    seed(args.seed)
    source = args.config or "command line"
    config = load_config(args.config).with_overrides("run", seed=args.seed, track=args.track)
    config.check(source)
    if args.load:
        load_model(args.load, args.final)  # a bad model fails here, in one line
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
                    debug=args.debug, antialias=args.antialias)
    if result is not None:
        if "message" in result:
            raise RacerError(result["message"])
        report(result, args.json)
    return 0
