"""The track editor page (racer/ui/pages/editor.py) in pyglet's headless mode: real mouse and
key events queued on a hidden window whose handlers call the Editor, as EditorPage's do."""

import pyglet

pyglet.options["headless"] = True

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from pyglet.math import Mat4  # noqa: E402
from pyglet.window import key, mouse  # noqa: E402

from racer.agents.pursuit import PursuitController  # noqa: E402
from racer.car.score import laps  # noqa: E402
from racer.errors import TrackError  # noqa: E402
from racer.track import Track, generate_track  # noqa: E402
from racer.track.edit import cells_around_the_border  # noqa: E402
from racer.ui.display import gl_config  # noqa: E402
from racer.ui.pages.editor import Editor  # noqa: E402
from racer.ui.world.render import ASPHALT  # noqa: E402
from racer.world import World  # noqa: E402

W, H = 1280, 720


class EditorWindow(pyglet.window.Window):
    """A window that shows an Editor and hands it its events; ``actions``: what the Editor
    returned for the App."""

    def __init__(self) -> None:
        super().__init__(W, H, visible=False, config=gl_config())
        self.editor = Editor()
        self.actions: list[str] = []

    def on_draw(self) -> None:
        self.clear()
        self.view = Mat4()
        self.editor.draw(self.width, self.height, 1.0)

    def _record(self, action) -> None:
        if action is not None:
            self.actions.append(action)

    def on_key_press(self, symbol, modifiers):
        self._record(self.editor.key(symbol, modifiers))

    def on_mouse_press(self, x, y, button, modifiers):
        self._record(self.editor.press(x, y, button, modifiers))

    def on_mouse_drag(self, x, y, dx, dy, buttons, modifiers):
        self.editor.drag(x, y, buttons)

    def on_mouse_release(self, x, y, button, modifiers):
        self.editor.release()


@pytest.fixture
def window():
    win = EditorWindow()
    win.switch_to()
    win.on_draw()  # the first layout
    yield win
    win.close()


def click(win, x, y, button=mouse.LEFT) -> None:
    win.dispatch_event("on_mouse_press", x, y, button, 0)
    win.dispatch_event("on_mouse_release", x, y, button, 0)
    win.dispatch_events()


def drag_through(win, points) -> None:
    """Press at the first point, move through the rest in small steps, release."""
    points = [np.asarray(p, dtype=float) for p in points]
    win.dispatch_event("on_mouse_press", *points[0], mouse.LEFT, 0)
    for a, b in zip(points, points[1:], strict=False):
        for t in np.linspace(0, 1, 9)[1:]:
            x, y = a + t * (b - a)
            win.dispatch_event("on_mouse_drag", x, y, 0, 0, mouse.LEFT, 0)
    win.dispatch_event("on_mouse_release", *points[-1], mouse.LEFT, 0)
    win.dispatch_events()


def press(win, symbol, modifiers=0) -> None:
    win.dispatch_event("on_key_press", symbol, modifiers)
    win.dispatch_event("on_key_release", symbol, modifiers)
    win.dispatch_events()


def pixels(win) -> np.ndarray:
    win.switch_to()
    win.on_draw()
    buffer = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    data = buffer.get_data("RGBA", buffer.width * 4)
    return np.frombuffer(data, np.uint8).reshape(buffer.height, buffer.width, 4)[..., :3]


def share_near(image, colour, tolerance=12) -> float:
    return float((np.abs(image.astype(int) - colour[:3]).max(axis=2) <= tolerance).mean())


def lay_border(win) -> None:
    editor = win.editor
    drag_through(win, [editor.cell_centre(c) for c in cells_around_the_border()])


# ------------------------------------------------------------------------ tests


def test_a_loop_laid_with_the_mouse_saves_a_track_that_the_pursuit_driver_laps(window,
                                                                               tmp_path):
    lay_border(window)
    editor = window.editor
    assert editor.draft.cells == cells_around_the_border() and editor.draft.verdict() == ""
    press(window, key.S, key.MOD_CTRL)
    assert window.actions == ["save"]
    editor.save(tmp_path / "ring.json")  # what the App does on "save"
    track = Track.load(tmp_path / "ring.json")
    assert track.cells == tuple(cells_around_the_border())
    world, driver = World(track, 1), PursuitController(track)
    k = len(track.checkpoints)
    while not world.step(driver.act_world(world)).done and laps(world.score[0], k) < 1:
        pass
    assert world.alive[0] and laps(world.score[0], k) >= 1 and world.tick <= 1200


def test_clicking_a_port_marker_cycles_its_slot_and_another_slot_picks_it(window):
    lay_border(window)
    editor = window.editor
    before = editor.track.lap_length
    click(window, *editor.port_centre(2, 1))  # the chosen one: 1 -> 2
    assert editor.draft.ports[2] == 2
    click(window, *editor.port_centre(2, 2))  # 2 -> 0
    assert editor.draft.ports[2] == 0
    click(window, *editor.port_centre(2, 1))  # a slot not chosen: that one
    assert editor.draft.ports[2] == 1 and editor.track.lap_length == before
    click(window, *editor.port_centre(5, 0))
    assert editor.draft.ports[5] == 0 and editor.track.lap_length != before
    assert editor.draft.cells == cells_around_the_border()  # no cell changed


def test_z_undoes_and_esc_goes_back(window):
    lay_border(window)
    editor = window.editor
    click(window, *editor.cell_centre((2, 1)))  # a cell that does not touch the end
    assert "not grid neighbours" in editor.draft.verdict()
    press(window, key.Z)
    assert editor.draft.verdict() == ""
    press(window, key.Z, key.MOD_CTRL)  # undo the whole drag, one cell at a time
    assert len(editor.draft.cells) == 11
    press(window, key.ESCAPE)
    assert window.actions == ["back"]


def test_race_and_train_wait_for_a_loop_that_races(window):
    editor = window.editor
    drag_through(window, [editor.cell_centre(c) for c in [(0, 0), (1, 0), (2, 0), (2, 1)]])
    press(window, key.R)
    press(window, key.E)
    assert window.actions == [] and editor.message.startswith("cannot train yet")
    with pytest.raises(TrackError, match="cannot save: not a closed loop"):
        editor.save("never.json")
    editor.draft.clear()
    lay_border(window)
    press(window, key.R)
    press(window, key.E)
    (action, (x0, y0, x1, y1)), = [b for b in editor.buttons() if b[0] == "race"]
    click(window, (x0 + x1) / 2, (y0 + y1) / 2)
    assert window.actions == ["race", "train", "race"]


def test_a_drag_from_a_laid_cell_takes_cells_out_and_a_right_click_too(window):
    lay_border(window)
    editor = window.editor
    drag_through(window, [editor.cell_centre((4, 1)), editor.cell_centre((4, 2))])
    assert (4, 1) not in editor.draft.cells and (4, 2) not in editor.draft.cells
    click(window, *editor.cell_centre((0, 1)), button=mouse.RIGHT)
    assert (0, 1) not in editor.draft.cells
    click(window, *editor.cell_centre((2, 1)), button=mouse.RIGHT)  # not laid: nothing
    assert len(editor.draft.cells) == 9


def test_the_page_draws_the_road_when_the_loop_races_and_says_why_when_not(window):
    empty = pixels(window)
    assert share_near(empty, ASPHALT) < 0.001
    editor = window.editor
    drag_through(window, [editor.cell_centre(c) for c in cells_around_the_border()[:5]])
    half = pixels(window)
    texts = [label.text for label in editor.labels]
    assert editor.draft.verdict() in texts and editor.draft.verdict().startswith("not a closed")
    lay_border(window)
    editor.draft.clear()
    lay_border(window)
    full = pixels(window)
    assert share_near(full, ASPHALT) > 2 * share_near(half, ASPHALT) > 0.01
    assert any(t.startswith("races: 12 cells") for t in (lb.text for lb in editor.labels))


def test_shapes_are_rebuilt_only_when_the_draft_changes(window):
    batch = window.editor.batch
    for _ in range(3):
        window.on_draw()
    assert window.editor.batch is batch
    click(window, *window.editor.cell_centre((0, 0)))
    window.on_draw()
    assert window.editor.batch is not batch


def test_a_generated_track_opens_in_the_editor_and_a_gate_csv_says_it_cannot():
    track = generate_track(5)
    editor = Editor(track)
    assert editor.draft.verdict() == "" and np.array_equal(editor.track.gates, track.gates)
    assert editor.track.seed == 5
    plain = Track(track.left, track.right, track.gates, name="old.csv")
    editor.open(plain)
    assert editor.draft.cells == [] and "old.csv: not a tile track" in editor.message


def test_the_verdict_names_cells_by_the_numbers_the_grid_shows(window):
    editor = window.editor
    for cell in [(0, 0), (1, 0), (3, 2)]:  # the third does not touch the second
        click(window, *editor.cell_centre(cell))
    window.on_draw()
    texts = [label.text for label in editor.labels]
    assert "not a closed loop: cells 2 and 3 are not grid neighbours" in texts
    # the numbers drawn on those two cells are "2" and "3"
    numbers = {label.text: (label.x, label.y) for label in editor.labels[-3:]}
    for number, cell in (("2", (1, 0)), ("3", (3, 2))):
        x, y = numbers[number]
        cx, cy = editor.cell_centre(cell)
        half = editor.layout.zoom * 768 / 2  # half a tile, window px
        assert abs(x - cx) < half and abs(y - cy) < half
