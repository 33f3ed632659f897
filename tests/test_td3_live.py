"""TD3 learns while you watch (pyglet's headless mode, the real App, real key events): after
a crash the next episode drives at once while the updates it owes run in each frame's
spare time; the HUD names the phase and which action is which; racer play --headless
--json says how far it learned."""

import json
import time

import pyglet

pyglet.options["headless"] = True

from pyglet.window import key  # noqa: E402
from test_window import at_max, make_app, press  # noqa: E402

from racer.cli import main  # noqa: E402
from racer.config import load_config  # noqa: E402
from racer.ui.app import SPEEDS  # noqa: E402

QUICK = {"learning_starts": 64, "batch_size": 64, "warmup": 64}
"""Learning from the first crash on (the presets wait for 1,000 transitions, 25 s at 1x)."""


def session_owing_updates():
    """A TD3 Session on the window's schedule, just after its first crash: the ended
    episode's updates are owed, not done."""
    from racer.agents import registry
    from racer.training import Session

    config = load_config("td3").with_overrides("run", seed=2).with_overrides(
        "td3", **QUICK, min_episode_updates=300)
    brain = registry.build(config)
    session = Session(brain, 2)
    session.defer_learning = True
    while not session.owed:
        session.tick()
    return config, session


def test_td3_at_1x_drives_on_while_the_owed_updates_run(tmp_path):
    """Each crash leaves ~940 updates owed (min_episode_updates 1000, about 1.5 ms each:
    seconds of work); done a slice a tick, as before, the car stood still for 46 to 67 s.
    Now the car never stands still for a second of the page's own work (its ticks and
    learning: a frame's drawing is the panels' and the GL's, slow here on a software
    renderer) and the updates grow while it drives."""
    config = load_config("td3").with_overrides("td3", **QUICK)
    window = make_app(tmp_path, brain="td3", config=config)
    assert window.race.speed_index == SPEEDS.index(1)
    race, learner = window.race, window.race.session.brain.learner
    still, longest, owed_frames, updates_while_moving = 0.0, 0.0, 0, 0
    last = None

    def frame() -> None:
        nonlocal still, longest, owed_frames, updates_while_moving, last
        world = race.session.world
        pose = (len(race.session.races), world.tick, float(world.x[0]), float(world.y[0]))
        if pose != last:
            longest, still = max(longest, still), 0.0
        owed_frames += race.session.owed > 0
        last = pose

    def update(dt: float) -> None:  # what the page does a frame, timed
        nonlocal still, updates_while_moving
        before, start = learner.critic_updates, time.perf_counter()
        page_update(dt)
        still += time.perf_counter() - start
        moved = race.session.world.tick != (last[1] if last else -1)
        updates_while_moving += (learner.critic_updates - before) * moved

    page_update, race.update = race.update, update
    started = time.perf_counter()
    while len(race.session.history) < 3 and time.perf_counter() - started < 60:
        window.run_frames(frames=20, real_time=True, on_frame=frame)
    assert len(race.session.history) >= 3  # crashes, each owing its updates
    assert owed_frames >= 10  # the owed updates ran over many frames, the car driving
    assert updates_while_moving >= 100  # (267 here, on a loaded machine, 2 cores for 3 jobs)
    assert max(longest, still) < 1.0
    window.close()


def test_td3_s_hud_names_the_phase_and_the_noisy_action(tmp_path):
    config = load_config("td3").with_overrides("td3", learning_starts=64, batch_size=64,
                                               warmup=200)
    window = make_app(tmp_path, width=1280, height=720, brain="td3", config=config)
    press(window, key.D)  # the debug view: the inputs and the car's action
    brain, hud = window.race.session.brain, window.race.panels.hud
    window.run_frames(frames=20)  # at 1x: a few ticks, far from the warm-up's 200
    assert brain.transitions < 200
    assert "phase: warm-up: random actions" in hud.text
    assert "random action (warm-up): steer" in hud.text
    window.race.speed_index = SPEEDS.index(16)
    while brain.transitions < 200:
        window.run_frames(frames=10)
    window.run_frames(frames=30, real_time=True)  # the HUD's words 10 times a second
    assert "phase: learning: " in hud.text and " updates/s" in hud.text
    assert "action with exploration noise: steer" in hud.text
    press(window, key.V)  # the network panel: the actor's output, without the noise
    window.run_frames(frames=10)
    assert window.race.panels.network.texts["steer"].startswith("actor output: steer ")
    window.close()


def test_play_headless_td3_says_its_episodes_updates_and_real_time_factor(tmp_path, capsys):
    config = tmp_path / "quick.toml"
    config.write_text("[td3]\n" + "".join(f"{k} = {v}\n" for k, v in QUICK.items()))
    assert main(["play", "--headless", "--brain", "td3", "--config", str(config), "--ticks",
                 "200", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["ticks"] >= 200 and result["episodes"] >= 1 and result["updates"] > 0
    # 200 ticks at 1x in frames of the wall clock: about 5 s of it
    assert 0.2 < result["real_time_factor"] <= 1.2 and result["wall_s"] >= 200 / 40 * 0.8


def test_the_window_s_schedule_writes_the_row_at_the_crash_and_owes_its_updates():
    """defer_learning: the row counts the episode's owed updates as done, the next episode
    begins on the next tick, and learn() does those updates later, oldest first."""
    _, session = session_owing_updates()
    row, learner = session.history.last, session.brain.learner
    assert row["updates"] > learner.critic_updates  # counted, not yet done
    session.tick()
    assert session.world.tick == 1  # the next episode drives at once
    assert session.learn(0.0) and session.owed == 1  # one update, the rest still owed
    session.settle()
    assert session.owed == 0 and learner.critic_updates >= row["updates"]


def test_a_save_does_the_owed_updates_first_so_the_run_resumes_with_them(tmp_path):
    """A window run saved while its ended episodes still owe updates (S, going back, closing
    the window) writes the learner after those updates, not before."""
    from racer.agents import registry
    from racer.ui.runs import WindowRun

    config, session = session_owing_updates()
    row, brain = session.history.last, session.brain
    assert brain.learner.critic_updates < row["updates"]
    run = WindowRun(registry.kind("td3"), config, session, tmp_path / "runs")
    assert run.save() is not None
    assert session.owed == 0 and brain.learner.critic_updates >= row["updates"]


def test_behind_the_drive_slows_then_waits_for_the_learner_with_the_view_drawn_on(tmp_path):
    """A learner left without bound fell 19 to 34 episodes behind on a busy machine and
    the real window's runs scored half of racer train's (docs/training.md#td3-in-the-window):
    now, while two ended episodes owe updates, a frame runs one tick at most; with three,
    the car waits (the frames go on, the HUD says why) while the learner catches up."""
    config = load_config("td3").with_overrides("td3", **QUICK, min_episode_updates=6000)
    window = make_app(tmp_path, brain="td3", config=config)
    at_max(window)
    race, ticks, longest = window.race, {2: [], 3: []}, 0.0
    before = {"ticks": 0, "owed": 0, "at": time.perf_counter()}

    def frame() -> None:
        nonlocal longest
        if before["owed"] > 1:
            ticks[min(before["owed"], 3)].append(race.ticks_run - before["ticks"])
            assert race.message.startswith("the car ")
            assert "for the learner: " in race.message
        now = time.perf_counter()
        longest = max(longest, now - before["at"])
        before.update(ticks=race.ticks_run, owed=race.session.owed, at=now)

    started, learner = time.perf_counter(), race.session.brain.learner
    while time.perf_counter() - started < 60 and len(ticks[3]) < 5:
        window.run_frames(frames=5, on_frame=frame)
        assert race.session.owed <= 3
    updates = learner.critic_updates
    window.run_frames(frames=5, on_frame=frame)
    assert ticks[2] and max(ticks[2]) <= 1 and sum(ticks[2]) > 0  # slowed, driving
    assert len(ticks[3]) >= 5 and max(ticks[3]) == 0  # waited, frame by frame,
    assert learner.critic_updates > updates  # the learner catching up meanwhile
    assert longest < 1.0  # never one long stall
    window.close()


def test_s_and_esc_wait_for_the_owed_updates_with_the_view_drawn_on(tmp_path):
    """S saved at once, doing every owed update first: the view stood still for 4 to 215 s
    on a busy machine. Now S (and Esc, which saves too) waits, frame by frame, the HUD
    saying so, and saves once the learner has caught up."""
    config = load_config("td3").with_overrides("td3", **QUICK, min_episode_updates=400)
    window = make_app(tmp_path, brain="td3", config=config)
    at_max(window)
    race = window.race
    while not race.session.owed:
        window.run_frames(frames=1)
    press(window, key.S)
    assert race.pending == "save" and "saving once the learner has caught up" in race.message
    ticks, longest, frames = race.ticks_run, 0.0, 0
    while race.pending and frames < 2000:
        start = time.perf_counter()
        window.run_frames(frames=1)
        longest, frames = max(longest, time.perf_counter() - start), frames + 1
    assert not race.pending and race.session.owed == 0 and frames > 1
    assert race.ticks_run == ticks  # the car waited for the save
    assert race.message.startswith("saved ") and race.run.run_dir is not None
    assert (race.run.run_dir / "model.pt").is_file()
    assert longest < 1.0  # frame by frame, never one long stall
    while not race.session.owed:
        window.run_frames(frames=1)
    press(window, key.ESCAPE)
    assert window.page is race and race.pending == "leave"
    while window.page is race and frames < 4000:
        window.run_frames(frames=1)
        frames += 1
    assert window.page.name == "picker" and "td3" in window.kept
    assert window.kept["td3"].session.owed == 0
    window.close()
