"""The minimap (racer/ui/panels/minimap.py) in pyglet's headless mode: dots where the cars are,
crashed ones dimmed, the selected one marked, the camera's view as a rectangle, clicks
back to world px, and a camera fit that shows the whole track."""

import pyglet

pyglet.options["headless"] = True

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from pyglet.math import Mat4  # noqa: E402

from racer.track import generate_track  # noqa: E402
from racer.ui.display import gl_config  # noqa: E402
from racer.ui.panels.minimap import (  # noqa: E402
    CRASHED_ALPHA,
    PAD,
    Minimap,
    fit_track,
    view_rect,
)
from racer.ui.world.render import CAR_COLOURS, HIGHLIGHT  # noqa: E402
from racer.world import World  # noqa: E402

W, H = 1280, 720
BOX = (8.0, 8.0, 260.0, 160.0)


@pytest.fixture(scope="module")
def window():
    win = pyglet.window.Window(W, H, visible=False, config=gl_config())
    yield win
    win.close()


@pytest.fixture
def world():
    """40 cars on the first 40 checkpoints of track 3 (185 px apart), every fourth crashed."""
    track = generate_track(3)
    w = World(track, 40)
    w.x[:], w.y[:] = track.checkpoints[:40].T
    w.alive[::4] = False
    return w


def expected_map(track, x, y, box=BOX, scale=1.0):
    """Where world px (x, y) should land: the bounds fitted in the box less PAD, centred."""
    bx, by, bw, bh = box
    x0, y0, x1, y1 = track.bounds
    s = min((bw - 2 * PAD * scale) / (x1 - x0), (bh - 2 * PAD * scale) / (y1 - y0))
    ox, oy = bx + (bw - (x1 - x0) * s) / 2, by + (bh - (y1 - y0) * s) / 2
    return np.stack([ox + (np.asarray(x) - x0) * s, oy + (np.asarray(y) - y0) * s], axis=-1)


def vertices(vertex_list) -> np.ndarray:
    return np.asarray(vertex_list.position[:], dtype=float).reshape(-1, 2)


def colours(vertex_list) -> np.ndarray:
    return np.asarray(vertex_list.colors[:], dtype=int).reshape(-1, 4)


def pixels(window, minimap) -> np.ndarray:
    window.switch_to()
    window.clear()
    window.view = Mat4()
    minimap.draw()
    buffer = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    data = buffer.get_data("RGBA", buffer.width * 4)
    return np.frombuffer(data, np.uint8).reshape(buffer.height, buffer.width, 4)[..., :3]


def camera_rect(x, y, zoom=0.55):
    return view_rect(x, y, zoom, W, H)


def test_each_car_is_a_dot_at_its_place_on_the_map(window, world):
    mm = Minimap()
    mm.update(world, 1, camera_rect(world.x[1], world.y[1]), *BOX)
    centres = vertices(mm.dots).reshape(40, -1, 2).mean(axis=1)
    want = expected_map(world.track, world.x, world.y)
    assert np.abs(centres - want).max() < 0.5
    image = pixels(window, mm)
    for car in (2, 5, 7):  # alive, off the selected car's mark
        px, py = np.rint(want[car]).astype(int)
        assert np.abs(image[py, px].astype(int) - CAR_COLOURS[car % 10][:3]).max() < 40, car
    mm.delete()


def test_crashed_cars_are_dimmed_and_the_selected_car_is_marked(window, world):
    mm = Minimap()
    mm.update(world, 5, camera_rect(0, 0), *BOX)
    alpha = colours(mm.dots)[:, 3].reshape(40, -1)
    assert (alpha[~world.alive] == CRASHED_ALPHA).all() and (alpha[world.alive] == 255).all()
    mark = vertices(mm.mark)
    centre = expected_map(world.track, world.x[5], world.y[5])
    assert np.abs(mark.mean(axis=0) - centre).max() < 0.5  # the mark sits on car 5
    dot = np.hypot(*(vertices(mm.dots).reshape(40, -1, 2)[5] - centre).T).max()
    assert np.hypot(*(mark - centre).T).max() > 2 * dot  # and is bigger than a dot
    assert (colours(mm.mark) == (*HIGHLIGHT[:3], 255)).all(axis=1).any()  # ringed
    cx, cy = np.rint(centre).astype(int)
    near = pixels(window, mm)[cy - 12:cy + 13, cx - 12:cx + 13].astype(int)
    ys, xs = np.nonzero(np.abs(near - HIGHLIGHT[:3]).max(axis=2) < 20)
    assert len(xs) > 30 and abs(xs.mean() - 12) < 1.5 and abs(ys.mean() - 12) < 1.5
    mm.update(world, 4, camera_rect(0, 0), *BOX)  # a crashed car selected: its mark dims
    assert colours(mm.mark)[-1, 3] < 255
    mm.delete()


def test_the_camera_s_view_is_a_rectangle_on_the_map(world):
    mm = Minimap()
    track = world.track
    x0, y0, x1, y1 = track.bounds
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    rect = camera_rect(cx, cy, zoom=1.0)  # 1280 x 720 world px round the track's middle
    mm.update(world, 0, rect, *BOX)
    v = vertices(mm.view_box)
    (left, bottom), (right, top) = expected_map(track, rect[::2], rect[1::2])
    assert abs(v[:, 0].min() - left) < 2 and abs(v[:, 0].max() - right) < 2
    assert abs(v[:, 1].min() - bottom) < 2 and abs(v[:, 1].max() - top) < 2
    mm.update(world, 0, camera_rect(cx, cy, zoom=0.01), *BOX)  # wider than the map: clipped
    v = vertices(mm.view_box)
    bx, by, bw, bh = BOX
    assert v[:, 0].min() >= bx - 1 and v[:, 0].max() <= bx + bw + 1
    assert v[:, 1].min() >= by - 1 and v[:, 1].max() <= by + bh + 1
    mm.delete()


def test_a_click_on_a_car_s_dot_gives_back_that_car_s_world_position(world):
    mm = Minimap()
    mm.update(world, 0, camera_rect(0, 0), *BOX)
    for car in range(0, 40, 7):
        px, py = expected_map(world.track, world.x[car], world.y[car])
        back = mm.world_point(px, py)
        assert back is not None
        assert np.hypot(back[0] - world.x[car], back[1] - world.y[car]) < 3.0
    assert mm.world_point(BOX[0] + BOX[2] + 5, 50) is None
    assert mm.world_point(600, 400) is None
    mm.delete()


@pytest.mark.parametrize("size", [(1280, 720), (800, 600)])
@pytest.mark.parametrize("seed", range(6))
def test_fit_track_shows_every_point_of_the_track(seed, size):
    track = generate_track(seed)
    width, height = size
    cx, cy, zoom = fit_track(track, width, height)
    points = np.concatenate([track.left, track.right, track.checkpoints])
    window_px = (points - (cx, cy)) * zoom + np.array(size) / 2
    assert (window_px >= 0).all() and (window_px <= size).all()
    span = window_px.max(axis=0) - window_px.min(axis=0)
    assert (span / size).max() > 0.85  # as large as fits, not merely inside


def test_only_the_dots_move_when_only_the_cars_move(world):
    mm = Minimap()
    rect = camera_rect(0, 0)
    mm.update(world, 0, rect, *BOX)
    static, dots, mark = mm.static, mm.dots, mm.mark
    before = vertices(dots).copy()
    for _ in range(5):
        world.x += 40.0
        mm.update(world, 3, rect, *BOX)
    assert mm.builds == 1 and (mm.static, mm.dots, mm.mark) == (static, dots, mark)
    assert np.abs(vertices(dots) - before).max() > 1.0  # they did move
    mm.update(world, 3, rect, 20.0, 20.0, 300.0, 180.0)  # a new box: rebuilt once
    assert mm.builds == 2
    world.reset(generate_track(4))  # a new track: rebuilt once
    mm.update(world, 3, rect, 20.0, 20.0, 300.0, 180.0)
    mm.update(world, 3, rect, 20.0, 20.0, 300.0, 180.0)
    assert mm.builds == 3
    mm.delete()
