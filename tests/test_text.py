"""Text set in place (worldtext.set_text: only the changed glyphs rewritten) draws the same
pixels as pyglet's relayout, in every kind of label the window uses; and the text clocks
of the panels come due in different frames."""

import pyglet

pyglet.options["headless"] = True

import numpy as np  # noqa: E402
import pyglet.window  # noqa: E402
import pytest  # noqa: E402

from racer.ui.world import worldtext  # noqa: E402
from racer.ui.world.worldtext import TextClock, free_phase, set_text  # noqa: E402

W, H = 480, 120


@pytest.fixture(scope="module")
def window():
    win = pyglet.window.Window(W, H, visible=False)
    yield win
    win.close()


def pixels(window, batch) -> np.ndarray:
    window.switch_to()
    window.clear()
    batch.draw()
    data = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    return np.frombuffer(data.get_data("RGBA", W * 4), np.uint8).reshape(H, W, 4).copy()


def texts(seed: int) -> list[str]:
    """What the panels show, changing as they do: digits (most), a sign, a length."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(40):
        v = rng.random() * (1 if k % 13 else 1000) * (-1 if k % 9 == 4 else 1)
        out.append(f"steer {v:+.2f}  car {rng.integers(1, 41):>2}  lap {k // 10 + 1}"
                   + ("  CRASHED" if k % 7 == 3 else ""))
    return out


@pytest.mark.parametrize("style", [
    {}, {"font_name": "monospace"}, {"weight": "bold", "font_size": 14},
    {"anchor_x": "right", "x": W - 8}, {"anchor_x": "center", "anchor_y": "top", "x": W // 2,
                                        "y": H - 4}])
def test_text_set_in_place_draws_what_a_relayout_draws(window, style):
    style = {"x": 8, "y": 40, "font_size": 10, **style}
    batches = [pyglet.graphics.Batch(), pyglet.graphics.Batch()]
    relaid, in_place = (pyglet.text.Label("steer +0.00  car  1  lap 1", batch=b, **style)
                        for b in batches)
    quick, digits_only, before = 0, 0, relaid.text
    for text in texts(len(style)):
        digits_only += len(text) == len(before) and all(
            a == b or a.isdigit() and b.isdigit() for a, b in zip(text, before, strict=True))
        before = text
        old_lists = [id(v) for box in in_place._boxes for v in box.vertex_lists]
        relaid.text = text
        set_text(in_place, text)
        quick += old_lists == [id(v) for box in in_place._boxes for v in box.vertex_lists]
        assert in_place.text == text and in_place.content_width == relaid.content_width
        assert np.array_equal(pixels(window, batches[0]), pixels(window, batches[1])), text
    assert quick >= digits_only > 5  # a number's new digits: in place, not relaid


def test_world_text_set_in_place_draws_what_a_relayout_draws(window):
    window.switch_to()
    batches = [pyglet.graphics.Batch(), pyglet.graphics.Batch()]
    relaid, in_place = (worldtext.WorldText(b, 0, font_size=9) for b in batches)
    for k, value in enumerate(np.random.default_rng(3).random(30)):
        relaid.shadow.text = relaid.label.text = f"{value:.2f}"  # pyglet's own way
        relaid.move(100 + k, 60)
        in_place.set(f"{value:.2f}", 100 + k, 60)
        assert np.array_equal(pixels(window, batches[0]), pixels(window, batches[1]))


def test_text_clocks_made_together_come_due_in_different_frames(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(worldtext.time, "perf_counter", lambda: now[0])
    monkeypatch.setattr(TextClock, "_alive", type(TextClock._alive)())
    clocks = [TextClock() for _ in range(4)]  # the HUD, leaderboard, readings, numbers
    assert sorted(c.phase for c in clocks) == [0.0, 0.25, 0.5, 0.75]
    for clock in clocks:
        clock.due()
    due_at = {id(c): [] for c in clocks}
    for frame in range(60):  # a second at 60 frames a second
        now[0] = 100.0 + (frame + 1) / 60
        for clock in clocks:
            if clock.due():
                due_at[id(clock)].append(frame)
    assert all(len(frames) == 10 for frames in due_at.values())  # 10 times a second each
    frames = [f for fs in due_at.values() for f in fs]
    assert len(set(frames)) == len(frames)  # never two in one frame


def test_a_new_clock_takes_the_middle_of_the_widest_gap():
    assert free_phase([]) == 0.0
    assert free_phase([0.0]) == 0.5
    assert free_phase([0.9, 0.1]) == pytest.approx(0.5)
    assert free_phase([0.0, 0.5, 0.25]) == pytest.approx(0.75)
