"""The window as a viewer uses it, race after race (pyglet's headless mode, real key and
mouse events through the window's queue): every brain keeps driving after its first race,
Esc keeps a training run, the track keys, Drive yourself's crash, the pacing, the HUD."""

import json

import numpy as np
import pyglet
import pytest

pyglet.options["headless"] = True

from pyglet.window import key  # noqa: E402

from racer.agents import registry  # noqa: E402
from racer.cli import main  # noqa: E402
from racer.track import generate_track  # noqa: E402
from racer.ui.app import SPEEDS, App, AppOptions  # noqa: E402


def make_app(tmp_path, width=480, height=320, **options) -> App:
    return App(AppOptions(runs=tmp_path / "runs", width=width, height=height, **options),
               visible=False)


def press(window: App, symbol: int) -> None:
    window.dispatch_event("on_key_press", symbol, 0)
    window.dispatch_event("on_key_release", symbol, 0)
    window.dispatch_events()


def at_max(window: App) -> None:
    window.race.training_view = True  # no track drawing: the races go faster
    window.race.speed_index = len(SPEEDS) - 1


def races(window: App, n: int) -> list[dict]:
    while len(window.race.session.races) < n:
        window.run_frames(frames=10)
    return window.race.session.races


def trained_run(tmp_path):
    run = tmp_path / "runs" / "a"
    assert main(["train", "--generations", "2", "--out", str(run), "--quiet"]) == 0
    return run


def test_the_pursuit_driver_drives_every_race_not_only_the_first(tmp_path):
    window = make_app(tmp_path, brain="pursuit")
    at_max(window)
    first, *later = races(window, 3)[:3]
    assert first["max"] >= 20
    assert all(r["max"] > first["max"] / 2 for r in later), window.race.session.races
    assert len({r["track_seed"] for r in window.race.session.races[:3]}) == 3  # three tracks
    window.close()


@pytest.mark.parametrize("brain", ["ea", "td3", "human", "watch"])
def test_every_brain_races_on_after_its_first_race(tmp_path, brain):
    if brain == "watch":
        trained_run(tmp_path)
    window = make_app(tmp_path, brain=brain)
    at_max(window)
    done = races(window, 2)
    assert done[1]["track_seed"] != done[0]["track_seed"]
    assert window.race.session.world.tick < window.race.session.world.max_ticks
    window.close()


def test_esc_keeps_a_training_run_saves_it_and_picking_it_again_resumes(tmp_path):
    window = make_app(tmp_path, brain="ea")
    at_max(window)
    while len(window.race.session.history) < 2:
        window.run_frames(frames=10)
    session, generations = window.race.session, len(window.race.session.history)
    press(window, key.ESCAPE)
    assert window.page.name == "picker" and "ea" in window.kept
    saved = window.kept["ea"].run_dir
    assert (saved / "model.npz").is_file()  # saved on the way out
    assert (saved / "history.csv").read_text().count("\n") == 1 + generations
    assert "pick it again to resume" in window.picker.message
    number = [k.name for k in registry.BRAINS].index("ea")
    press(window, key._1 + number)
    assert window.page.name == "race" and window.race.session is session
    assert len(window.race.session.history) == generations and "resumed" in window.race.message
    window.close()


def test_closing_the_window_saves_the_runs_it_kept(tmp_path):
    window = make_app(tmp_path, brain="ea")
    at_max(window)
    while not len(window.race.session.history):
        window.run_frames(frames=10)
    window.dispatch_event("on_close")
    window.dispatch_events()
    saved = list((tmp_path / "runs").glob("window-ea-*/model.npz"))
    assert len(saved) == 1


def test_every_run_saves_into_a_directory_of_its_own(tmp_path, monkeypatch):
    """EA kept and saved (its directory A), then TD3, then EA again with another
    population, the window closed: three directories, each with its own run's files. The
    clock is held still, as when runs are named in the same second."""
    import time

    from racer.config import load_config

    monkeypatch.setattr(time, "strftime", lambda *args: "20250101-000000")
    runs = tmp_path / "runs"
    window = make_app(tmp_path, brain="ea")
    at_max(window)
    while not len(window.race.session.history):
        window.run_frames(frames=10)
    generations = len(window.race.session.history)
    press(window, key.ESCAPE)  # EA kept, saved in A
    first = window.kept["ea"].run_dir
    assert (first / "model.npz").is_file()
    number = {k.name: i for i, k in enumerate(registry.BRAINS)}
    press(window, key._1 + number["td3"])
    assert window.race.kind.name == "td3" and window.race.run_dir is None  # not A
    window.run_frames(frames=20)
    press(window, key.ESCAPE)  # TD3 kept and saved
    for _ in range(number["td3"] - number["ea"]):  # up to the EA card, its settings
        press(window, key.UP)
    press(window, key.TAB)  # population: 40 -> 50 networks
    press(window, key.RIGHT)
    press(window, key.ENTER)
    assert window.race.session.brain.n_cars == 50 and window.race.run_dir is None
    at_max(window)
    while not len(window.race.session.history):
        window.run_frames(frames=10)
    window.dispatch_event("on_close")
    window.dispatch_events()
    saved = {p: load_config(p / "config.toml") for p in runs.iterdir()}
    assert len(saved) == 3
    assert [(c.run.brain, c.evolution.population) for p, c in sorted(saved.items())
            if c.run.brain == "ea"] == [("ea", 40), ("ea", 50)]
    assert saved[first].evolution.population == 40  # A still holds the first EA run's
    assert (first / "history.csv").read_text().count("\n") == 1 + generations
    td3 = next(p for p, c in saved.items() if c.run.brain == "td3")
    assert (td3 / "model.pt").is_file() and not (td3 / "model.npz").exists()
    assert not (first / "model.pt").exists()


def test_r_races_the_same_track_again_and_t_a_new_one(tmp_path):
    window = make_app(tmp_path, brain="pursuit")
    window.run_frames(frames=30)
    track = window.race.session.world.track
    press(window, key.R)
    assert window.race.session.world.track is track and window.race.session.world.tick == 0
    assert "the same track again" in window.race.message
    press(window, key.T)
    assert window.race.session.world.track.seed != track.seed
    window.close()


def test_g_then_a_seed_and_enter_races_that_track_and_the_hud_shows_it(tmp_path):
    window = make_app(tmp_path, brain="pursuit")
    window.run_frames(frames=3)
    press(window, key.G)
    for digit in "1234":
        press(window, key._0 + int(digit))
    assert "1234_" in window.race.message
    press(window, key.ENTER)
    assert window.race.typing is None and window.race.session.world.track.seed == 1234
    assert "track seed 1234" in window.race.status_lines()
    press(window, key.G)
    press(window, key._5)
    press(window, key.ESCAPE)  # cancels; the race stays
    assert window.page.name == "race" and window.race.session.world.track.seed == 1234
    window.close()


def test_drive_yourself_says_a_crash_and_waits_for_a_key(tmp_path):
    window = make_app(tmp_path, brain="human")
    window.race.speed_index = SPEEDS.index(4)
    window.dispatch_event("on_key_press", key.UP, 0)
    window.dispatch_event("on_key_press", key.LEFT, 0)
    while not window.race.waiting:
        window.run_frames(frames=10)
        assert window.race.session.world.tick < 1200
    assert window.race.waiting == "crashed" and "crashed after" in window.race.message
    ticks = window.race.ticks_run
    window.run_frames(frames=20)
    assert window.race.ticks_run == ticks and not window.race.session.world.alive[0]  # it waits
    press(window, key.SPACE)
    window.run_frames(frames=5)
    assert not window.race.waiting and window.race.session.world.alive[0]  # the next race is on
    window.close()


def test_a_car_selected_while_paused_brings_the_camera(tmp_path):
    window = make_app(tmp_path, brain="ea")
    window.run_frames(frames=90)
    press(window, key.P)
    world = window.race.session.world
    camera = window.race.camera
    target = int(np.argmax(np.hypot(world.x - camera.x, world.y - camera.y)))
    for _ in range((target - window.race.selected) % world.n_cars):
        press(window, key.RIGHT)
    assert window.race.selected == target
    before = np.hypot(world.x[target] - camera.x, world.y[target] - camera.y)
    window.run_frames(frames=60)
    after = np.hypot(world.x[target] - camera.x, world.y[target] - camera.y)
    assert before > 50 and after < before / 10
    window.close()


def test_an_idle_picker_is_not_redrawn(tmp_path):
    window = make_app(tmp_path)
    drawn = []
    window.push_handlers(on_draw=lambda: drawn.append(1))

    def frame() -> None:  # as pyglet.app.run does it, 60 times a second
        window.draw(1 / 60)
        window.dispatch_events()

    for _ in range(5):  # the first frame, and the window's own events at its opening
        frame()
    first = len(drawn)
    for _ in range(60):
        frame()
    assert first >= 1 and len(drawn) == first  # nothing changed: nothing drawn
    press(window, key.DOWN)
    frame()
    assert len(drawn) == first + 1
    window.close()


def test_the_training_view_says_what_it_is_and_how_to_leave(tmp_path):
    window = make_app(tmp_path, brain="ea")
    press(window, key.N)
    window.run_frames(frames=2)
    hud = window.race.panels.hud
    assert "TRAINING VIEW" in hud.text and "N shows it again" in hud.text
    window.close()


def test_the_hud_says_checkpoints_in_words_and_marks_a_crashed_car(tmp_path):
    window = make_app(tmp_path, brain="ea")
    window.run_frames(frames=3)
    assert any("1 checkpoint on this track" in line for line in window.race.status_lines())
    while window.race.session.world.alive.all():
        window.run_frames(frames=5)
    press(window, key.P)
    window.race.selected = int(np.flatnonzero(~window.race.session.world.alive)[0])
    window.race.follow_leader = False
    assert any("CRASHED" in line for line in window.race.status_lines())
    window.close()


def chart_after_a_generation(tmp_path, width: int, height: int):
    window = make_app(tmp_path, brain="ea", width=width, height=height)
    at_max(window)
    while not len(window.race.session.history):
        window.run_frames(frames=10)
    window.run_frames(frames=1)
    return window


def test_the_chart_has_numbers_after_one_generation(tmp_path):
    window = chart_after_a_generation(tmp_path, 1280, 720)
    done = len(window.race.session.history)
    chart = window.race.panels.chart
    assert [t.text for t in chart.x_ticks] == [str(i) for i in range(1, done + 1)]
    assert len(chart.y_ticks) >= 2 and any("max" in t.text for t in chart.legend)
    window.close()


def test_the_chart_is_laid_out_from_the_window_size_each_frame(tmp_path):
    """(A headless window cannot be resized: two sizes side by side instead.)"""
    big = chart_after_a_generation(tmp_path, 1280, 720)
    small = chart_after_a_generation(tmp_path, 800, 600)
    for window in (big, small):
        right = window.race.panels.chart.x_axis.x2
        assert window.width * 0.6 < right < window.width
    assert small.race.panels.chart.x_axis.x2 < big.race.panels.chart.x_axis.x2
    big.close()
    small.close()


def test_the_speed_line_shows_the_real_time_factor_beside_the_one_asked(tmp_path):
    window = make_app(tmp_path, brain="ea")
    window.race.speed_index = SPEEDS.index(16)
    window.run_frames(frames=70)
    line = next(line for line in window.race.status_lines() if line.startswith("speed"))
    assert line.startswith("speed 16x (real ") and "fps" in line
    press(window, key.P)  # paused: nothing ticks, so no real speed to show
    window.run_frames(frames=2)
    line = next(line for line in window.race.status_lines() if line.startswith("speed"))
    assert line.startswith("speed 16x ") and "real" not in line
    window.close()


def test_the_leaderboard_ranks_the_cars_with_the_leader_first(tmp_path):
    window = make_app(tmp_path, brain="ea", width=1280, height=720)
    window.run_frames(frames=200)
    rows = window.race.standings()
    assert rows[0]["rank"] == 1 and rows[0]["car"] == window.race.session.world.leader
    assert [r["rank"] for r in rows[:8]] == list(range(1, 9))
    window.close()


def test_play_headless_json_reports_the_races_it_ran(capsys):
    assert main(["play", "--headless", "--brain", "pursuit", "--ticks", "2500",
                 "--speed", "max", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert len(result["races"]) == 2
    for race in result["races"]:
        assert set(race) == {"track_seed", "max", "mean"} and race["max"] >= 20


def test_settings_chosen_in_the_picker_build_the_run_and_go_into_its_config(tmp_path):
    from racer.config import load_config

    window = make_app(tmp_path, width=1280, height=720)
    window.draw(1 / 60)
    assert window.picker.kinds[window.picker.selected].name == "ea"
    press(window, key.TAB)  # into the settings panel; the first row: population
    press(window, key.RIGHT)  # one step up: 40 -> 50 networks
    press(window, key.ENTER)
    assert window.page.name == "race" and window.race.session.brain.n_cars == 50
    at_max(window)
    while not len(window.race.session.history):
        window.run_frames(frames=10)
    press(window, key.S)
    assert load_config(window.race.run_dir / "config.toml").evolution.population == 50
    window.close()


def test_watch_lists_the_runs_found_and_names_the_model_it_drives(tmp_path):
    older = trained_run(tmp_path)
    newer = tmp_path / "runs" / "b"
    assert main(["train", "--generations", "1", "--out", str(newer), "--quiet"]) == 0
    window = make_app(tmp_path, width=1280, height=720)
    number = [k.name for k in registry.BRAINS].index("watch")
    window.picker.selected = number
    window.picker.refresh_runs()
    assert [r.path for r in window.picker.runs] == [newer, older]  # newest first
    press(window, key.TAB)
    press(window, key.DOWN)  # the older run
    press(window, key.ENTER)
    assert window.page.name == "race" and window.race.model.parent == older
    assert f"model {window.race.model}" in window.race.status_lines()
    window.close()


def test_the_hud_text_grows_with_the_window(tmp_path):
    sizes = []
    for width, height in ((800, 600), (1920, 1080)):
        window = make_app(tmp_path, brain="ea", width=width, height=height)
        window.run_frames(frames=2)
        sizes.append(window.race.panels.hud.font_size)
        window.close()
    assert sizes[1] > 1.5 * sizes[0]


def race_window(tmp_path, models=(), human=False, laps=1):
    from racer.ui.app import RaceSetup

    race = next(k.name for k in registry.BRAINS if k.races)
    return make_app(tmp_path, brain=race, width=1280, height=720,
                    race=RaceSetup(tuple(map(str, models)), True, human, laps))


def countdown_text(window: App) -> str:
    window.switch_to()
    window.on_draw()  # the page draws its countdown
    return window.race.countdown_label.text


def test_a_race_counts_down_names_its_drivers_and_ends_on_the_finish_screen(tmp_path):
    run = trained_run(tmp_path)
    window = race_window(tmp_path, [run], human=True)
    assert window.race.session.brain.names == ["EA g2 s0", "pursuit", "you"]
    assert countdown_text(window) == "3" and window.race.countdown_label.font_size >= 100
    window.run_frames(frames=70)
    assert window.race.ticks_run == 0 and countdown_text(window) == "2"  # none moves before GO
    window.run_frames(frames=120)
    assert window.race.ticks_run > 0 and countdown_text(window) in ("GO!", "")
    names = {r["name"] for r in window.race.standings()}
    assert names == {"EA g2 s0", "pursuit", "you"}
    window.race.speed_index = len(SPEEDS) - 1
    while not window.race.waiting:
        window.run_frames(frames=10)
    assert window.race.waiting == "finished" and window.overlay.visible == "results"
    assert "Race over" in window.overlay.text and "pursuit" in window.overlay.text
    lines = window.overlay.text.splitlines()
    assert lines[3].split()[:2] == ["1", "pursuit"]  # it lapped first
    record, world = window.race.record, window.race.session.world
    results = record.results(world)
    board = window.race.standings()  # the leaderboard agrees with the results
    assert [(r["rank"], r["name"]) for r in board] == [(x["position"], x["name"])
                                                       for x in results]
    winner = record.first_finish  # you stood still: the race ended its grace after the winner
    assert world.tick - winner == 10 * 40 and world.tick < world.max_ticks
    assert board[0]["finished"] and not world.alive[1] and world.speed[1] == 0  # parked
    window.race.selected = 1  # the HUD tells a parked car from a crashed one
    status = "\n".join(window.race.status_lines())
    assert "finished 1 of 3" in status and "car 2: FINISHED" in status
    laps_done = int(record.results(world)[0]["laps"])  # its laps, not "lap" the one after
    assert f"{laps_done} lap{'s' if laps_done > 1 else ''} done" in status
    track = window.race.session.world.track
    press(window, key.R)  # again on this track, after a countdown
    assert window.race.session.world.track is track and window.race.countdown > 0
    assert window.overlay.visible == ""
    window.close()


def through_countdown(window: App) -> None:
    while window.race.countdown > 0:
        window.run_frames(frames=10)


def finish_screen(window: App) -> None:
    at_max(window)
    through_countdown(window)
    while window.race.waiting != "finished":
        window.run_frames(frames=10)


def test_in_a_race_you_drive_the_camera_follows_your_car_and_the_arrows_drive_it(tmp_path):
    window = race_window(tmp_path, human=True)
    you = window.race.session.brain.keyboard_car
    assert window.race.selected == you and not window.race.follow_leader
    through_countdown(window)
    window.dispatch_event("on_key_press", key.UP, 0)  # held: accelerates, not the leader
    window.run_frames(frames=40)
    world, camera = window.race.session.world, window.race.camera
    assert world.speed[you] > 5 and window.race.selected == you
    assert not window.race.follow_leader
    press(window, key.RIGHT)  # steers; the camera stays on your car
    window.run_frames(frames=60)
    assert window.race.selected == you
    assert (camera.x, camera.y) == pytest.approx((world.x[you], world.y[you]), abs=80)
    window.close()


def test_in_a_race_without_you_the_arrows_choose_the_car_followed(tmp_path):
    run = trained_run(tmp_path)
    window = race_window(tmp_path, [run], human=False)
    press(window, key.RIGHT)
    assert window.race.selected == 1 and not window.race.follow_leader
    press(window, key.UP)
    assert window.race.follow_leader
    window.close()


def test_esc_in_the_countdown_goes_back_to_the_picker(tmp_path):
    window = race_window(tmp_path, human=True)
    window.run_frames(frames=30)
    assert window.race.countdown > 0
    press(window, key.ESCAPE)
    assert window.page.name == "picker" and window.overlay.visible == ""
    window.close()


def test_the_finish_screen_s_keys_do_what_it_says(tmp_path):
    window = race_window(tmp_path)
    finish_screen(window)
    assert "Esc: the picker" in window.overlay.text
    press(window, key.F1)  # the help over it; Esc closes the help: the results again
    assert window.overlay.visible == "help"
    press(window, key.ESCAPE)
    window.run_frames(frames=1)
    assert window.page.name == "race" and window.overlay.visible == "results"
    seed = window.race.session.world.track.seed
    press(window, key.SPACE)  # any key: a new track, after a countdown
    assert window.race.session.world.track.seed != seed and window.race.countdown > 0
    assert not window.race.waiting and window.overlay.visible == ""
    finish_screen(window)
    press(window, key.ESCAPE)  # Esc: the picker
    assert window.page.name == "picker" and window.overlay.visible == ""
    window.close()


def test_drive_yourself_counts_down_and_its_clock_starts_at_go(tmp_path):
    window = make_app(tmp_path, brain="human")
    assert countdown_text(window) == "3"
    window.dispatch_event("on_key_press", key.UP, 0)  # a key before GO moves nothing
    window.run_frames(frames=150)
    world = window.race.session.world
    assert world.tick == 0 and window.race.ticks_run == 0 and world.speed[0] == 0
    window.run_frames(frames=60)  # GO at frame 180: 30 frames, 20 ticks since
    assert world.tick == window.race.ticks_run == 20
    window.close()


def test_the_speed_is_kept_per_mode_and_a_new_mode_starts_at_1x(tmp_path):
    names = [k.name for k in registry.BRAINS]
    window = make_app(tmp_path, brain="pursuit")
    press(window, key.BRACKETRIGHT)
    press(window, key.BRACKETRIGHT)
    assert SPEEDS[window.race.speed_index] == 4
    press(window, key.ESCAPE)
    press(window, key._1 + names.index("human"))  # the picker's card: Drive yourself
    assert window.race.kind.name == "human" and SPEEDS[window.race.speed_index] == 1
    assert "1x" in " ".join(window.race.status_lines())
    press(window, key.ESCAPE)
    press(window, key._1 + names.index("pursuit"))
    assert window.race.kind.name == "pursuit" and SPEEDS[window.race.speed_index] == 4
    window.close()


def test_racer_race_opens_the_window_only_where_there_is_a_display(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["race", "--pursuit"]) == 2
    assert "needs a display" in capsys.readouterr().err


def test_drive_yourself_races_your_ghost_on_a_track_you_lapped(tmp_path):
    from racer.race.ghost import Ghost

    window = make_app(tmp_path, brain="human")
    track = window.race.session.world.track
    poses = np.column_stack([np.linspace(track.spawn[0], track.spawn[0] + 300, 50),
                             np.full(50, track.spawn[1]), np.zeros(50)])
    Ghost(poses, 50 / 40).save(track)
    press(window, key.R)  # the same track again: the ghost is there now
    window.run_frames(ticks=20)  # after the countdown
    sprite = window.race.scene.ghost_view.sprites[0]
    assert (sprite.x, sprite.y) == pytest.approx(tuple(poses[19, :2]))
    assert sprite.opacity < 255 or sprite.color[3] < 255  # translucent
    window.close()


def test_the_minimap_keys_and_a_click_on_it_move_the_camera(tmp_path):
    window = make_app(tmp_path, brain="pursuit", width=1280, height=720)
    window.run_frames(frames=5)
    minimap = window.race.panels.minimap
    assert window.race.panels.show_minimap and minimap.builds == 1
    track = window.race.session.world.track
    far = track.checkpoints[len(track.checkpoints) // 2]  # across the track from the start
    x, y = minimap.map_points(np.array([far[0]]), np.array([far[1]]))[0]
    window.dispatch_event("on_mouse_press", x, y, 1, 0)
    window.dispatch_events()
    assert window.race.camera.free
    assert (window.race.camera.x, window.race.camera.y) == pytest.approx(tuple(far), abs=40)
    press(window, key.HOME)  # the whole track on screen
    left, bottom, right, top = track.bounds
    for px, py in ((left, bottom), (right, top)):
        sx = (px - window.race.camera.x) * window.race.camera.zoom + window.width / 2
        sy = (py - window.race.camera.y) * window.race.camera.zoom + window.height / 2
        assert 0 <= sx <= window.width and 0 <= sy <= window.height
    press(window, key.M)
    assert not window.race.panels.show_minimap
    window.close()


def editing_a_race_s_track(tmp_path):
    """The pursuit driver's race, then E: the editor on its track; (window, track)."""
    window = make_app(tmp_path, brain="pursuit", width=1280, height=720)
    window.run_frames(frames=3)
    track = window.race.session.world.track
    press(window, key.E)
    return window, track


def test_e_opens_the_track_in_the_editor_and_race_this_races_it(tmp_path):
    window, track = editing_a_race_s_track(tmp_path)
    assert window.page.name == "editor" and window.editor.track is not None
    assert np.array_equal(window.editor.track.gates, track.gates)
    press(window, key.S)  # saved under runs/../tracks, never over another file
    saved = sorted((tmp_path / "tracks").glob("track-*.json"))
    assert len(saved) == 1 and "saved" in window.editor.message
    press(window, key.R)  # race this
    assert window.page.name == "race" and window.race.record is not None
    assert np.array_equal(window.race.session.world.track.gates, track.gates)
    window.close()


def test_the_picker_opens_an_empty_editor_and_esc_comes_back(tmp_path):
    window = make_app(tmp_path, width=1280, height=720)
    press(window, key.E)
    assert window.page.name == "editor" and window.editor.track is None
    window.draw(1 / 60)
    press(window, key.ESCAPE)
    assert window.page.name == "picker"
    window.close()


def test_td3_at_16x_keeps_every_frame_short_even_when_an_episode_ends(tmp_path):
    """An episode that crashes early still owes its learner hundreds of updates (about
    0.6 ms each): the window does them in each frame's time left, the next episode driving
    meanwhile (Session.learn)."""
    import time

    from racer.config import load_config
    from racer.ui.pace import FRAME_BUDGET

    config = load_config("td3").with_overrides("td3", learning_starts=64, batch_size=64)
    window = make_app(tmp_path, brain="td3", config=config)
    window.race.speed_index = SPEEDS.index(16)
    window.race.training_view = True
    longest, spanned = 0.0, 0
    while window.race.session.brain.learner.critic_updates < 3000:
        start = time.perf_counter()
        window.update(1 / 60)
        longest = max(longest, time.perf_counter() - start)
        spanned += window.race.session.owed > 0  # a frame ended with updates still owed
    assert len(window.race.session.history) >= 2  # episodes ended, their updates owed and done
    assert spanned >= 10  # the owed updates ran over many frames, not in one
    # (all at once, one frame took 456 ms here; a slice at a time, 15 ms, 86 ms on a busy
    # CI machine: the bound leaves room for a loaded machine)
    assert longest < 20 * FRAME_BUDGET
    window.close()


def test_train_on_this_goes_to_the_picker_and_the_brain_picked_trains_on_the_track(tmp_path):
    window, track = editing_a_race_s_track(tmp_path)
    press(window, key.E)  # train on this: choose who learns
    assert window.page.name == "picker" and "edited track" in window.picker.message
    number = [k.name for k in registry.BRAINS].index("td3")
    press(window, key._1 + number)
    assert window.page.name == "race" and window.race.kind.name == "td3"
    assert np.array_equal(window.race.session.world.track.gates, track.gates)
    window.close()


def test_editing_a_track_keeps_a_paused_run_on_its_own_track(tmp_path):
    window = make_app(tmp_path, brain="ea", width=1280, height=720)
    window.run_frames(frames=5)
    session, track = window.race.session, window.race.session.world.track
    press(window, key.ESCAPE)  # kept, paused
    press(window, key.E)  # the editor (an empty grid): nothing thrown away
    window.editor.open(generate_track(7))
    press(window, key.E)  # train on this: back to the picker
    assert "ea" in window.kept
    press(window, key._1)
    assert window.race.session is session and window.race.session.world.track is track
    window.close()


def test_the_race_card_s_time_limit_and_runs_race_and_a_broken_run_sits_out(tmp_path):
    trained_run(tmp_path)
    broken = tmp_path / "runs" / "broken"
    broken.mkdir()
    (broken / "model.npz").write_bytes(b"not a model")  # the newest saved run
    window = make_app(tmp_path)
    race = next(i for i, k in enumerate(registry.BRAINS) if k.races)
    for _ in range(race):
        press(window, key.DOWN)
    press(window, key.TAB)
    press(window, key.LEFT)  # the time limit: 135 s -> 120 s
    press(window, key.ENTER)
    assert window.page.name == "race" and window.race.kind.races
    assert window.race.session.world.max_ticks == 120 * 40  # the card's time limit
    assert window.race.session.brain.names == ["EA g2 s0", "pursuit", "you"]
    assert "left out 1 saved run" in window.race.message and "broken" in window.race.message
    press(window, key.ESCAPE)
    for _ in range(3):
        press(window, key.DOWN)  # past the grace and the broken run: "a"
    press(window, key.RIGHT)  # out of the race
    press(window, key.ENTER)
    assert window.race.session.brain.names == ["pursuit", "you"]
    window.close()


def test_a_finished_car_is_drawn_finished_and_a_crashed_one_crashed(tmp_path):
    """Pursuit finishes, you crash at once (Up and Left held): the race is over when the
    winner finishes, and its car is drawn in full colour in a chequered ring, yours faded
    under a cross (render.CarsView's marks)."""
    from racer.ui.app import RaceSetup
    from racer.ui.world import render

    race = next(k.name for k in registry.BRAINS if k.races)
    window = make_app(tmp_path, brain=race, width=640, height=360,
                      race=RaceSetup((), True, True, 1, time_limit_s=30))
    world, record = window.race.session.world, window.race.record
    assert world.max_ticks == 30 * 40  # racer race --time-limit 30
    assert "of 30 s" in "\n".join(window.race.status_lines())
    you = window.race.session.brain.keyboard_car
    pursuit = 1 - you
    through_countdown(window)
    window.dispatch_event("on_key_press", key.UP, 0)
    window.dispatch_event("on_key_press", key.LEFT, 0)
    window.race.speed_index = SPEEDS.index(8)
    while window.race.waiting != "finished":
        window.run_frames(frames=10)
    assert record.finished.tolist() == [pursuit == 0, pursuit == 1] and not world.alive.any()
    assert world.tick == record.first_finish  # no one left racing: no grace to wait
    cars = window.race.scene.cars_view
    assert cars.marked[pursuit] == cars.FINISHED and cars.marked[you] == cars.CRASHED
    assert cars.sprites[pursuit].color[3] == 255  # full colour, parked
    assert cars.sprites[you].color[3] == render.CRASHED_OPACITY
    assert "the race lasted" in window.overlay.text and "(time limit 30 s)" in window.overlay.text
    window.close()


def standing_save(tmp_path):
    """An original-game save whose car never moves: throttle 0, steer 0 (a stalled car)."""
    save = tmp_path / "still.json"
    save.write_text(json.dumps({"settings": {"name": "still", "shape": [6, 4, 2]},
                                "weights": [np.ones((6, 4)).tolist(), [[0.0, -100.0]] * 4]}))
    return save


def test_follow_the_leader_stays_with_the_race_after_the_winner_parks(tmp_path):
    """A stalled car and the pursuit driver: the camera follows the leader, holds on the
    winner as it finishes, goes on to the car still racing, and at the finish screen is on
    the winner again; the HUD's camera line says each."""
    window = race_window(tmp_path, [standing_save(tmp_path)])
    world, record = window.race.session.world, window.race.record
    assert window.race.session.brain.names == ["still", "pursuit"]
    press(window, key.RIGHT)
    assert "camera: car 2 (Up: the leader)" in window.race.status_lines()
    press(window, key.UP)
    at_max(window)
    window.race.speed_index = SPEEDS.index(8)
    through_countdown(window)
    window.run_frames(frames=5)
    assert window.race.selected == 1 and "camera: car 2, the leader" in window.race.status_lines()
    while not record.finished.any():
        window.run_frames(frames=1)
    assert window.race.selected == 1  # the winner's finish, seen
    assert "camera: car 2, finished 1st; next the leader still racing" in \
        window.race.status_lines()
    while world.tick < record.first_finish + 2 * 40 + 10:
        window.run_frames(frames=1)
    assert window.race.selected == 0  # the race goes on behind the parked winner
    assert "camera: car 1, the leader still racing" in window.race.status_lines()
    while window.race.waiting != "finished":
        window.run_frames(frames=10)
    assert world.alive[0] and world.tick == record.first_finish + 10 * 40  # the grace
    window.run_frames(frames=1)
    assert window.race.selected == 1 and "camera: car 2, the winner" in window.race.status_lines()
    window.close()
