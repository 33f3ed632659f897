"""The drawing module, in a hidden headless pyglet window (EGL over Mesa): frames are read
back from the colour buffer and checked pixel by pixel."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyglet
import pytest

pyglet.options["headless"] = True

import pyglet.window  # noqa: E402  (after choosing headless)
from pyglet.math import Mat4, Vec3  # noqa: E402

from racer.car.params import RAY_ENDS  # noqa: E402
from racer.track import generate_track  # noqa: E402
from racer.ui.world import render  # noqa: E402
from racer.world import World  # noqa: E402

W, H = 640, 400
SNAPSHOT_ENV = "RACER_RENDER_CHECK"
"""Set to a path to keep a screenshot of the full test frame there (e.g. /tmp/render_check.png)."""


@pytest.fixture(scope="module")
def track():
    return generate_track(3)


ToPixel = Callable[[float, float], tuple[int, int]]


def fit_view(window: pyglet.window.Window, track, margin: float = 100.0) -> ToPixel:
    """Set ``window.view`` so the whole track fits; return world (x, y) -> pixel (col, row)
    of the frames :func:`grab` returns (row 0 at the bottom)."""
    x0, y0, x1, y1 = track.bounds
    s = min(W / (x1 - x0 + 2 * margin), H / (y1 - y0 + 2 * margin))
    return set_view(window, s, (x0 + x1) / 2, (y0 + y1) / 2)


def set_view(window: pyglet.window.Window, s: float, cx: float, cy: float) -> ToPixel:
    """Scale ``s`` about world point ``(cx, cy)``, which lands mid-window."""
    window.view = (Mat4.from_translation(Vec3(W / 2, H / 2, 0)) @ Mat4.from_scale(Vec3(s, s, 1))
                   @ Mat4.from_translation(Vec3(-cx, -cy, 0)))

    def to_pixel(x: float, y: float) -> tuple[int, int]:
        return int(W / 2 + s * (x - cx)), int(H / 2 + s * (y - cy))

    return to_pixel


def frame(window: pyglet.window.Window, *views) -> np.ndarray:
    """Clear, draw ``views`` in order and read back ``(H, W, 3)`` uint8, row 0 at the bottom."""
    window.switch_to()
    window.clear()
    for view in views:
        view.draw()
    data = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    rgba = np.frombuffer(data.get_data("RGBA", W * 4), dtype=np.uint8).reshape(H, W, 4)
    return rgba[..., :3].copy()


def share_near(img: np.ndarray, colours, tol: int = 12) -> float:
    """Share of the pixels within ``tol`` (per channel) of any of ``colours``."""
    hit = np.zeros(img.shape[:2], dtype=bool)
    for c in colours:
        hit |= (np.abs(img.astype(int) - np.array(c[:3])) <= tol).all(axis=-1)
    return float(hit.mean())


def spread_world(track, n_cars: int = 10, crashed: tuple[int, ...] = ()) -> World:
    """A world whose cars stand at rest spread round the track, car i on checkpoint
    ``4 i + 2`` facing the next one, with fresh sensor readings; ``crashed`` cars dead."""
    world = World(track, n_cars)
    cp = track.checkpoints
    k = len(cp)
    idx = (4 * np.arange(n_cars) + 2) % k
    ahead = cp[(idx + 1) % k] - cp[idx]
    world.x[:], world.y[:] = cp[idx, 0], cp[idx, 1]
    world.angle[:] = np.degrees(np.arctan2(ahead[:, 1], ahead[:, 0]))
    world.score[:] = idx  # the next checkpoint is the one ahead, 185 px away
    world.step(np.zeros((n_cars, 2)))  # standing still: only the sensors update
    world.alive[list(crashed)] = False
    return world


def update_cars(cars: render.CarsView, world: World, **kw) -> None:
    cars.update(world.x, world.y, world.angle, world.alive, **kw)


# ---------------------------------------------------------------------------- the track


def test_frame_is_not_blank(window, track):
    fit_view(window, track)
    view = render.TrackDrawing(track)
    img = frame(window, view)
    view.delete()
    colours, counts = np.unique(img.reshape(-1, 3), axis=0, return_counts=True)
    assert len(colours) >= 6  # grass, stripe, asphalt, edge, kerb, start...
    assert counts.max() < 0.8 * img.shape[0] * img.shape[1]


def test_grass_and_asphalt_fill_the_frame_in_sensible_shares(window, track):
    fit_view(window, track)
    view = render.TrackDrawing(track)
    img = frame(window, view)
    view.delete()
    grass = share_near(img, [render.GRASS, render.GRASS_STRIPE])
    asphalt = share_near(img, [render.ASPHALT])
    assert 0.4 < grass < 0.9
    assert 0.1 < asphalt < 0.5
    assert share_near(img, [render.KERB_RED], tol=20) > 0.002  # kerbs on the bends


def test_start_line_is_chequered_across_gate_0(window, track):
    left, right = track.gates[0]
    mid = (left + right) / 2
    to_pixel = set_view(window, 2.0, *mid)
    view = render.TrackDrawing(track)
    img = frame(window, view)
    view.delete()
    samples = [img[to_pixel(*(left + t * (right - left)))[::-1]] for t in np.linspace(0.1, 0.9, 9)]
    dark = [int(p.max()) < 60 for p in samples]
    light = [int(p.min()) > 220 for p in samples]
    assert any(dark) and any(light)
    assert all(d or li for d, li in zip(dark, light, strict=True))


def test_track_view_rebuilt_for_another_track_changes_the_picture(window, track):
    fit_view(window, track)
    first = render.TrackDrawing(track)
    a = frame(window, first)
    first.delete()
    second = render.TrackDrawing(generate_track(11))
    b = frame(window, second)
    second.delete()
    changed = (np.abs(a.astype(int) - b.astype(int)).max(axis=-1) > 30).mean()
    assert changed > 0.05


def test_deleted_track_view_draws_nothing(window, track):
    fit_view(window, track)
    view = render.TrackDrawing(track)
    view.delete()
    img = frame(window, view)
    assert img.max() == img.min()  # only the clear colour


# ----------------------------------------------------------------------------- the cars


def _car_contrast(window, track, alive: bool, angle: float = 0.0) -> np.ndarray:
    """Per-pixel change a car at checkpoint 2 makes on the track, viewed at zoom 2."""
    x, y = track.checkpoints[2]
    set_view(window, 2.0, x, y)
    road = render.TrackDrawing(track)
    cars = render.CarsView(1)
    background = frame(window, road)
    cars.update(np.array([x]), np.array([y]), np.array([angle]), np.array([alive]))
    img = frame(window, road, cars)
    road.delete()
    cars.delete()
    return np.abs(img.astype(int) - background.astype(int)).sum(axis=-1)


def test_crashed_car_is_drawn_fainter_than_a_live_one(window, track):
    live = _car_contrast(window, track, alive=True).sum()
    crashed = _car_contrast(window, track, alive=False).sum()  # (out of a race: no cross)
    assert 0 < crashed < 0.5 * live


def _around(img: np.ndarray, to_pixel: ToPixel, x: float, y: float, r0: float, r1: float,
            s: float) -> np.ndarray:
    """The pixels of ``img`` from ``r0`` to ``r1`` world px of (x, y), at scale ``s``."""
    col, row = to_pixel(x, y)
    rows, cols = np.mgrid[:H, :W]
    d = np.hypot(cols - col, rows - row) / s
    return img[(d >= r0) & (d <= r1)]


def test_a_finished_car_is_drawn_finished_and_a_crashed_one_crashed(window, track):
    """Car 0 (red) crashed, car 1 (blue) finished (parked: not alive either), car 2
    racing, side by side: the finished car in full colour inside a chequered ring, the
    crashed one faded under a red cross, the racing car with neither."""
    world = spread_world(track, 3)
    world.x[:] = world.x[0] + np.array([0.0, 160.0, 320.0])
    world.y[:] = world.y[0]
    world.angle[:] = 0.0
    s = 1.2
    to_pixel = set_view(window, s, world.x[1], world.y[1])
    cars = render.CarsView(3)
    alive, finished = np.array([False, False, True]), np.array([False, True, False])
    cars.update(world.x, world.y, world.angle, alive, finished=finished)
    img = frame(window, cars)
    assert cars.marked.tolist() == [cars.CRASHED, cars.FINISHED, 0]
    assert [sprite.color[3] for sprite in cars.sprites] == [render.CRASHED_OPACITY, 255, 255]

    def near(i: int, r0: float, r1: float, colours, tol: int) -> float:
        return share_near(_around(img, to_pixel, world.x[i], world.y[i], r0, r1, s)[None],
                          colours, tol)

    chequer = [render.FLAG_DARK, render.FLAG_LIGHT]
    ring = render.FLAG_RADII[0] + 1, render.FLAG_RADII[-1] - 1
    assert near(1, *ring, chequer, 20) > 0.8  # a ring of black and white squares
    assert near(1, *ring, [render.FLAG_DARK], 20) > 0.3
    assert near(0, *ring, chequer, 20) < 0.05 and near(2, *ring, chequer, 20) < 0.05
    cross = 0, render.CROSS_ARM
    assert near(0, *cross, [render.CROSS], 30) > 0.05  # red bars over the faded red car
    assert near(1, *cross, [render.CROSS], 30) == near(2, *cross, [render.CROSS], 30) == 0
    cars.update(world.x, world.y, world.angle, alive)  # not a race: faded, no marks
    img = frame(window, cars)
    assert cars.marked.tolist() == [0, 0, 0]
    assert [sprite.color[3] for sprite in cars.sprites] == [render.CRASHED_OPACITY] * 2 + [255]
    assert near(0, *cross, [render.CROSS_EDGE], 10) == 0
    cars.update(world.x, world.y, world.angle, np.ones(3, bool))  # all racing again
    img = frame(window, cars)
    assert cars.marked.tolist() == [0, 0, 0]
    assert near(0, *cross, [render.CROSS_EDGE], 10) == 0
    assert near(1, *ring, [render.FLAG_DARK], 10) == 0
    cars.delete()


@pytest.mark.parametrize("angle", [30.0, -30.0, 120.0])
def test_car_sprite_points_along_its_angle(window, track, angle):
    """The sprite's long axis lies along the car's angle, counter-clockwise from +x."""
    diff = _car_contrast(window, track, alive=True, angle=angle)
    rows, cols = np.nonzero(diff > 60)
    pts = np.stack([cols, rows], axis=1).astype(float)  # (x, y) pixels, y up
    cov = np.cov((pts - pts.mean(axis=0)).T)
    values, vectors = np.linalg.eigh(cov)
    ax, ay = vectors[:, np.argmax(values)]
    axis = math.degrees(math.atan2(ay, ax)) % 180.0
    assert abs((axis - angle % 180.0 + 90.0) % 180.0 - 90.0) < 8.0
    assert values.max() > 2.0 * values.min()  # a long car, not a blob


def test_cars_take_distinct_tints(window, track):
    world = spread_world(track, 10)
    fit_view(window, track)
    cars = render.CarsView(10)
    update_cars(cars, world)
    assert len({s.color for s in cars.sprites}) == 10
    assert all(s.rotation == pytest.approx(-a) for s, a in zip(cars.sprites, world.angle,
                                                                 strict=True))
    cars.delete()


def test_selected_car_gets_a_highlight_ring(window, track):
    world = spread_world(track, 3)
    x, y = world.x[1], world.y[1]
    set_view(window, 1.0, x, y)
    cars = render.CarsView(3)
    update_cars(cars, world)
    plain = frame(window, cars)
    update_cars(cars, world, selected=1)
    ringed = frame(window, cars)
    cars.delete()
    assert share_near(plain, [render.HIGHLIGHT], tol=10) == 0.0
    assert share_near(ringed, [render.HIGHLIGHT], tol=10) > 0.001


def test_labels_appear_only_when_given(window, track):
    world = spread_world(track, 2)
    to_pixel = set_view(window, 2.0, world.x[0], world.y[0])
    cars = render.CarsView(2)
    update_cars(cars, world)
    plain = frame(window, cars)
    update_cars(cars, world, labels=["12", "7"])
    labelled = frame(window, cars)
    update_cars(cars, world, labels=None)
    hidden = frame(window, cars)
    cars.delete()
    col, row = to_pixel(world.x[0], world.y[0] + render.CarsView.LABEL_OFFSET)
    box = (slice(row, row + 40), slice(col - 30, col + 30))
    assert np.abs(labelled[box].astype(int) - plain[box]).max() > 100
    assert np.array_equal(hidden, plain)


def test_declutter_shows_greedily_in_priority_order():
    # Boxes 2 wide, 1 tall: 1 overlaps 0; 2 overlaps only 1 (hidden); 3 sits on 0, touching.
    shown = render.declutter([0.0, 1.5, 3.0, 0.0, 9.0], [0, 0, 0, 1.0, 0], [2] * 5, [1] * 5)
    assert shown.tolist() == [True, False, True, True, True]
    assert render.declutter([1.5, 0.0], [0, 0], [2, 2], [1, 1]).tolist() == [True, False]
    assert render.declutter([], [], [], []).tolist() == []


def test_labels_of_40_cars_near_the_spawn_never_overlap_and_the_first_always_shows(window,
                                                                                    track):
    world, rng, zoom = World(track, 40), np.random.default_rng(0), 0.6
    world.x[:] += rng.uniform(-300, 300, 40)
    world.y[:] += rng.uniform(-150, 150, 40)
    set_view(window, zoom, *track.spawn[:2])
    cars = render.CarsView(40)
    order = rng.permutation(40).tolist()  # priority: the caller's order
    update_cars(cars, world, labels={i: str(k + 1) for k, i in enumerate(order)}, zoom=zoom)
    frame(window, cars)
    shown = [i for i in order if cars.labels[i].label.visible]
    assert shown[0] == order[0] and 3 < len(shown) < 40
    # Real widths in world px, by the digits' height (0.75 em) above the baseline.
    w = {i: cars.labels[i].label.content_width / zoom for i in shown}
    h = 0.75 * render.CarsView.LABEL_FONT * render.PT / zoom
    xy = {i: np.array([world.x[i], world.y[i] + render.CarsView.LABEL_OFFSET]) for i in order}
    assert all(np.allclose(cars.labels[i].label.position[:2], xy[i]) for i in shown)
    for k, a in enumerate(shown):
        for b in shown[k + 1:]:
            dx, dy = np.abs(xy[a] - xy[b])
            assert dx >= (w[a] + w[b]) / 2 or dy >= h
    widest = max(w.values())
    for k, i in enumerate(order):  # a label is hidden only beside one shown before it
        if i not in shown:
            near = [np.abs(xy[i] - xy[j]) for j in shown if order.index(j) < k]
            assert any(dx < widest + 12 / zoom and dy < h + 6 / zoom for dx, dy in near)
    update_cars(cars, world, labels={order[5]: "A"}, zoom=zoom)  # alone: shown
    assert [i for i in order if cars.labels[i].label.visible] == [order[5]]
    cars.delete()


def test_on_a_pile_of_40_cars_the_number_shown_is_the_car_seen(window, track):
    """40 cars on the spawn, as a generation starts: the selected car is drawn over the
    others and its number is the one shown; with none selected, the last drawn's. The
    pile looks like that car alone."""
    world, zoom = World(track, 40), 1.0
    set_view(window, zoom, *track.spawn[:2])
    pile, alone = render.CarsView(40), render.CarsView(40)
    for selected, seen in ((5, 5), (None, 39), (12, 12)):
        update_cars(pile, world, selected=selected, numbers=True, zoom=zoom)
        img = frame(window, pile)
        assert [t.label.text for t in pile.numbers if t.label.visible] == [str(seen + 1)]
        away = np.where(np.arange(40) == seen, 0.0, 1e5)  # the others far off
        alone.update(world.x + away, world.y, world.angle, world.alive, selected,
                     numbers=True, zoom=zoom)
        car = frame(window, alone)
        diff = np.abs(img.astype(int) - car).max(axis=-1)
        # the same but at the sprite's soft edges, where the cars under it show through
        assert (diff > 40).sum() < 0.03 * (car.max(axis=-1) > 0).sum()
    pile.delete()
    alone.delete()


def test_the_numbers_of_cars_bunched_at_the_start_keep_a_space_apart(window, track):
    world, rng, zoom = World(track, 40), np.random.default_rng(1), 0.55
    world.x[:] += rng.uniform(-150, 150, 40)
    world.y[:] += rng.uniform(-60, 60, 40)
    set_view(window, zoom, *track.spawn[:2])
    cars = render.CarsView(40)
    update_cars(cars, world, selected=0, numbers=True, zoom=zoom)
    frame(window, cars)
    shown = [i for i, t in enumerate(cars.numbers) if t.label.visible]
    assert 0 in shown and 3 < len(shown) < 40
    digit = cars.numbers[0].label.content_width / 1  # "1": one digit, window px
    boxes = {i: (world.x[i] * zoom, world.y[i] * zoom, cars.numbers[i].label.content_width,
                 cars.numbers[i].label.content_height) for i in shown}
    for k, a in enumerate(shown):  # apart by a digit's width side by side, or a line
        for b in shown[k + 1:]:
            (xa, ya, wa, ha), (xb, yb, wb, hb) = boxes[a], boxes[b]
            gap = abs(xa - xb) - (wa + wb) / 2
            assert gap >= 0.5 * digit or abs(ya - yb) >= 0.6 * (ha + hb) / 2, (a, b)
    cars.delete()


@pytest.mark.parametrize("zoom", [0.25, 2.5])
def test_labels_keep_their_size_on_screen_at_any_zoom(window, track, zoom):
    world = spread_world(track, 1)
    to_pixel = set_view(window, zoom, world.x[0], world.y[0])
    cars = render.CarsView(1)
    update_cars(cars, world, zoom=zoom)
    plain = frame(window, cars)
    update_cars(cars, world, labels={0: "88"}, zoom=zoom)
    ink = np.abs(frame(window, cars).astype(int) - plain).max(axis=-1) > 60
    cars.delete()
    rows, cols = np.nonzero(ink)
    font_px = render.CarsView.LABEL_FONT * render.PT
    assert 0.65 * font_px < rows.max() - rows.min() + 1 < 0.95 * font_px  # digits + shadow
    assert 1.0 * font_px < cols.max() - cols.min() + 1 < 1.5 * font_px
    col, row = to_pixel(world.x[0], world.y[0] + render.CarsView.LABEL_OFFSET)
    assert abs(rows.min() - row) <= 3 and abs((cols.max() + cols.min()) / 2 - col) <= 3


# ------------------------------------------------------------------------ the debug view


def _ray_hits(world: World, car: int) -> tuple[np.ndarray, np.ndarray]:
    """The car's centre (2,) and where its 5 rays hit (5, 2), world px."""
    a = math.radians(world.angle[car])
    fwd, left = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    readings = world.observe()[car, :5, None]
    centre = np.array([world.x[car], world.y[car]])
    return centre, centre + readings * (RAY_ENDS[:, :1] * fwd + RAY_ENDS[:, 1:] * left)


def _with_and_without_debug(window, track, world, car: int, centre_on: int):
    to_pixel = set_view(window, 1.0, world.x[centre_on], world.y[centre_on])
    road, cars, debug = render.TrackDrawing(track), render.CarsView(10), render.DebugView(track)
    update_cars(cars, world, selected=car)
    debug.update(world, car)
    without = frame(window, road, cars)
    with_debug = frame(window, road, cars, debug)
    for view in (road, cars, debug):
        view.delete()
    return to_pixel, without, with_debug


def test_debug_view_draws_the_selected_cars_rays(window, track):
    world = spread_world(track, 10)
    car = 4
    to_pixel, without, with_debug = _with_and_without_debug(window, track, world, car, car)
    centre, hits = _ray_hits(world, car)
    for hit in hits:
        for t in (0.6, 0.8):  # along the ray, clear of the car sprite
            col, row = to_pixel(*(centre + t * (hit - centre)))
            patch = (slice(row - 2, row + 3), slice(col - 2, col + 3))
            assert np.abs(with_debug[patch].astype(int) - without[patch]).max() > 60
        col, row = to_pixel(*hit)
        assert share_near(with_debug[row - 3:row + 4, col - 3:col + 4], [render.HIT], 20) > 0.3


def test_debug_view_leaves_out_the_rays_of_other_cars(window, track):
    world = spread_world(track, 10)
    other = 6
    to_pixel, without, with_debug = _with_and_without_debug(window, track, world, 4, other)
    centre, hits = _ray_hits(world, other)
    for hit in hits[[0, 4]]:  # the side rays: over plain asphalt, off the centre line
        for t in (0.5, 0.7):
            col, row = to_pixel(*(centre + t * (hit - centre)))
            patch = (slice(row - 2, row + 3), slice(col - 2, col + 3))
            assert np.array_equal(with_debug[patch], without[patch])


def test_debug_view_marks_the_next_checkpoint(window, track):
    world = spread_world(track, 10)
    car = 2
    nxt = track.checkpoints[world.next_checkpoint[car]]
    other = track.checkpoints[(world.next_checkpoint[car] + 4) % len(track.checkpoints)]
    to_pixel = fit_view(window, track)
    debug = render.DebugView(track)
    debug.update(world, car)
    img = frame(window, debug)
    debug.delete()
    for point, colour, present in ((nxt, render.NEXT_CHECKPOINT, True),
                                   (other, render.NEXT_CHECKPOINT, False)):
        col, row = to_pixel(*point)
        found = share_near(img[row - 1:row + 2, col - 1:col + 2], [colour], 25) > 0.5
        assert found is present


@pytest.mark.parametrize("zoom", [0.5, 1.0])
def test_debug_view_writes_each_reading_beyond_its_rays_tip(window, track, zoom):
    world = spread_world(track, 10)
    car, obs = 4, world.observe()[4]
    debug = render.DebugView(track)
    debug.update(world, car, zoom=zoom)
    assert [t.label.text for t in debug.tip_labels] == [f"{r:.2f}" for r in obs[:5]]
    assert debug.speed_label.label.text == f"speed {obs[5]:.2f}"
    centre, hits = _ray_hits(world, car)
    for text, hit in zip(debug.tip_labels, hits, strict=True):
        at, ray = np.array(text.label.position[:2]) - centre, hit - centre
        assert abs(ray[0] * at[1] - ray[1] * at[0]) < 1e-6 * np.hypot(*ray) * np.hypot(*at)
        reach = max(np.hypot(*ray) + render.DebugView.HIT_RADIUS + 3 / zoom, 56 / zoom)
        assert np.hypot(*at) == pytest.approx(reach) and at @ ray > 0  # on, beyond the tip
    to_pixel = set_view(window, 0.5, *centre)  # the whole fan in sight
    img = frame(window, debug)
    for text in debug.tip_labels:  # white text on the clear colour
        col, row = to_pixel(*text.label.position[:2])
        assert (img[row - 14:row + 15, col - 30:col + 31].min(axis=-1) > 200).sum() > 10
    first = [id(t.label) for t in debug.tip_labels]
    debug.update(world, 7, zoom=zoom)
    assert [id(t.label) for t in debug.tip_labels] == first  # reused, not made anew
    assert [t.label.text for t in debug.tip_labels] == [
        f"{r:.2f}" for r in world.observe()[7, :5]]
    debug.delete()


def test_full_frame_snapshot(window, track, tmp_path):
    """Track, 10 cars (one crashed) and the debug view: written as a PNG for a look."""
    world = spread_world(track, 10, crashed=(3,))
    fit_view(window, track)
    road, cars, debug = render.TrackDrawing(track), render.CarsView(10), render.DebugView(track)
    update_cars(cars, world, selected=0, labels=[str(s) for s in world.score])
    debug.update(world, 0)
    img = frame(window, road, cars, debug)
    paths = [tmp_path / "render_check.png"]
    if os.environ.get(SNAPSHOT_ENV):
        paths.append(Path(os.environ[SNAPSHOT_ENV]))
    for path in paths:
        pyglet.image.get_buffer_manager().get_color_buffer().save(str(path))
    for view in (road, cars, debug):
        view.delete()
    assert paths[0].stat().st_size > 1000
    assert share_near(img, [render.GRASS, render.GRASS_STRIPE]) > 0.3


# ------------------------------------------------------------------------------- assets


def test_car_sprite_is_light_on_transparent(window):
    image = pyglet.image.load(str(render.ASSETS / "car.png"))
    assert (image.width, image.height) == (64, 36)
    rgba = np.frombuffer(image.get_image_data().get_data("RGBA", image.width * 4),
                         dtype=np.uint8).reshape(image.height, image.width, 4)
    assert rgba[0, 0, 3] == 0 and rgba[-1, -1, 3] == 0  # transparent corners
    body = rgba[18, 4:60]
    assert body[:, 3].min() == 255
    assert np.median(body[:, :3]) > 200  # light enough to take a tint


def test_make_assets_writes_both_pictures(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_assets",
                                                  render.ASSETS / "make_assets.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(tmp_path)
    import matplotlib.image

    assert matplotlib.image.imread(tmp_path / "car.png").shape == (36, 64, 4)
    assert matplotlib.image.imread(tmp_path / "icon.png").shape == (64, 64, 4)
