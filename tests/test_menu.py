"""The picker (ui/pages/picker.py), its settings (ui/pages/settings.py), the runs it lists
(training/rundir.list_runs) and the help overlay (ui/overlay.py), in pyglet's headless mode:
layouts that fit every window from 800 x 600 up, keys and clicks that pick, settings that
stay valid."""

import itertools
import os
import time

import numpy as np
import pyglet
import pytest

pyglet.options["headless"] = True

from pyglet.window import key  # noqa: E402

from racer.agents import registry  # noqa: E402
from racer.agents.mlp import MLPPopulation  # noqa: E402
from racer.agents.models import save_network  # noqa: E402
from racer.car.params import CarParams  # noqa: E402
from racer.config import Config, write_config  # noqa: E402
from racer.training.rundir import list_runs  # noqa: E402
from racer.ui.app import help_text  # noqa: E402
from racer.ui.pages.picker import Menu, Pick  # noqa: E402
from racer.ui.pages.settings import SETTINGS, Settings, settings_for  # noqa: E402
from racer.ui.panels.overlay import Overlay, ui_scale  # noqa: E402

SIZES = [(800, 600), (1280, 720), (1920, 1080)]
NAMES = [k.name for k in registry.BRAINS]
WATCH = NAMES.index(registry.watcher().name)


@pytest.fixture(scope="module")
def window(headless_gl):
    window = pyglet.window.Window(800, 600, visible=False)
    window.switch_to()
    yield window
    window.close()


def make_run(runs, name, rows, age_s, brain="ea"):
    """A run directory as racer train leaves it: config.toml, history.csv, model.npz
    written age_s seconds ago."""
    path = runs / name
    path.mkdir(parents=True)
    write_config(Config().with_overrides("run", brain=brain), path / "config.toml")
    (path / "history.csv").write_text("index,max,mean\n"
                                      + "".join(f"{i},3,1.5\n" for i in range(rows)))
    save_network(path / "model.npz", MLPPopulation.random(np.random.default_rng(rows), 1),
                 rows, CarParams())
    stamp = time.time() - age_s
    os.utime(path / "model.npz", (stamp, stamp))
    return path


@pytest.fixture
def runs(tmp_path):
    runs = tmp_path / "runs"
    make_run(runs, "ea-old", rows=12, age_s=7200)
    make_run(runs, "ea-new", rows=3, age_s=60)
    (runs / "empty").mkdir()  # no model: not listed
    return runs


def boxes_overlap(a, b) -> bool:
    return min(a[2], b[2]) - max(a[0], b[0]) > 0.5 and min(a[3], b[3]) - max(a[1], b[1]) > 0.5


def assert_fits(menu: Menu, width: int, height: int, scale: float | None = None) -> None:
    menu.draw(width, height, scale)
    boxes = menu.label_boxes()
    assert boxes
    for name, (left, bottom, right, top) in boxes:
        assert 0 <= left and right <= width and 0 <= bottom and top <= height, (name, width)
    for (name_a, a), (name_b, b) in itertools.combinations(boxes, 2):
        assert not boxes_overlap(a, b), (name_a, name_b, width, height)
    cards = [h.box for h in menu.hits if h.what == "card"]
    assert len(cards) == len(menu.kinds)
    for a, b in itertools.combinations(cards, 2):
        assert not boxes_overlap(a, b)
    assert all(0 <= c[0] and c[2] <= width and 0 <= c[1] and c[3] <= height for c in cards)
    title = dict(boxes)["title"]
    assert title[3] <= height and title[1] > max(c[3] for c in cards)


# ---------------------------------------------------------------------- layout


@pytest.mark.parametrize("width,height,scale", [(w, h, None) for w, h in SIZES]
                         + [(800, 600, 0.75), (1280, 720, 2.5)])
def test_every_label_lies_inside_the_window_and_none_overlap(window, runs, width, height,
                                                             scale):
    menu = Menu(runs=runs)
    menu.message = "no saved model to watch: train one first (racer train), or start " \
                   "racer play --load PATH"
    menu.paused = {"ea": "generation 12, paused; saved in runs/window-ea-20260101-120000"}
    for keys in ([], [key.TAB, key.DOWN], [key._2], [key._4], [key.UP], [key.UP, key.TAB]):
        menu.selected, menu.focus = 0, "cards"
        for symbol in keys:
            menu.key(symbol)
        assert_fits(menu, width, height, scale)


@pytest.mark.parametrize("width,height", SIZES)
def test_the_watch_card_without_runs_fits_and_says_how_to_make_one(window, tmp_path, width,
                                                                    height):
    menu = Menu(runs=tmp_path / "nothing")
    menu.selected = WATCH
    assert_fits(menu, width, height)
    texts = " ".join(label.text for _, label in menu.labels)
    assert "racer train" in texts
    assert menu.key(key.ENTER) == Pick("watch", None)


def test_the_scale_is_1_at_1280x720_and_grows_on_big_windows(window, tmp_path):
    menu = Menu(runs=tmp_path)
    assert ui_scale(1280, 720) == 1.0 and ui_scale(1920, 1080) == 1.5
    heights = {}
    for width, height in SIZES:
        menu.draw(width, height)
        heights[width] = dict(menu.label_boxes())["title"]
        assert menu.scale <= ui_scale(width, height)
    assert menu.scale == 1.5
    menu.draw(1280, 720)
    assert menu.scale == 1.0
    tall = [b[3] - b[1] for b in heights.values()]
    assert tall == sorted(tall) and tall[0] < tall[-1]


def test_a_tiny_scale_argument_or_window_still_fits(window, tmp_path):
    menu = Menu(runs=tmp_path)
    assert_fits(menu, 800, 600)
    menu.draw(800, 600, scale=2.0)  # what a HiDPI App might pass: shrunk to fit
    assert menu.scale < 1.0
    assert_fits(menu, 480, 320)


def test_the_picker_draws_its_cards(window, tmp_path):
    menu = Menu(runs=tmp_path)
    window.clear()
    menu.draw(800, 600)
    buffer = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    pixels = np.frombuffer(buffer.get_data("RGB", buffer.width * 3), dtype=np.uint8)
    pixels = pixels.reshape(buffer.height, buffer.width, 3).astype(int)
    left, bottom, right, top = next(h.box for h in menu.hits if h.what == "card")
    inside = pixels[int(bottom) + 2:int(top) - 2, int(left) + 2:int(left) + 10]
    assert (np.abs(inside - (55, 110, 200)).max(axis=2) < 30).mean() > 0.8


# ---------------------------------------------------------------------- picking


def centre(box):
    return (box[0] + box[2]) / 2, (box[1] + box[3]) / 2


def test_a_click_moves_the_highlight_and_a_second_click_starts(window, tmp_path):
    menu = Menu(runs=tmp_path)
    menu.draw(800, 600)
    third = next(h.box for h in menu.hits if h.what == "card" and h.index == 2)
    assert menu.click(*centre(third)) is None and menu.selected == 2
    assert menu.click(*centre(third)) == Pick(NAMES[2])
    assert menu.click(1, 1) is None and menu.selected == 2
    start = next(h.box for h in menu.hits if h.what == "start")
    assert menu.click(*centre(start)) == Pick(NAMES[2])


def test_up_down_move_the_highlight_and_enter_picks_it(window, runs):
    menu = Menu(runs=runs)
    assert menu.key(key.DOWN) is None and menu.selected == 1
    assert menu.key(key.UP) is None and menu.key(key.UP) is None
    assert menu.selected == len(NAMES) - 1
    assert menu.key(key.ENTER) == Pick(NAMES[-1], runs / "ea-new")


@pytest.mark.parametrize("number", range(len(NAMES)))
def test_a_number_key_picks_that_card_at_once(window, runs, number):
    menu = Menu(runs=runs)
    pick = menu.key(key._1 + number)
    assert pick is not None and pick.brain == NAMES[number] and menu.selected == number
    assert menu.key(key.NUM_1 + number).brain == NAMES[number]


def test_the_watch_card_lists_runs_newest_first_and_down_chooses(window, runs):
    menu = Menu(runs=runs)
    menu.key(key._1 + WATCH)
    menu.draw(1280, 720)
    names = [label.text for name, label in menu.labels if name.endswith(" name")]
    assert names == ["ea-new", "ea-old"]
    assert menu.key(key.ENTER) == Pick("watch", runs / "ea-new")
    menu.key(key.TAB)
    assert menu.focus == "panel"
    menu.key(key.DOWN)
    menu.key(key.DOWN)  # the last run: it stays
    assert menu.key(key.ENTER) == Pick("watch", runs / "ea-old")
    menu.draw(1280, 720)
    texts = " ".join(label.text for _, label in menu.labels)
    assert "12 generations" in texts and "model.npz" in texts and "2 h ago" in texts
    make_run(runs, "ea-newest", rows=1, age_s=0)
    menu.refresh_runs()  # a new run: the chosen one stays chosen
    assert menu.pick() == Pick("watch", runs / "ea-old")


def test_a_click_on_a_run_chooses_it_and_a_second_watches_it(window, runs):
    menu = Menu(runs=runs)
    menu.selected = WATCH
    menu.draw(800, 600)
    old = next(h.box for h in menu.hits if h.what == "run" and h.index == 1)
    assert menu.click(*centre(old)) is None and menu.run == 1 and menu.focus == "panel"
    assert menu.click(*centre(old)) == Pick("watch", runs / "ea-old")


def test_a_paused_card_says_enter_resumes(window, tmp_path):
    menu = Menu(runs=tmp_path)
    menu.paused = {"ea": "generation 12, paused"}
    menu.draw(1280, 720)
    texts = [label.text for _, label in menu.labels]
    assert "Enter resumes: generation 12, paused" in texts and "Resume  (Enter)" in texts


# ---------------------------------------------------------------------- settings


def test_settings_change_with_keys_and_the_pick_carries_only_changes(window, tmp_path):
    menu = Menu(config=Config().with_overrides("evolution", population=60), runs=tmp_path)
    assert menu.key(key.ENTER) == Pick("ea", overrides={})
    menu.key(key.TAB)
    menu.key(key.RIGHT)  # population 60 -> 80
    menu.key(key.DOWN)
    menu.key(key.LEFT)  # mutation rate 0.6 -> 0.55
    menu.key(key.DOWN)
    menu.key(key.RIGHT)
    menu.key(key.LEFT)  # tracks per generation back where it was: not an override
    menu.key(key.DOWN)
    menu.key(key.RIGHT)  # time limit 30 s -> 40 s
    assert menu.key(key.ENTER) == Pick("ea", overrides={
        "evolution": {"population": 80, "mutation_rate": 0.55},
        "run": {"max_ticks": 1600}})
    menu.key(key.BACKSPACE)  # time limit back to the config's
    assert menu.pick().overrides == {"evolution": {"population": 80, "mutation_rate": 0.55}}
    menu.key(key.TAB)
    menu.key(key._4)  # td3: its own rows; the EA's changes are not its
    assert menu.pick() == Pick("td3", overrides={})


def test_a_click_on_plus_and_minus_changes_a_setting(window, tmp_path):
    menu = Menu(runs=tmp_path)
    menu.draw(800, 600)
    plus = next(h.box for h in menu.hits if h.what == "plus" and h.index == 0)
    menu.click(*centre(plus))
    menu.click(*centre(plus))
    assert menu.pick().overrides == {"evolution": {"population": 60}}
    assert menu.focus == "panel" and menu.row == 0
    menu.draw(800, 600)
    assert dict((n, lab.text) for n, lab in menu.labels)["row 0 value"] == "60 cars"


@pytest.mark.parametrize("setting", SETTINGS, ids=[s.key for s in SETTINGS])
def test_a_setting_stays_within_what_the_config_accepts(setting):
    settings = Settings(Config())
    kind = next(k for k in registry.BRAINS if setting in settings_for(k))
    for direction in (1, -1):
        for _ in range(len(setting.ladder) + 3):
            settings.step(setting, direction)
            settings.config(kind).check()
        end = setting.ladder[-1] if direction > 0 else setting.ladder[0]
        reason = settings.step(setting, direction)
        assert reason  # it says why it does not move
        if setting.key != "population":
            assert settings.value(setting) == end
    if setting.key == "population":  # no fewer cars than parents (3) breed
        assert settings.value(setting) == Config().evolution.parents
        assert "evolution.parents" in settings.step(setting, -1)


def test_the_time_limit_shows_seconds_and_sets_ticks():
    limit = next(s for s in SETTINGS if s.key == "max_ticks")
    settings = Settings(Config())
    assert limit.show(settings.value(limit)) == "30 s"
    settings.step(limit, 1)
    assert settings.value(limit) == 40 * 40 and limit.show(settings.value(limit)) == "40 s"


def test_each_brain_gets_the_rows_of_its_own_table():
    rows = {k.name: [s.key for s in settings_for(k)] for k in registry.BRAINS}
    assert rows["ea"] == ["population", "mutation_rate", "tracks_per_generation", "max_ticks"]
    assert rows["td3"] == rows["ddpg"] == ["cars", "max_ticks"]
    assert rows["human"] == rows["pursuit"] == ["max_ticks"] and rows["watch"] == []
    assert rows["lineup"] == ["time_limit_s", "grace_s"]


# ---------------------------------------------------------------------- runs


def test_list_runs_reads_brain_rows_and_model_newest_first(runs):
    found = list_runs(runs)
    assert [r.path.name for r in found] == ["ea-new", "ea-old"]
    old = found[1]
    assert (old.brain, old.unit, old.rows, old.model) == ("ea", "generation", 12,
                                                           runs / "ea-old" / "model.npz")
    assert found[0].mtime > old.mtime
    (runs / "ea-old" / "best.npz").write_bytes((runs / "ea-old" / "model.npz").read_bytes())
    assert list_runs(runs)[0].model.name == "best.npz"  # written now: the newest, its best
    assert list_runs(runs, final=True)[0].model.name == "model.npz"
    assert list_runs(runs.parent / "missing") == []


def test_list_runs_keeps_a_run_whose_config_does_not_read(runs):
    (runs / "ea-old" / "config.toml").write_text("[run\n")
    old = next(r for r in list_runs(runs) if r.path.name == "ea-old")
    assert (old.brain, old.unit, old.rows) == ("", "", 12)


# ---------------------------------------------------------------------- overlay


def text_box(overlay: Overlay):
    label = overlay.label
    return label.x, label.y - label.content_height, label.x + label.content_width, label.y


@pytest.mark.parametrize("width,height", SIZES + [(640, 400)])
def test_the_help_text_lies_inside_its_panel_and_the_panel_inside_the_window(
        window, width, height):
    overlay = Overlay()
    overlay.show_text("help", help_text())
    overlay.draw(width, height)
    panel = overlay.panel
    left, bottom, right, top = text_box(overlay)
    assert overlay.label.content_width <= panel.width
    assert panel.x <= left and right <= panel.x + panel.width
    assert panel.y <= bottom and top <= panel.y + panel.height
    assert 0 <= panel.x and panel.x + panel.width <= width
    assert 0 <= panel.y and panel.y + panel.height <= height


def test_a_long_text_shrinks_then_wraps_to_stay_inside(window):
    overlay = Overlay()
    overlay.show_text("help", "\n".join(["x" * 300] + ["line"] * 80))
    overlay.draw(800, 600)
    panel = overlay.panel
    left, bottom, right, top = text_box(overlay)
    assert panel.x <= left and right <= panel.x + panel.width <= 800
    assert panel.y <= bottom and top <= panel.y + panel.height <= 600
    overlay.hide()
    assert not overlay.visible


def test_a_picture_is_shrunk_into_the_window_without_the_last_text(window):
    overlay = Overlay()
    overlay.show_text("help", help_text())
    overlay.draw(800, 600)
    picture = pyglet.image.SolidColorImagePattern((200, 0, 0, 255)).create_image(2000, 1000)
    overlay.show_image("history", picture)
    overlay.draw(800, 600)
    panel = overlay.panel
    assert overlay.label.text == "" and overlay.visible == "history"
    assert 0 <= panel.x and panel.x + panel.width <= 800
    assert 0 <= panel.y and panel.y + panel.height <= 600


# ---------------------------------------------------------------------- the race card

RACE = next(i for i, k in enumerate(registry.BRAINS) if k.races)


def test_the_race_card_has_its_time_limit_and_grace_and_the_runs_in_or_out(window, runs):
    make_run(runs, "td3-ish", rows=5, age_s=30)
    menu = Menu(config=Config(), runs=runs)
    menu.selected = RACE
    assert [s.key for s in menu.rows] == ["time_limit_s", "grace_s"]
    assert menu.race_models() == [r.path for r in menu.runs[:3]]  # the newest 3 at first
    menu.key(key.TAB)
    menu.key(key.LEFT)  # the time limit: one rung less
    assert menu.pick().overrides == {"race": {"time_limit_s": 120}}
    for _ in range(3):
        menu.key(key.DOWN)  # past the grace, onto the second saved run
    assert menu.race_row == 1
    menu.key(key.RIGHT)  # out of the race
    assert menu.race_models() == [menu.runs[0].path, menu.runs[2].path]
    menu.draw(1280, 720)
    texts = {n: lab.text for n, lab in menu.labels}
    assert texts["race run 0"].startswith("[x]  EA g5 s0") and texts["race run 1"].startswith(
        "[  ]")
    assert_fits(menu, 800, 600)
    hit = next(h for h in menu.hits if h.what == "race run" and h.index == 1)
    menu.click((hit.box[0] + hit.box[2]) / 2, (hit.box[1] + hit.box[3]) / 2)  # in again
    assert menu.race_models() == [r.path for r in menu.runs]
