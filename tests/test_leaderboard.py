"""The leaderboard panel, in a hidden headless pyglet window: its lines, colours, place and
scale, read from its labels and from the frame it draws."""

from __future__ import annotations

import pyglet

pyglet.options["headless"] = True

from collections.abc import Iterator  # noqa: E402

import numpy as np  # noqa: E402
import pyglet.window  # noqa: E402
import pytest  # noqa: E402

from racer.ui.panels import leaderboard  # noqa: E402
from racer.ui.panels.leaderboard import HEADER, Leaderboard, row_text  # noqa: E402
from racer.ui.world.render import CAR_COLOURS, HIGHLIGHT  # noqa: E402

W, H = 640, 400


@pytest.fixture
def board(window) -> Iterator[Leaderboard]:
    board = Leaderboard()
    yield board
    board.delete()


def row(rank: int, car: int, checkpoints: int, lap: int = 0, gap: int = 0,
        crashed: bool = False, best_lap: float | None = None) -> dict:
    return {"rank": rank, "car": car, "checkpoints": checkpoints, "lap": lap, "gap": gap,
            "crashed": crashed, "best_lap": best_lap}


ROWS = [row(1, 4, 93, 2, 0, best_lap=11.84), row(2, 0, 90, 2, 3, best_lap=12.25),
        row(3, 7, 41, 0, 52, crashed=True), row(4, 2, 12, 0, 81)]


def shown(board: Leaderboard) -> list[pyglet.text.Label]:
    return [label for label in board.lines if label.visible]


def test_rows_read_in_order_between_header_and_footer(board):
    board.update(ROWS, selected=0, x_right=W - 8, y_top=H - 8, race_best=11.84,
                 run_best=11.5)
    texts = [label.text for label in shown(board)]
    assert texts[0] == HEADER == "   #  car  checkpoints  lap   gap  best lap"
    assert texts[1:-1] == [
        "   1    5           93    3     -    11.8 s",  # cars and laps count from 1
        "   2    1           90    3    +3    12.2 s",
        "x  3    8           41    1   +52         -",
        "   4    3           12    1   +81         -",
    ]
    assert texts[-1] == "best lap: race 11.8 s, run 11.5 s"
    tops = [label.y for label in shown(board)]
    assert tops == sorted(tops, reverse=True)  # top to bottom


def test_columns_line_up_under_their_titles():
    for r in [*ROWS, row(12, 39, 1234, 25, 999, best_lap=123.45)]:
        line = row_text(r)
        assert len(line) == len(HEADER)
        for title, value in (("car", r["car"] + 1), ("checkpoints", r["checkpoints"]),
                             ("lap", r["lap"] + 1)):
            end = HEADER.index(" " + title) + len(title) + 1
            assert line[:end].endswith(str(value))


def test_no_best_lap_yet_reads_a_dash(board):
    board.update(ROWS[2:], selected=0, x_right=W, y_top=H)
    assert shown(board)[-1].text == "best lap: race -, run -"


def test_the_selected_car_is_highlighted_and_a_crashed_one_dimmed(board):
    board.update(ROWS, selected=0, x_right=W - 8, y_top=H - 8)
    lines = shown(board)
    colours = [tuple(label.color) for label in lines[1:-1]]
    assert colours[1] == HIGHLIGHT  # car 0 is the second row
    assert colours[0] == colours[3] == tuple(leaderboard.TEXT)
    assert colours[2] == leaderboard.DIM and lines[3].text.startswith("x")
    assert board.bar.visible
    assert board.bar.y <= lines[2].y <= board.bar.y + board.bar.height + 1
    swatches = [tuple(s.color) for s in board.swatches if s.visible]
    assert swatches[0][:3] == CAR_COLOURS[4][:3] and swatches[0][3] == 255
    assert swatches[2][3] < 255  # crashed: faded
    board.update(ROWS, selected=9, x_right=W - 8, y_top=H - 8)  # not among the rows
    assert not board.bar.visible
    assert HIGHLIGHT not in [tuple(label.color) for label in shown(board)]


def test_the_panel_hangs_from_its_top_right_corner(board):
    board.update(ROWS, selected=4, x_right=600, y_top=380)
    panel = board.panel
    assert panel.x + panel.width == pytest.approx(600)
    assert panel.y + panel.height == pytest.approx(380)
    assert board.height == pytest.approx(panel.height)
    for label in shown(board):
        assert panel.x < label.x and label.x + label.content_width < 600
        assert label.y <= 380 and label.y - label.content_height >= panel.y
    board.update(ROWS, selected=4, x_right=500, y_top=300)  # moved, text unchanged
    assert panel.x + panel.width == pytest.approx(500)
    assert panel.y + panel.height == pytest.approx(300)


def test_text_scales_and_relays_out_only_when_it_changed(board, monkeypatch):
    calls = []
    relayout = board._relayout
    monkeypatch.setattr(board, "_relayout", lambda *a: (calls.append(a), relayout(*a)))
    board.update(ROWS, 0, W, H)
    small = (board.height, board.panel.width, shown(board)[0].font_size)
    board.update(ROWS, 0, W - 10, H - 10)
    board.update(ROWS, 0, W, H)
    assert len(calls) == 1  # moving the panel lays nothing out again
    board.update(ROWS, 0, W, H, scale=2.0)
    assert len(calls) == 2
    big = (board.height, board.panel.width, shown(board)[0].font_size)
    assert big[2] == 2 * small[2]
    assert 1.8 < big[0] / small[0] < 2.2 and 1.8 < big[1] / small[1] < 2.2
    board.update(ROWS[:2], 0, W, H, scale=2.0)
    assert len(calls) == 3 and len(shown(board)) == 4  # fewer rows: header, 2, footer
    assert board.height < big[0]


def test_the_drawn_panel_shows_the_highlight_in_the_selected_row(window, board):
    board.update(ROWS, selected=0, x_right=W - 8, y_top=H - 8)
    for swatch in board.swatches:  # (car 3's mark, by its number, is yellow too)
        swatch.visible = False
    window.switch_to()
    window.clear()
    board.draw()
    data = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    img = np.frombuffer(data.get_data("RGB", W * 3), dtype=np.uint8).reshape(H, W, 3)
    bar = board.bar
    rows = slice(int(bar.y) + 1, int(bar.y + bar.height) - 1)
    cols = slice(int(bar.x) + 30, int(bar.x + bar.width) - 2)
    near = (np.abs(img[rows, cols].astype(int) - HIGHLIGHT[:3]) < 40).all(axis=-1)
    assert near.sum() > 20  # the yellow text
    outside = img[int(board.panel.y) + 2:int(bar.y) - 2, cols]
    assert not (np.abs(outside.astype(int) - HIGHLIGHT[:3]) < 40).all(axis=-1).any()
    assert img[:int(board.panel.y) - 2].max() == 0  # nothing below the panel
