"""The network panel in a hidden headless pyglet window: its labels, neurons, connections,
gauges, Q chart and lineage, read from its shapes and from the frame it draws; an update
with new activations builds nothing; and what a frame of it costs."""

from __future__ import annotations

import pyglet

pyglet.options["headless"] = True

import gc  # noqa: E402
from collections import deque  # noqa: E402
from collections.abc import Iterator  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402
import pyglet.window  # noqa: E402
import pytest  # noqa: E402

from racer.agents.evolution import Evolution  # noqa: E402
from racer.agents.inspect import NetworkView, lineage, network_of, q_values  # noqa: E402
from racer.config import EvolutionConfig, TD3Config  # noqa: E402
from racer.ui.panels import network_view  # noqa: E402
from racer.ui.panels.network_view import (  # noqa: E402
    INPUTS,
    MAX_LINES,
    MAX_NEURONS,
    NEGATIVE,
    POSITIVE,
    TEXT_PER_FRAME,
    ZERO,
    NetworkPanel,
    diverging,
    lineage_text,
)

W, H = 1280, 720
BOX = (20, 20, 420, 300)


@pytest.fixture
def panel(window) -> Iterator[NetworkPanel]:
    panel = NetworkPanel()
    yield panel
    panel.delete()


def ea_brain() -> Evolution:
    return Evolution(replace(EvolutionConfig(population=6), hidden="tanh"), seed=2)


def td3_brain(**changes):
    from racer.agents.td3 import TD3Brain

    return TD3Brain(replace(TD3Config(), cars=2, warmup=0, **changes), seed=0)


def observations(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((n, 6), dtype=np.float32)


def frame(window, panel) -> np.ndarray:
    window.switch_to()
    window.clear()
    panel.draw()
    data = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
    return np.frombuffer(data.get_data("RGB", W * 3), dtype=np.uint8).reshape(H, W, 3)


def star() -> NetworkView:
    """6-1-2 by hand: every input feeds one neuron, +1, -0.5, 0.25, -1, 0.5, 0.1."""
    w0 = np.array([[1.0], [-0.5], [0.25], [-1.0], [0.5], [0.1]])
    w1 = np.array([[0.8, -0.4]])
    obs = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    hidden = np.array([-1.0])
    return NetworkView([w0, w1], [None, None], [obs, hidden, np.array([0.9, 0.5])],
                       (0.8, 0.5))


def test_the_six_inputs_are_labelled_with_their_values(panel):
    brain, obs = ea_brain(), observations(6)
    panel.update(network_of(brain, 3, obs[3]), *BOX)
    labels = [panel.labels[f"input{k}"] for k in range(6)]
    assert [label.text for label in labels] == [
        f"{name} {value:.2f}" for name, value in zip(INPUTS, obs[3], strict=True)]
    assert INPUTS == ("left", "front-left", "front", "front-right", "right", "speed")
    inputs = panel.centres[0]
    for label, (cx, cy) in zip(labels, inputs, strict=True):
        assert label.y == pytest.approx(cy, abs=0.5) and label.x < cx  # (whole px) beside
        # its neuron, on the left
        assert label.x - label.content_width > BOX[0]  # inside the panel
    assert list(inputs[:, 1]) == sorted(inputs[:, 1], reverse=True)  # left ray on top


def test_every_layer_shows_its_neurons_and_a_connection_between_each_pair(panel):
    view = network_of(ea_brain(), 0, observations(1)[0])
    panel.update(view, *BOX)
    assert [len(i) for i in panel.shown] == [6, 4, 4, 2]
    assert [len(c) for c in panel.centres] == [6, 4, 4, 2] and len(panel.neuron_colours) == 16
    assert len(panel.line_weights) == 6 * 4 + 4 * 4 + 4 * 2 == 48
    np.testing.assert_array_equal(panel.line_weights[:24], view.weights[0].ravel())
    assert not any(name.startswith("more") for name in panel.labels)
    xs = [c[0, 0] for c in panel.centres]
    assert xs == sorted(xs) and BOX[0] < xs[0] and xs[-1] < BOX[0] + BOX[2]


def test_a_large_layer_shows_its_most_active_neurons_and_how_many_more(panel):
    brain = td3_brain()
    view = network_of(brain, 0, observations(1)[0])
    assert view.sizes == (6, 32, 32, 2)
    panel.update(view, *BOX)
    assert [len(i) for i in panel.shown] == [6, MAX_NEURONS, MAX_NEURONS, 2]
    assert panel.labels["more1"].text == panel.labels["more2"].text == "+8 more"
    a = np.abs(view.activations[1])
    shown = panel.shown[1]
    assert list(shown) == sorted(shown)
    assert a[shown].min() >= np.delete(a, shown).max()


def test_connections_join_shown_neurons_the_strongest_where_there_are_many(panel):
    view = network_of(td3_brain(), 0, observations(1)[0])
    panel.update(view, *BOX)
    layer, src, dst = panel.line_index.T
    assert np.bincount(layer).tolist() == [MAX_LINES, MAX_LINES, 2 * MAX_NEURONS]
    for k in range(3):
        mine = layer == k
        assert set(src[mine]) <= set(panel.shown[k])
        assert set(dst[mine]) <= set(panel.shown[k + 1])
        w = view.weights[k]
        np.testing.assert_array_equal(panel.line_weights[mine], w[src[mine], dst[mine]])
        among = np.abs(w[np.ix_(panel.shown[k], panel.shown[k + 1])])
        assert np.abs(panel.line_weights[mine]).min() >= np.sort(among.ravel())[-MAX_LINES]


def test_connections_take_their_weights_sign_colour_and_magnitude_width(window, panel):
    view = star()
    panel.update(view, *BOX)
    colours, widths = panel.line_colours, panel.line_widths
    weights = panel.line_weights
    assert (colours[weights > 0, :3] == POSITIVE).all()
    assert (colours[weights < 0, :3] == NEGATIVE).all()
    first = np.abs(weights[:6])
    assert np.argmax(widths[:6]) in np.flatnonzero(first == first.max())  # widest: |w| = 1
    assert widths[0] == widths[3] and widths[0] == pytest.approx(2 * widths[4] - 0.5)
    assert colours[0, 3] > colours[5, 3]  # small weights fainter
    img = frame(window, panel)
    (x0, y0), (x1, y1) = panel.centres[0][0], panel.centres[1][0]
    for k, colour in ((0, POSITIVE), (3, NEGATIVE)):  # the midpoints of two thick lines
        (x0, y0) = panel.centres[0][k]
        px = img[int(round((y0 + y1) / 2)), int(round((x0 + x1) / 2))].astype(int)
        assert np.abs(px - colour).max() < 60, (k, px)


def test_neurons_take_their_activations_colour(window, panel):
    assert (diverging(np.array([1.0, -1.0, 0.0, 5.0]))[:, :3]
            == [POSITIVE, NEGATIVE, ZERO, POSITIVE]).all()
    panel.update(star(), *BOX)
    hidden, outputs = panel.neuron_colours[6], panel.neuron_colours[7:]
    assert (hidden[:3] == diverging(np.tanh([-1.0]))[0, :3]).all()  # bluish
    assert hidden[2] > hidden[0]
    assert (outputs[1, :3] == ZERO).all()  # a sigmoid's 0.5 is neutral: grey
    img = frame(window, panel)
    cx, cy = panel.centres[1][0]
    assert np.abs(img[int(cy), int(cx)].astype(int) - hidden[:3]).max() < 8


@pytest.mark.parametrize("steer", [0.5, -0.5])
def test_the_gauges_show_steer_from_the_centre_and_throttle_from_the_left(panel, steer):
    view = star()
    view.outputs = (steer, 0.25)
    panel.update(view, *BOX)
    assert panel.gauges == {"steer": steer, "throttle": 0.25}
    assert panel.labels["steer"].text == f"steer {steer:+.2f}"
    assert panel.labels["throttle"].text == "throttle 0.25"
    gx, gw = panel._gauge_box
    centre = gx + gw / 2
    bar = panel._steer
    assert bar.width == pytest.approx(gw / 4)
    if steer > 0:  # left: towards L
        assert bar.x + bar.width == pytest.approx(centre)
    else:
        assert bar.x == pytest.approx(centre)
    assert panel._throttle.x == pytest.approx(gx) and panel._throttle.width == pytest.approx(
        gw / 4)
    assert panel.labels["steer_L"].x < gx < gx + gw < panel.labels["steer_R"].x


def test_labels_catch_up_a_few_a_frame(panel):
    brain, obs = ea_brain(), observations(3)
    panel.update(network_of(brain, 0, obs[0]), *BOX)  # built: every label at once
    assert all(panel.labels[n].text == t for n, t in panel.texts.items())
    panel.update(network_of(brain, 0, obs[1]), *BOX)
    behind = [n for n, t in panel.texts.items() if panel.labels[n].text != t]
    assert len(behind) >= 6 - TEXT_PER_FRAME  # the inputs changed, two laid out
    assert panel.texts["input0"] == f"left {obs[1, 0]:.2f}"
    for _ in range(len(behind) // TEXT_PER_FRAME + 1):
        panel.update(network_of(brain, 0, obs[1]), *BOX)
    assert all(panel.labels[n].text == t for n, t in panel.texts.items())
    panel.update(network_of(brain, 0, obs[2]), *BOX)
    panel.catch_up()
    assert panel.labels["input5"].text == f"speed {obs[2, 5]:.2f}"


def count_objects() -> int:
    """Shapes and labels alive (type(), not isinstance: no object's __class__ is asked)."""
    gc.collect()
    kinds = (pyglet.shapes.ShapeBase, pyglet.text.Label)
    return sum(issubclass(type(o), kinds) for o in gc.get_objects())


@pytest.mark.parametrize("kind", ["ea", "td3"])
def test_an_update_with_new_activations_builds_no_shapes(panel, kind):
    brain = ea_brain() if kind == "ea" else td3_brain()
    obs = observations(30)
    q = deque(maxlen=100)
    panel.update(network_of(brain, 0, obs[0]), *BOX, q_history=[(1.0, 2.0)],
                 lineage=lineage(brain, 0))
    before, rebuilds = count_objects(), panel.rebuilds
    lists = (id(panel._lines), id(panel._discs))
    items = list(panel._items)  # every shape, label and vertex list the panel made
    colours = panel.neuron_colours.copy()
    for k in range(1, 30):
        q.append(q_values(brain, obs[k]) or (float(k), None))
        panel.update(network_of(brain, k % 2, obs[k]), *BOX, q_history=q,
                     lineage=lineage(brain, k % 2))
        panel.draw()
    assert panel.rebuilds == rebuilds and (id(panel._lines), id(panel._discs)) == lists
    assert count_objects() == before and panel._items == items
    assert not np.array_equal(colours, panel.neuron_colours)  # it did change
    panel.update(network_of(brain, 0, obs[0]), 30, 20, 420, 300)  # moved: built again
    assert panel.rebuilds == rebuilds + 1


def test_the_q_chart_shows_only_with_a_history(panel):
    brain = td3_brain()
    obs = observations(50)
    view = network_of(brain, 0, obs[0])
    panel.update(view, *BOX)
    assert "q1" not in panel.labels and panel.q_series == []
    history = [q_values(brain, o) for o in obs]
    panel.update(view, *BOX, q_history=history)
    q1, q2 = history[-1]
    assert panel.labels["q1"].text == f"Q1 {q1:.2f}" and panel.labels["q2"].text == f"Q2 {q2:.2f}"
    assert [len(s) for s in panel.q_series] == [50, 50]
    bx, by, bw, bh = panel._q_box
    points = np.concatenate(panel.q_series)
    assert points[:, 0].max() == pytest.approx(bx + bw)  # the newest at the right edge
    assert by - 1e-6 <= points[:, 1].min() and points[:, 1].max() <= by + bh + 1e-6
    assert float(panel.labels["q_high"].text) >= max(max(h) for h in history) - 0.05
    long = [(float(k), float(-k)) for k in range(500)]  # more than the chart shows
    panel.update(view, *BOX, q_history=long)
    assert [len(s) for s in panel.q_series] == [network_view.CHART_POINTS] * 2
    assert panel.q_series[0][-1, 0] == pytest.approx(bx + bw)
    assert panel.q_series[0][0, 0] == pytest.approx(bx)  # the oldest of the last Q_POINTS
    panel.catch_up()
    assert panel.labels["q1"].text == "Q1 499.00" and panel.labels["q_low"].text == "-499"
    ddpg = td3_brain().__class__(replace(TD3Config(), cars=1, warmup=0).as_ddpg(), seed=0)
    one = [q_values(ddpg, o) for o in obs]
    assert all(q[1] is None for q in one)
    panel.update(network_of(ddpg, 0, obs[0]), *BOX, q_history=one)
    assert panel.labels["q2"].text == "" and len(panel.q_series[1]) == 0


def test_the_ea_panel_tells_the_cars_lineage(panel):
    assert lineage_text({"generation": 11, "parents": [2, 16], "parent_fitness": [41.0, 39.0],
                         "kept": False, "fitness_so_far": 12.0}) == (
        "generation 12, fitness so far 12 checkpoints\n"
        "parents: car 3, 17 of generation 11 (41, 39 checkpoints), mutated")
    assert lineage_text({"generation": 0, "parents": [], "parent_fitness": [], "kept": False,
                         "fitness_so_far": 1.0}).startswith(
        "generation 1, fitness so far 1 checkpoint\na random network")
    brain = ea_brain()
    panel.update(network_of(brain, 1, observations(1)[0]), *BOX, lineage=lineage(brain, 1))
    assert panel.labels["lineage"].text == lineage_text(lineage(brain, 1))
    assert "q1" not in panel.labels


def test_a_driver_without_a_network_says_so(panel):
    panel.update(None, *BOX, title="car 1 - Pursuit")
    assert panel.labels["title"].text == "car 1 - Pursuit"
    assert "no network" in panel.labels["message"].text
    assert "input0" not in panel.labels
