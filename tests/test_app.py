"""The desktop app in pyglet's headless mode: real key events sent to the real window,
and screenshots that show the track."""

import weakref

import numpy as np
import pyglet
import pytest

pyglet.options["headless"] = True

from pyglet.window import key  # noqa: E402

from racer.agents import registry  # noqa: E402
from racer.agents.models import load_network  # noqa: E402
from racer.ui.app import KEYMAP, App, AppOptions, help_text  # noqa: E402
from racer.ui.pages.race import RacePage  # noqa: E402
from racer.ui.world.render import ASPHALT, GRASS  # noqa: E402


def make_app(tmp_path, **options) -> App:
    return App(AppOptions(runs=tmp_path / "runs", width=480, height=320, **options),
               visible=False)


@pytest.fixture
def app(tmp_path):
    window = make_app(tmp_path, brain="ea")
    yield window
    window.close()


def press(window: App, symbol: int) -> None:
    """A real key press and release, through the window's event queue."""
    window.dispatch_event("on_key_press", symbol, 0)
    window.dispatch_event("on_key_release", symbol, 0)
    window.dispatch_events()


def hold(window: App, symbol: int) -> None:
    window.dispatch_event("on_key_press", symbol, 0)
    window.dispatch_events()


def pixels(window: App) -> np.ndarray:
    window.switch_to()
    window.on_draw()
    buffer = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    data = buffer.get_data("RGBA", buffer.width * 4)
    return np.frombuffer(data, dtype=np.uint8).reshape(buffer.height, buffer.width, 4)[..., :3]


def share_near(image: np.ndarray, colour, tolerance: int = 30) -> float:
    return float((np.abs(image.astype(int) - np.array(colour[:3])).max(axis=2)
                  <= tolerance).mean())


@pytest.mark.parametrize("mode", ["ea", "td3", "ddpg", "human", "pursuit"])
def test_the_app_starts_in_every_mode_and_shows_the_track(tmp_path, mode):
    window = make_app(tmp_path, brain=mode)
    window.run_frames(ticks=13)  # after the countdown, in the modes that have one
    image = pixels(window)
    assert window.page.name == "race" and window.race.ticks_run > 0
    assert share_near(image, GRASS) > 0.05 and share_near(image, ASPHALT) > 0.05
    window.close()


def test_watch_mode_drives_the_newest_saved_model(tmp_path):
    from racer.cli import main

    assert main(["train", "--generations", "1", "--out", str(tmp_path / "runs" / "a"),
                 "--quiet"]) == 0
    window = make_app(tmp_path, brain="watch")
    window.run_frames(frames=10)
    assert window.page.name == "race" and type(window.race.session.brain).__name__ == "NetworkBrain"
    assert window.race.message.endswith("a/model.npz")  # no validation yet: the latest model
    window.close()


def test_watch_mode_drives_a_run_s_best_model_unless_final(tmp_path):
    from racer.cli import main

    config = tmp_path / "quick.toml"
    config.write_text("[run]\nvalidate_every = 1\nvalidation_tracks = 1\n"
                      "[evolution]\npopulation = 4\ntracks_per_generation = 1\n")
    run = tmp_path / "runs" / "b"
    assert main(["train", "--config", str(config), "--generations", "1", "--out", str(run),
                 "--quiet"]) == 0
    for final, name in ((False, "best.npz"), (True, "model.npz")):
        window = make_app(tmp_path, brain="watch", load=str(run), final=final)
        assert window.page.name == "race" and window.race.message == f"watching {run / name}"
        window.close()


def test_watch_mode_without_a_model_stays_at_the_picker_and_says_why(tmp_path):
    window = make_app(tmp_path, brain="watch")
    assert window.page.name == "picker" and "no saved model" in window.picker.message
    window.close()


def test_the_picker_starts_a_mode_by_number_and_esc_comes_back(tmp_path):
    window = make_app(tmp_path)
    assert window.page.name == "picker"
    assert share_near(pixels(window), (0, 0, 0)) < 0.9  # the picker is drawn
    press(window, key._3)
    assert window.page.name == "race" and window.race.kind.name == registry.BRAINS[2].name
    press(window, key.ESCAPE)
    assert window.page.name == "picker"
    assert window.picker.selected == 2  # the card picked stays highlighted
    press(window, key.DOWN)
    press(window, key.ENTER)
    assert window.race.kind.name == registry.BRAINS[3].name
    window.close()


def test_d_draws_the_rays_of_the_selected_car(app):
    app.run_frames(frames=8)
    press(app, key.P)  # the same tick for both pictures
    before = pixels(app)
    press(app, key.D)
    after = pixels(app)
    changed = np.abs(after.astype(int) - before.astype(int)).max(axis=2) > 40
    assert changed.mean() > 0.002
    # the change lies around the selected car, at the centre of the view
    h, w = changed.shape
    assert changed[h // 4: 3 * h // 4, w // 4: 3 * w // 4].sum() > changed.sum() * 0.3


def test_p_stops_the_tick_counter(app):
    app.run_frames(frames=5)
    press(app, key.P)
    ticks = app.race.ticks_run
    app.run_frames(frames=10)
    assert app.race.ticks_run == ticks
    press(app, key.P)
    app.run_frames(frames=10)
    assert app.race.ticks_run > ticks


def test_brackets_change_the_ticks_per_frame(app):
    def ticks_in(frames: int) -> int:
        start = app.race.ticks_run
        app.run_frames(frames=frames)
        return app.race.ticks_run - start

    at_1x = ticks_in(30)  # 30 frames at 60 fps: half a second, 20 ticks
    press(app, key.BRACKETRIGHT)
    press(app, key.BRACKETRIGHT)
    at_4x = ticks_in(30)
    press(app, key.BRACKETLEFT)
    press(app, key.BRACKETLEFT)
    press(app, key.BRACKETLEFT)
    at_half = ticks_in(30)
    assert (at_half, at_1x, at_4x) == (10, 20, 80)


def test_t_changes_the_track(app):
    app.run_frames(frames=3)
    before = app.race.session.world.track
    picture = pixels(app)
    press(app, key.T)
    assert app.race.session.world.track is not before
    assert app.race.session.world.tick == 0  # the round started over
    assert not np.array_equal(pixels(app), picture)


def finish_a_generation(window: App) -> None:
    press(window, key.N)  # the training view: no drawing of the track
    for _ in range(8):
        press(window, key.BRACKETRIGHT)  # max
    while not len(window.race.session.history):
        window.run_frames(frames=5)


def test_s_saves_a_model_that_loads(app):
    press(app, key.S)
    assert "nothing to save yet" in app.race.message
    finish_a_generation(app)
    press(app, key.S)
    model = app.race.run_dir / "model.npz"
    networks, _ = load_network(model)
    assert len(networks) == 1 and (app.race.run_dir / "config.toml").exists()
    rows = (app.race.run_dir / "history.csv").read_text().count("\n")
    assert rows == 1 + len(app.race.session.history)
    assert str(model) in app.race.message
    from racer.cli import main  # the window's run directory resumes as any run does

    done = len(app.race.session.history)
    assert main(["train", "--resume", str(app.race.run_dir), "--generations", str(done + 1),
                 "--quiet"]) == 0
    assert (app.race.run_dir / "history.csv").read_text().count("\n") == 1 + done + 1


def test_h_writes_the_history_plot_and_shows_it(app):
    finish_a_generation(app)
    press(app, key.H)
    path = app.race.run_dir / "history.png"
    assert path.read_bytes()[:4] == b"\x89PNG" and app.overlay.visible == "history"
    press(app, key.H)
    assert app.overlay.visible == ""


def test_f1_shows_every_key_of_the_key_map(app):
    press(app, key.F1)
    assert app.overlay.visible == "help"
    for binding in KEYMAP:
        assert binding.name in help_text() and binding.help in help_text()
    press(app, key.ESCAPE)
    assert app.overlay.visible == "" and app.page.name == "race"


def test_every_key_of_the_key_map_calls_a_method_of_the_race_page():
    for binding in KEYMAP:
        assert callable(getattr(RacePage, binding.action, None)), binding


def handler_owners(window: App) -> list:
    """The objects whose handlers are on the window's event stack, the top first."""
    owners: list = []
    for frame in window._event_stack:
        for handler in frame.values():
            method = handler() if isinstance(handler, weakref.WeakMethod) else handler
            owner = getattr(method, "__self__", None)
            if owner is not None and all(owner is not seen for seen in owners):
                owners.append(owner)
    return owners


def test_only_the_page_showing_takes_the_window_s_events(tmp_path):
    """A page's handlers are pushed onto the window's event stack while it shows, above
    the KeyStateHandler, and removed when another page shows."""
    window = make_app(tmp_path)
    assert handler_owners(window) == [window.picker, window.keys]
    press(window, key._1)  # Evolution: the race page
    assert handler_owners(window) == [window.race, window.keys]
    press(window, key.DOWN)  # not the picker's: its highlight stays
    press(window, key.ESCAPE)
    assert handler_owners(window) == [window.picker, window.keys]
    assert window.picker.selected == 0
    press(window, key.E)
    assert handler_owners(window) == [window.editor, window.keys]
    press(window, key.ESCAPE)
    assert handler_owners(window) == [window.picker, window.keys]
    window.close()


def test_arrows_drive_the_car_in_drive_yourself(tmp_path):
    window = make_app(tmp_path, brain="human")
    hold(window, key.UP)
    window.run_frames(ticks=20)  # after the countdown's GO
    assert window.race.session.world.speed[0] > 5
    hold(window, key.LEFT)
    angle = window.race.session.world.angle[0]
    window.run_frames(frames=6)
    assert (window.race.session.world.angle[0] - angle) % 360 == pytest.approx(4 * 4)
    window.close()


def test_left_and_right_select_cars_and_up_follows_the_leader(app):
    app.run_frames(frames=3)
    n, first = app.race.session.world.n_cars, app.race.selected
    press(app, key.RIGHT)
    assert not app.race.follow_leader and app.race.selected == (first + 1) % n
    press(app, key.LEFT)
    press(app, key.LEFT)
    assert app.race.selected == (first - 1) % n
    press(app, key.UP)
    app.run_frames(frames=1)
    assert app.race.follow_leader


def test_zoom_labels_and_free_camera(app):
    zoom = app.race.camera.zoom
    press(app, key.PLUS)
    assert app.race.camera.zoom > zoom
    press(app, key.MINUS)
    press(app, key.MINUS)
    assert app.race.camera.zoom < zoom
    press(app, key.L)
    assert app.race.labels
    press(app, key.C)
    assert app.race.camera.free
    app.dispatch_event("on_mouse_drag", 10, 10, 50, 0, 1, 0)
    app.dispatch_events()
    x = app.race.camera.x
    app.run_frames(frames=5)
    assert app.race.camera.x == x  # a free camera stays put


def test_the_readme_lists_the_key_map():
    from pathlib import Path

    from racer.ui.app import keys_markdown

    readme = (Path(__file__).parent.parent / "README.md").read_text()
    assert keys_markdown() in readme


@pytest.mark.parametrize("mode", ["td3", "ddpg"])
def test_td3_and_ddpg_learn_live_show_their_memory_and_save(tmp_path, mode):
    window = make_app(tmp_path, brain=mode)
    press(window, key.N)
    for _ in range(8):
        press(window, key.BRACKETRIGHT)  # max
    while window.race.session.brain.learner.critic_updates == 0:
        window.run_frames(frames=5)
    assert any(line.startswith("replay ") for line in window.race.status_lines())
    press(window, key.S)
    from racer.agents.registry import load_brain

    driver = load_brain(window.race.run_dir)
    assert driver.act(np.zeros((1, 6), dtype=np.float32)).shape == (1, 2)
    window.close()


def test_the_window_builds_its_brain_from_the_config_it_was_given(tmp_path):
    from pathlib import Path

    from racer.config import load_config

    paper = load_config(Path(__file__).parent.parent / "configs" / "ea_paper.toml")
    window = make_app(tmp_path, brain="ea", config=paper)
    assert window.race.session.brain.config == paper.evolution
    assert window.race.session.brain.rounds == 1 != \
        load_config(None).evolution.tracks_per_generation
    window.close()
