"""Start the window: the one place that sets pyglet's options before pyglet.window loads."""

from __future__ import annotations

from pathlib import Path

from racer.errors import RacerError


def launch(*, brain: str | None, load: str | None, config, speed, track, headless: bool,
           final: bool = False,
           ticks: int | None = None, screenshot: str | None = None,
           debug: bool = False, antialias: str = "auto") -> dict | None:
    """Open the app. Headless: run ``ticks`` ticks (or draw the picker once) in frames of
    the wall clock's time, as the event loop's (``--speed 1`` is real time), save the
    screenshot, return the measured frames (a brain that learns by TD3 or DDPG: the
    episodes ended and the updates done); else run the event loop until the window
    closes. ``antialias``: multisampling, auto, on or off (display.gl_config)."""
    if screenshot is not None:
        shot = Path(screenshot)
        if shot.suffix.lower() != ".png" or not shot.parent.is_dir():
            raise RacerError(f"--screenshot {screenshot}: must be a .png path in an existing "
                             "directory")
    import pyglet

    pyglet.options["headless"] = headless
    # pyglet asks glGetError after every GL call unless told not to: 6% of the main
    # thread's time with 40 cars on a software renderer (py-spy; docs/window.md, Frame
    # rate). The user's window skips it; the tests, which open their own, keep it.
    pyglet.options["debug_gl"] = False
    from racer.ui.app import App, AppOptions

    options = AppOptions(brain=brain, load=load, final=final, config=config, speed=speed,
                         track=track, antialias=antialias)
    try:
        app = App(options, visible=not headless)
    except pyglet.window.NoSuchDisplayException as error:  # pragma: no cover - needs X
        raise RacerError(f"cannot open a window: {error}; try --headless") from None
    app.race.debug = debug
    if headless:
        racing = app.page is app.race
        result = app.run_frames(ticks=ticks if racing else None, frames=None if racing else 1,
                                real_time=racing)
        learner = getattr(app.race.session.brain, "learner", None) if app.race.run else None
        if learner is not None:  # TD3, DDPG: how far it learned while it drove
            result["episodes"] = len(app.race.session.history)
            result["updates"] = learner.critic_updates
        if screenshot is not None:
            app.screenshot(screenshot)
            result["screenshot"] = screenshot
        result["brain"] = app.race.kind.name if app.race.run else "picker"
        if app.page is app.picker and app.picker.message:
            result["message"] = app.picker.message
        app.close()
        return result
    pyglet.app.run(1 / 60)  # App.draw runs each frame's ticks, and skips an idle picker
    return None


def launch_race(*, models: list[str], pursuit: bool, human: bool, track, laps: int,
                grace_s: float = 10.0, time_limit_s: float | None = None) -> None:
    """Open the window on a race of these drivers (racer race without --headless)."""
    import pyglet

    from racer.agents import registry
    from racer.ui.display import display_available

    for model in models:  # a bad model fails here, in one line, before any window opens
        registry.load_brain(model)
    if not display_available():
        raise RacerError("racer race needs a display for its window; --headless races at "
                         "once and prints the results")
    pyglet.options["debug_gl"] = False  # as launch's
    from racer.ui.app import App, AppOptions, RaceSetup

    race = next(k.name for k in registry.BRAINS if k.races)
    options = AppOptions(brain=race, track=track,
                         race=RaceSetup(tuple(models), pursuit, human, laps, grace_s,
                                        time_limit_s))
    try:
        app = App(options)
    except pyglet.window.NoSuchDisplayException as error:  # pragma: no cover - needs X
        raise RacerError(f"cannot open a window: {error}; try --headless") from None
    if app.page is not app.race:
        raise RacerError(app.picker.message)
    pyglet.app.run(1 / 60)
