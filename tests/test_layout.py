"""A view that fits any window (issue 26): the race page's panels never cover one another
from the smallest window to 4K, nor the followed car's readings (a small window keeps
fewer panels), no text is set below a readable size, the window keeps a least size, a
bigger window shows the track larger, and each car's mark (its colour and number) is the
one the leaderboard shows. Driven through the real App, headless."""

from __future__ import annotations

import itertools

import numpy as np
import pyglet
import pytest

pyglet.options["headless"] = True

from pyglet.window import key  # noqa: E402
from test_window import finish_screen, make_app, press, race_window  # noqa: E402

from racer.ui.app import App, AppOptions  # noqa: E402
from racer.ui.panels import layout  # noqa: E402
from racer.ui.panels.layout import (  # noqa: E402
    LEAST_ROWS,
    MIN_HEIGHT,
    MIN_PT,
    MIN_SCALE,
    MIN_WIDTH,
    intersects,
    layout_panels,
    plan_panels,
)

SIZES = [(640, 360), (1280, 720), (3840, 2160)]


def ea_window(tmp_path, width: int, height: int, frames: int = 3) -> App:
    """An EA session with the debug view, the network panel and the minimap on."""
    window = App(AppOptions(runs=tmp_path / "runs", brain="ea", width=width, height=height),
                 visible=False)
    window.race.debug = window.race.labels = True
    window.race.panels.show_network = window.race.panels.show_minimap = True
    window.run_frames(frames=frames)
    return window


def inside(rect, width, height) -> bool:
    x, y, w, h = rect
    return x >= 0 and y >= 0 and x + w <= width and y + h <= height and w > 0 and h > 0


@pytest.mark.parametrize(("width", "height"), SIZES)
def test_no_panel_covers_another_at_any_window_size(tmp_path, width, height):
    window = ea_window(tmp_path, width, height)
    panels = window.race.panels
    rects = panels.layout.rects()
    if width >= 1280:  # room for every panel
        assert set(rects) == {"hud", "leaderboard", "chart", "network", "minimap"}
    else:  # the smallest: the network panel alone in the bottom row
        assert set(rects) == {"hud", "leaderboard", "network"}
    for (a, ra), (b, rb) in itertools.combinations(rects.items(), 2):
        assert not intersects(ra, rb), (a, ra, b, rb)
    for name, rect in rects.items():
        assert inside(rect, width, height), (name, rect)
    # the panels as drawn stand in their rectangles
    hud, board = panels.hud.panel, panels.leaderboard.panel
    assert (hud.x, hud.y, hud.width, hud.height) == pytest.approx(rects["hud"])
    assert (board.x, board.y, board.width, board.height) == pytest.approx(rects["leaderboard"])
    if "chart" in rects:
        assert panels.chart.panel.position == pytest.approx(rects["chart"][:2])
    window.close()


def test_the_layout_leaves_out_what_has_no_room_rather_than_overlap():
    for width, height in [(640, 360), (700, 400), (1280, 720), (1920, 1080), (3840, 2160)]:
        for network, minimap, hud_lines in itertools.product([False, True], [False, True],
                                                             [6, 12, 16]):
            s = max(MIN_SCALE, min(height / 720, width / 1000))
            hud = (450 * s, hud_lines * 20 * s)
            plan = plan_panels(width, height, s, network, minimap)
            out = layout_panels(width, height, s, hud, (380 * s, 200 * s), plan)
            rects = out.rects()
            for a, b in itertools.combinations(rects.values(), 2):
                assert not intersects(a, b)
            assert all(inside(r, width, height) for r in rects.values())
            assert network or out.network is None
            assert minimap or out.minimap is None


def test_the_window_keeps_its_least_size_and_text_stays_readable(tmp_path, monkeypatch):
    asked = []
    monkeypatch.setattr(App, "set_minimum_size", lambda self, w, h: asked.append((w, h)))
    window = ea_window(tmp_path, 320, 200)
    assert asked == [(MIN_WIDTH, MIN_HEIGHT)]
    assert (window.width, window.height) == (MIN_WIDTH, MIN_HEIGHT)
    assert window.ui_scale == pytest.approx(MIN_SCALE)
    panels, scene = window.race.panels, window.race.scene
    labels = [*panels.hud.lines, panels.hud.message, *panels.leaderboard.lines,
              *panels.network.labels.values()]
    labels += [t.label for t in (*scene.cars_view.numbers, *scene.cars_view.labels.values(),
                                 *scene.debug_view.tip_labels)]
    labels += [item for item in panels.chart._items if isinstance(item, pyglet.text.Label)]
    assert len(labels) > 60
    assert min(label.font_size for label in labels) >= MIN_PT
    window.close()


def test_every_window_shows_the_same_stretch_of_track(tmp_path):
    tiny = ea_window(tmp_path, 640, 360, 1)
    small, big = ea_window(tmp_path, 1280, 720, 1), ea_window(tmp_path, 3840, 2160, 1)
    # the same zoom, three times the window: three times the px per world px; half the
    # window: half, though its text stops shrinking at MIN_SCALE
    assert big.race.camera.zoom == small.race.camera.zoom == tiny.race.camera.zoom
    assert big.race.camera.magnification == pytest.approx(3 * small.race.camera.magnification)
    assert tiny.race.camera.magnification == pytest.approx(small.race.camera.magnification / 2)
    assert tiny.ui_scale == pytest.approx(MIN_SCALE)
    for window in (tiny, small, big):
        window.close()


def test_each_car_carries_the_mark_the_leaderboard_shows(tmp_path):
    window = ea_window(tmp_path, 1280, 720, frames=20)
    cars, board = window.race.scene.cars_view, window.race.panels.leaderboard
    assert len(cars.sprites) == 40
    # on the track: colour and number, 40 different pairs
    marks = {(tuple(s.color[:3]), n.label.text) for s, n in zip(cars.sprites, cars.numbers,
                                                                strict=True)}
    assert len(marks) == 40
    assert [n.label.text for n in cars.numbers] == [str(i + 1) for i in range(40)]
    assert board.cars  # the rows as the board last drew them (it may trail the standings)
    for i, car in enumerate(board.cars):
        swatch, line = board.swatches[i], board.lines[i + 1]
        assert tuple(swatch.color[:3]) == tuple(cars.sprites[car].color[:3])
        number = line.text[layout_mark_at():].split()[0]
        assert number == cars.numbers[car].label.text == str(car + 1)
        # the swatch stands just before the number, on its row
        char = board.lines[0].content_width / len(board.lines[0].text)
        start = line.x + line.text.index(number, layout_mark_at()) * char
        assert start - 2 * char < swatch.x + swatch.width <= start
        assert line.y - line.content_height <= swatch.y <= line.y
    window.close()


def layout_mark_at() -> int:
    from racer.ui.panels.leaderboard import MARK_AT
    return MARK_AT


def test_the_headline_says_the_generation_and_the_best_score(tmp_path):
    window = ea_window(tmp_path, 1280, 720, frames=1)
    hud = window.race.panels.hud
    assert hud.headline.text == "generation 1"
    assert hud.headline.font_size >= 1.8 * hud.font_size  # big: read across the room
    history = window.race.session.history
    history.append({c: {"index": 0, "max": 41, "mean": 12.5}.get(c, 0) for c in history.columns})
    window.run_frames(frames=1)
    assert hud.headline.text.startswith("generation 1   best 41")
    assert layout.intersects((hud.panel.x, hud.panel.y, hud.panel.width, hud.panel.height),
                             (hud.headline.x, hud.headline.y - 1, 1, 1))
    window.close()


def window_box(camera, box, width: int, height: int) -> tuple[float, float, float, float]:
    """A box of the world (centre x, y, width, height, world px) as the window shows it
    (x, y, width, height, window px)."""
    (cx, cy, w, h), zoom, (fx, fy) = box, camera.magnification, camera.focus
    x, y = (cx - camera.x) * zoom + width / 2 + fx, (cy - camera.y) * zoom + height / 2 + fy
    return x - w * zoom / 2, y - h * zoom / 2, w * zoom, h * zoom


def test_the_smallest_window_with_every_panel_on_leaves_the_followed_car_room(tmp_path):
    window = make_app(tmp_path, width=MIN_WIDTH, height=MIN_HEIGHT, brain="ea")
    page = window.race
    press(window, key.D)  # the rays and their readings
    press(window, key.V)  # the network panel
    panels, world = page.panels, page.session.world
    assert panels.show_network and panels.show_minimap  # the minimap is on from the start
    while world.tick < 60:  # 1.5 s into the race: the camera has caught up with its car
        window.run_frames(frames=10)
    # the bottom row keeps the network panel, the leaderboard its leaders and the car
    assert set(panels.layout.rects()) == {"hud", "leaderboard", "network"}
    assert len(panels.leaderboard.cars) <= LEAST_ROWS + 1
    # a third of the window is free of panels, the followed car in it
    x, y, w, h = panels.free
    assert w * h >= MIN_WIDTH * MIN_HEIGHT / 3
    checked = 0
    for _ in range(60):  # a second and more of driving, the readings changing
        tick = world.tick
        window.run_frames(frames=1)
        if world.tick < tick:  # a new race: the camera glides to the next track's start
            break
        car = page.selected
        cx, cy, _, _ = window_box(page.camera, (world.x[car], world.y[car], 0, 0),
                                  MIN_WIDTH, MIN_HEIGHT)
        assert x <= cx <= x + w and y <= cy <= y + h
        boxes = page.scene.debug_view.boxes  # the five readings and the speed input
        assert len(boxes) == 6
        for box in boxes:
            shown = window_box(page.camera, box, MIN_WIDTH, MIN_HEIGHT)
            for name, rect in panels.layout.rects().items():
                assert not intersects(shown, rect), (name, rect, shown)
        checked += 1
    assert checked >= 30
    window.close()


def test_the_finish_screen_shows_the_winner_beside_the_results_not_under_them(tmp_path):
    window = race_window(tmp_path)  # the pursuit driver's lap
    finish_screen(window)
    window.run_frames(frames=90)  # the camera glides to the winner, parked at the line
    world, record, camera = window.race.session.world, window.race.record, window.race.camera
    assert window.overlay.visible == "results"
    winner = min(np.flatnonzero(record.finished), key=lambda car: record.finished_at[car])
    x, y, _, _ = window_box(camera, (world.x[winner], world.y[winner], 0, 0), 1280, 720)
    panel = window.overlay.panel
    results = (panel.x, panel.y, panel.width, panel.height)
    assert not intersects((x - 40, y - 40, 80, 100), results)  # the car, its place above it
    assert all(not intersects((x - 40, y - 40, 80, 100), rect)
               for rect in window.race.panels.layout.rects().values())
    window.close()
