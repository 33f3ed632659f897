"""The HUD's live chart: round ticks, what a viewer reads after the first row, validation
only where there is some, a resize that moves it, and pixels in the max colour."""

import math

import numpy as np
import pyglet
import pytest
from hypothesis import given
from hypothesis import strategies as st

pyglet.options["headless"] = True

from racer.ui.panels.chart import MAX_COLOUR, MAX_POINTS, LiveChart, nice_ticks  # noqa: E402


def rows(n: int, val_every: int = 0) -> list[dict]:
    """``n`` history rows whose max climbs 2, 3, 4, ... and whose mean is 60% of it;
    every ``val_every``-th row validated (val_mean), the others None."""
    return [{"index": i, "max": 2 + i, "mean": round(0.6 * (2 + i), 2),
             "val_mean": 1.5 + i if val_every and (i + 1) % val_every == 0 else None}
            for i in range(n)]


def texts(labels) -> list[str]:
    return [label.text for label in labels]


@pytest.fixture
def chart(headless_gl):
    live = LiveChart()
    yield live
    live.delete()


# -- nice_ticks ----------------------------------------------------------------------------

@pytest.mark.parametrize(("low", "high", "kwargs", "expected"), [
    (0, 7, {}, [0, 2, 4, 6, 8]),
    (0, 10, {}, [0, 2.5, 5, 7.5, 10]),
    (0, 100, {}, [0, 25, 50, 75, 100]),
    (0, 0.3, {}, [0, 0.1, 0.2, 0.3]),
    (0, 1, {}, [0, 0.25, 0.5, 0.75, 1]),
    (0, 1, {"integer": True}, [0, 1]),
    (1, 60, {"integer": True}, [0, 20, 40, 60]),
    (51, 250, {"integer": True}, [50, 100, 150, 200, 250]),
    (0, 2.2, {"integer": True}, [0, 1, 2, 3]),
    (0, 90, {"integer": True}, [0, 25, 50, 75, 100]),
    (3, 3, {}, [2.5, 2.75, 3, 3.25, 3.5]),
])
def test_nice_ticks_cover_known_ranges_with_round_steps(low, high, kwargs, expected):
    assert nice_ticks(low, high, **kwargs) == expected


@pytest.mark.parametrize(("low", "high"), [(1, 0), (0, math.inf), (math.nan, 1)])
def test_nice_ticks_refuse_an_empty_or_infinite_range(low, high):
    with pytest.raises(ValueError, match="nice_ticks"):
        nice_ticks(low, high)


@given(low=st.floats(-1e6, 1e6), span=st.floats(1e-3, 1e6), count=st.integers(2, 8),
       integer=st.booleans())
def test_nice_ticks_increase_by_a_round_step_and_just_cover_the_range(low, span, count,
                                                                      integer):
    high = low + span
    ticks = nice_ticks(low, high, count, integer=integer)
    steps = np.diff(ticks)
    step = float(steps[0])
    assert np.all(steps > 0)
    assert np.allclose(steps, step, rtol=1e-6)
    mantissa = step / 10.0 ** math.floor(math.log10(step))  # 10 where step = 0.00999...
    assert any(math.isclose(mantissa, m, rel_tol=1e-6) for m in (1, 2, 2.5, 5, 10))
    if integer:
        assert step >= 1 and step == round(step)
    eps = 1e-9 * max(1.0, abs(low), abs(high))
    assert ticks[0] <= low + eps and ticks[-1] >= high - eps  # covering
    assert ticks[0] > low - step - eps and ticks[-1] < high + step + eps  # by under a step
    assert len(ticks) <= count + 3 or (integer and step == 1)


# -- what the chart shows ------------------------------------------------------------------

def test_after_one_row_the_chart_shows_axes_its_point_legend_and_values(chart):
    chart.update(rows(1), "generation", 10, 10, 300, 150)
    assert texts(chart.y_ticks) == ["0", "1", "2"]  # max 2: from 0, round steps, covering
    assert texts(chart.x_ticks) == ["1"]  # index 0 is generation 1, as the HUD says
    assert chart.x_axis is not None and chart.y_axis is not None
    legend = texts(chart.legend)
    assert "max" in legend and "mean" in legend and "val" not in legend
    assert "max 2" in chart.readout.text and "mean 1.2" in chart.readout.text
    assert "val" not in chart.readout.text
    assert len(chart.series["max"]) == len(chart.series["mean"]) == 1
    (px, py), = chart.series["max"]
    assert chart.x_axis.x < px < chart.x_axis.x2 and chart.x_axis.y < py <= chart.y_axis.y2


def test_no_rows_still_draws_the_axes(chart):
    chart.update([], "episode", 0, 0, 300, 150)
    assert chart.x_axis is not None and chart.x_ticks == [] and chart.series == {}


def test_x_ticks_number_rows_from_one_and_y_ticks_cover_the_top_score(chart):
    chart.update(rows(60), "generation", 0, 0, 300, 150)
    assert texts(chart.x_ticks) == ["20", "40", "60"]
    assert texts(chart.y_ticks) == ["0", "20", "40", "60", "80"]  # max reaches 61
    first, last = chart.series["max"][0][0], chart.series["max"][-1][0]
    tick_20, tick_60 = chart.x_ticks[0].x, chart.x_ticks[-1].x
    assert last == pytest.approx(tick_60)  # the newest row is generation 60
    assert first == pytest.approx(tick_20 - (tick_60 - tick_20) * 19 / 40)  # the oldest is 1


def test_the_moving_averages_follow_the_rows(chart):
    chart.update(rows(30), "generation", 0, 0, 300, 150)
    raw = [p[1] for p in chart.series["max"]]
    avg = [p[1] for p in chart.series["max_avg"]]
    assert avg[0] == pytest.approx(raw[0])
    assert avg[-1] == pytest.approx(np.mean(raw[-10:]))  # y is linear in the score


@pytest.mark.parametrize("missing", [None, math.nan, "absent"])
def test_val_shows_only_when_some_row_has_a_finite_val_mean(chart, missing):
    unvalidated = rows(8)
    for row in unvalidated:
        if missing == "absent":
            del row["val_mean"]
        else:
            row["val_mean"] = missing
    chart.update(unvalidated, "episode", 0, 0, 300, 150)
    assert "val" not in texts(chart.legend) and "val" not in chart.readout.text
    assert chart.series["val"] == []
    chart.delete()  # a chart takes rows as append-only: a new history wants a new chart
    chart.update(rows(8, val_every=3), "episode", 0, 0, 300, 150)  # rows 3 and 6 validated
    assert "val" in texts(chart.legend)
    assert "val 6.5" in chart.readout.text  # the last validation, row 6's, not row 8's
    assert [p[0] for p in chart.series["val"]] == [chart.series["max"][i][0] for i in (2, 5)]


def test_it_shows_the_newest_200_rows(chart):
    chart.update(rows(250), "race", 0, 0, 300, 150)
    assert len(chart.series["max"]) == MAX_POINTS
    numbers = [float(t) for t in texts(chart.x_ticks)]
    assert numbers[0] >= 51 and numbers[-1] == 250  # rows 51 .. 250
    assert "race 250" in chart.readout.text


def test_a_resize_moves_and_scales_the_chart(chart):
    chart.update(rows(5), "generation", 10, 10, 300, 150)
    left, right, top = chart.x_axis.x, chart.x_axis.x2, chart.y_axis.y2
    chart.update(rows(5), "generation", 200, 10, 300, 150)
    assert chart.x_axis.x == pytest.approx(left + 190)
    assert chart.x_axis.x2 == pytest.approx(right + 190)
    chart.update(rows(5), "generation", 200, 10, 600, 300, scale=2.0)
    assert chart.x_axis.x2 - chart.x_axis.x > 1.9 * (right - left)
    assert chart.y_axis.y2 > top
    assert chart.y_ticks[0].font_size == pytest.approx(2 * 7.0)


def test_an_unchanged_frame_does_not_rebuild(chart):
    history = rows(5)
    history[-1]["val_mean"] = math.nan  # NaN != NaN must not count as a change
    for _ in range(3):
        chart.update([dict(r) for r in history], "generation", 0, 0, 300, 150)
    assert chart.rebuilds == 1
    chart.update(history + rows(6)[-1:], "generation", 0, 0, 300, 150)
    assert chart.rebuilds == 2
    chart.update(history + rows(6)[-1:], "generation", 0, 0, 300, 151)
    assert chart.rebuilds == 3


def test_delete_removes_every_shape_and_label(headless_gl):
    batch = pyglet.graphics.Batch()
    chart = LiveChart(batch)
    chart.update(rows(12, val_every=4), "generation", 0, 0, 300, 150)
    assert chart._items
    chart.delete()
    assert chart._items == [] and chart.x_axis is None and chart.legend == []
    chart.draw()  # a shared batch is its owner's to draw: nothing happens, nothing breaks


def test_the_max_colour_is_drawn_inside_the_box(headless_gl):
    window = pyglet.window.Window(640, 360, visible=False)
    chart = LiveChart()
    try:
        box = (40, 100, 300, 150)
        chart.update(rows(6), "generation", *box)
        window.switch_to()
        window.clear()
        chart.draw()
        buffer = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
        data = buffer.get_data("RGBA", buffer.width * 4)
        image = np.frombuffer(data, dtype=np.uint8).reshape(buffer.height, buffer.width, 4)
        x, y, w, h = box
        inside = image[y:y + h, x:x + w, :3].astype(int)  # rows from the bottom, as GL has them
        outside = image[y + h + 5:, :, :3].astype(int)
        near = np.abs(inside - np.array(MAX_COLOUR[:3])).max(axis=2) <= 12
        assert near.sum() >= 20  # the max line and its average
        assert not (np.abs(outside - np.array(MAX_COLOUR[:3])).max(axis=2) <= 12).any()
    finally:
        chart.delete()
        window.close()
