"""The network panel (key V): the selected car's network, live. The inputs labelled with
their values (five rays and speed), every layer's neurons as discs coloured by activation,
every connection as a line coloured by its weight's sign and as wide as its magnitude (to
the layer's largest), the outputs as a steer gauge (-1 .. 1, left is positive) and a
throttle bar (0 .. 1); for TD3 / DDPG a line chart of the critics' Q values over the last
seconds, for the EA the car's lineage. Drawn in window px into the box the caller gives;
every size times ``scale`` (1.0 at 1280 x 720, where the box is about 420 x 300 px).

It is drawn every frame, so it is cheap: the shapes are built once per network shape and
box (``rebuilds`` counts it); a frame rewrites the colours and corners of the existing
vertex lists in a few numpy writes, and lays out again at most ``TEXT_PER_FRAME`` labels
whose text changed. A layer of more than ``MAX_NEURONS`` shows its ``MAX_NEURONS`` most
active neurons (largest |activation|, in index order) and a "+N more" note; connections
are drawn between shown neurons only, at most ``MAX_LINES`` (the largest |w|) a pair of
layers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pyglet
from pyglet import shapes

from racer.agents.inspect import NetworkView
from racer.ui.panels.hud import INPUT_NAMES, TEXT
from racer.ui.panels.layout import readable
from racer.ui.world.mesh import Mesh, MeshGroup, discs, flat_shader, quads, segments_as_lines
from racer.ui.world.worldtext import set_text

INPUTS = (*INPUT_NAMES, "speed")
"""The six inputs, top to bottom: the rays left to right, then the speed."""
PANEL = (20, 24, 28, 255)
"""Opaque, unlike the HUD's: a software renderer fills it faster without blending."""
DIM = (160, 168, 176, 255)
NEGATIVE = np.array([70, 150, 255])
"""Blue: a negative activation or weight."""
POSITIVE = np.array([255, 150, 40])
"""Orange: a positive one."""
ZERO = np.array([110, 114, 120])
"""Grey: zero (colours blend from it to blue or orange)."""
Q_COLOURS = ((110, 215, 120, 255), (220, 110, 220, 255))
"""Q1 green, Q2 magenta."""
MAX_NEURONS = 24
"""The most neurons a layer shows."""
MAX_LINES = 48
"""The most connections drawn between two layers (the largest |w|): llvmpipe, the
software renderer of headless pyglet, draws a long thin line for about 5 us, so TD3's
24 x 24 would cost 3 ms a frame; 48 keep the EA's 6-4-4-2 whole."""
TEXT_PER_FRAME = 2
"""The most labels laid out again in one frame (see NetworkPanel.texts)."""
Q_POINTS = 240
"""The Q chart's newest values shown (4 s at 60 frames a second)..."""
CHART_POINTS = 80
"""... through at most this many points (every third): each is two triangles to draw."""
FONT_SIZE = 9.0
"""Points at scale 1."""
SEGMENTS = 12
"""Of each neuron's disc (a small one's: 6, which looks as round)."""


def diverging(values: np.ndarray) -> np.ndarray:
    """(n, 4) uint8 colours of ``values`` in [-1, 1] (clipped): blue - grey - orange."""
    t = np.clip(np.asarray(values, dtype=np.float64), -1.0, 1.0)[:, None]
    rgb = ZERO + np.abs(t) * (np.where(t < 0, NEGATIVE, POSITIVE) - ZERO)
    return np.concatenate([rgb, np.full((len(t), 1), 255.0)], axis=1).astype(np.uint8)


def shown_neurons(activation: np.ndarray, cap: int = MAX_NEURONS) -> np.ndarray:
    """Indices of a layer's shown neurons, ascending: all, or the ``cap`` most active."""
    n = len(activation)
    if n <= cap:
        return np.arange(n)
    return np.sort(np.argsort(-np.abs(activation), kind="stable")[:cap])


def colour_values(view: NetworkView) -> list[np.ndarray]:
    """Per layer, the value in [-1, 1] a neuron's colour shows: the inputs as they are
    (0 .. 1), hidden layers tanh of their activation, the outputs centred (a sigmoid's
    0.5, which steers straight, is grey)."""
    values = [np.asarray(view.activations[0], dtype=np.float64)]
    values += [np.tanh(np.asarray(a, dtype=np.float64)) for a in view.activations[1:-1]]
    out = np.asarray(view.activations[-1], dtype=np.float64)
    values.append(2.0 * out - 1.0 if view.output_activation == "sigmoid" else out)
    return values


def lineage_text(info: dict) -> str:
    """The EA's lineage in two lines, cars and generations counted from 1 as the HUD does."""
    g, parents, fitness = info["generation"], info["parents"], info["parent_fitness"]
    if g == 0:
        origin = "a random network (the first generation)"
    elif not parents:
        origin = "parents not recorded (a resumed run)"
    else:
        cars = ", ".join(str(p + 1) for p in parents)
        scores = ", ".join(f"{f:g}" for f in fitness)
        origin = (f"parent{'s' if len(parents) > 1 else ''}: car {cars} of generation {g} "
                  f"({scores} checkpoints), " + ("kept unmutated" if info["kept"] else "mutated"))
    so_far = info["fitness_so_far"]
    return (f"generation {g + 1}, fitness so far {so_far:g} "
            f"checkpoint{'' if so_far == 1 else 's'}\n{origin}")


def _write(vertex_list, name: str, data: np.ndarray) -> None:
    """Rewrite a vertex list's attribute whole, in one memory copy."""
    np.ctypeslib.as_array(getattr(vertex_list, name))[:] = data.reshape(-1)


class NetworkPanel:
    """The panel; ``update`` every frame, then ``draw``."""

    def __init__(self) -> None:
        self.batch = pyglet.graphics.Batch()
        program = flat_shader()
        self._groups = [MeshGroup(program, 0, blend=False), MeshGroup(program, 1),
                        MeshGroup(program, 2), MeshGroup(program, 3), pyglet.graphics.Group(4),
                        MeshGroup(program, 5), pyglet.graphics.Group(6)]
        self._key: tuple | None = None
        self._items: list = []  # every shape, label and vertex list of the current picture
        self.rebuilds = 0
        """How often the shapes were built (a frame of the same network and box: none)."""
        self.labels: dict[str, pyglet.text.Label] = {}
        """By name: title, shape, message, lineage, steer, throttle, q1, q2, q_high, q_low,
        input0 .. input5, and more1 .. (the "+N more" notes of capped layers)."""
        self.texts: dict[str, str] = {}
        """The text each label is to show; a label catches up within a few frames (at
        most ``TEXT_PER_FRAME`` labels are laid out again a frame, the longest waiting
        first: a relayout costs about 0.1 ms, and text changing 60 times a second cannot
        be read anyway)."""
        self._stale: dict[str, None] = {}  # labels behind their text, oldest first
        self.shown: list[np.ndarray] = []
        """Per layer, the indices of the neurons shown (slots top to bottom)."""
        self.centres: list[np.ndarray] = []
        """Per layer, the shown neurons' centres (n, 2) px."""
        self.neuron_colours = np.zeros((0, 4), np.uint8)
        """(M, 4) every shown neuron's colour, layer after layer."""
        self.line_index = np.zeros((0, 3), np.int64)
        """(L, 3) every drawn connection: layer, neuron from, neuron to (their indices)."""
        self.line_weights = np.zeros(0)
        """(L,) their weights."""
        self.line_colours = np.zeros((0, 4), np.uint8)
        self.line_widths = np.zeros(0)
        """(L,) px."""
        self.gauges: dict[str, float] = {}
        """The values the gauges show: steer, throttle."""
        self.q_series: list[np.ndarray] = []
        """The chart's drawn points (n, 2) px, Q1 then Q2 (empty when not drawn)."""
        self._drawn: np.ndarray | None = None
        self._seen: tuple | None = None
        """What the shapes show: the title, lineage, activations, outputs and the newest Q
        (a frame without a tick shows the same: nothing is computed or written)."""

    # ------------------------------------------------------------------ building

    def _clear(self) -> None:
        for item in self._items:
            item.delete()
        self._items, self.labels, self.shown, self.centres = [], {}, [], []
        self.texts, self._stale, self._drawn = {}, {}, None

    def _label(self, name: str, x: float, y: float, size: float, colour=TEXT, text: str = "",
               **kw) -> pyglet.text.Label:
        # whole px: at a fraction of one, a small font's "." can fall between two rows
        label = pyglet.text.Label(text, font_size=readable(size), x=round(x), y=round(y),
                                  color=colour, batch=self.batch, group=self._groups[6], **kw)
        self._items.append(label)
        self.labels[name], self.texts[name] = label, text
        return label

    def _rect(self, x, y, w, h, colour) -> shapes.Rectangle:
        rect = shapes.Rectangle(x, y, w, h, color=colour, batch=self.batch,
                                group=self._groups[4])
        self._items.append(rect)
        return rect

    def _mesh(self, mesh: Mesh, group: int):
        vertex_list = mesh.vertex_list(self.batch, self._groups[group])
        self._items.append(vertex_list)
        return vertex_list

    def _build(self, sizes, drawn, x, y, width, height, s, has_q, has_lineage) -> None:
        self.rebuilds += 1
        pad, font, line = 8 * s, FONT_SIZE * s, 1.45 * FONT_SIZE * s * 96 / 72
        top = y + height - pad
        back = Mesh()
        back.add(quads(np.array([[x, y]]), np.array([[x + width, y]]),
                       np.array([[x, y + height]]), np.array([[x + width, y + height]])), PANEL)
        self._mesh(back, 0)
        self._label("title", x + pad, top, font + s, anchor_y="top", weight="bold")
        self._label("shape", x + width - pad, top, font, DIM, anchor_x="right", anchor_y="top")
        top -= 1.25 * line
        if sizes is None:
            self._label("message", x + pad, top - line, font, DIM, anchor_y="top")
            return
        if has_lineage:
            self._label("lineage", x + pad, top, font, DIM, anchor_y="top", multiline=True,
                        width=int(width - 2 * pad))
            top -= 2.1 * line
        bottom = y + pad
        if has_q:
            self._build_q(x + pad, bottom, width - 2 * pad, 64 * s, s, font, line)
            bottom += 64 * s + pad
        if any(n > MAX_NEURONS for n in sizes):
            bottom += line  # room for the "+N more" notes
        top -= 0.4 * line
        # columns: input labels | layers ... | gauges
        left, gauge_w = x + pad + 104 * s, 96 * s
        xs = np.linspace(left + 8 * s, x + width - 2 * pad - gauge_w - 8 * s, len(drawn))
        radii, centres = [], []
        for i, n in enumerate(drawn):
            spacing = min((top - bottom) / n, 30 * s)
            radii.append(float(np.clip(0.36 * spacing, 2.0 * s, 8.0 * s)))
            ys = (top + bottom) / 2 + ((n - 1) / 2 - np.arange(n)) * spacing
            centres.append(np.stack([np.full(n, xs[i]), ys], axis=1))
            if sizes[i] > n:
                self._label(f"more{i}", xs[i], bottom - 0.3 * line, font * 0.9, DIM,
                            f"+{sizes[i] - n} more", anchor_x="center", anchor_y="top")
        self.centres = centres
        for k, (cx, cy) in enumerate(centres[0][:len(INPUTS)].tolist()):
            self._label(f"input{k}", cx - radii[0] - 5 * s, cy, font, anchor_x="right",
                        anchor_y="center")
        # connections: quads whose corners each frame sets (which, and how wide)
        self._n_lines = [min(len(a) * len(b), MAX_LINES) for a, b in
                         zip(centres[:-1], centres[1:], strict=False)]
        lines = Mesh()
        lines.add(np.zeros((2 * sum(self._n_lines), 3, 2)), (0, 0, 0, 0))
        self._lines = self._mesh(lines, 1)
        # neurons: a dark disc under each, then its colour (rewritten each frame)
        neurons, rim = Mesh(), max(1.0, 0.9 * s)
        segments = [SEGMENTS if r >= 5 * s else 6 for r in radii]
        for c, r, n in zip(centres, radii, segments, strict=True):
            neurons.add(discs(c, r + rim, n), (16, 18, 22, 255))
        self._fill_from = neurons.n_vertices
        for c, r, n in zip(centres, radii, segments, strict=True):
            neurons.add(discs(c, r, n), (0, 0, 0, 255))
        self._discs = self._mesh(neurons, 2)
        self._disc_colours = np.zeros((neurons.n_vertices, 4), np.uint8)
        self._disc_colours[:self._fill_from] = (16, 18, 22, 255)
        self._disc_repeats = np.concatenate([np.full(len(c), 3 * n) for c, n in
                                             zip(centres, segments, strict=True)])
        self._build_gauges(centres[-1], x + width - pad - gauge_w, gauge_w, s, font, line)

    def _build_gauges(self, outputs, gx, gw, s, font, line) -> None:
        """Beside each output neuron its value above a bar: steer's from the centre
        (towards L for positive, left), throttle's from the left end."""
        (_, steer_y), (_, throttle_y) = outputs[0], outputs[-1]
        bar, side = 7 * s, 11 * s
        self._gauge_box = (gx + side, gw - 2 * side)
        gx, gw = self._gauge_box
        ys = {}
        for name, cy in (("steer", steer_y), ("throttle", throttle_y)):
            self._label(name, gx, cy + 1 * s, font, anchor_y="bottom")
            ys[name] = cy - bar - 1 * s
            self._rect(gx, ys[name], gw, bar, (45, 50, 56, 255))
        self._rect(gx + gw / 2 - s / 2, ys["steer"] - 2 * s, s, bar + 4 * s, DIM)
        self._steer = self._rect(gx + gw / 2, ys["steer"], 0, bar, (225, 228, 232, 255))
        self._throttle = self._rect(gx, ys["throttle"], 0, bar, (*POSITIVE.tolist(), 255))
        for text, at in (("L", gx - side / 2), ("R", gx + gw + side / 2)):
            self._label(f"steer_{text}", at, ys["steer"] + bar / 2, font * 0.85, DIM, text,
                        anchor_x="center", anchor_y="center")

    def _build_q(self, x, y, w, h, s, font, line) -> None:
        self._q_box = (x + 44 * s, y + 2 * s, w - 44 * s, h - line - 2 * s)
        bx, by, bw, bh = self._q_box
        frame = Mesh()
        corners = np.array([[bx, by], [bx + bw, by], [bx + bw, by + bh], [bx, by + bh]])
        frame.add(segments_as_lines(corners, np.roll(corners, -1, axis=0), max(1.0, s)),
                  (90, 96, 104, 255))
        self._mesh(frame, 3)
        self._label("q_title", x, y + h, font, DIM, "critics' Q of the action, last 4 s",
                    anchor_y="top")
        self._label("q1", x + w - 80 * s, y + h, font, Q_COLOURS[0], anchor_x="right",
                    anchor_y="top")
        self._label("q2", x + w, y + h, font, Q_COLOURS[1], anchor_x="right", anchor_y="top")
        self._label("q_high", bx - 4 * s, by + bh, font * 0.9, DIM, anchor_x="right",
                    anchor_y="top")
        self._label("q_low", bx - 4 * s, by, font * 0.9, DIM, anchor_x="right",
                    anchor_y="bottom")
        self._q_thickness = 1.5 * s
        series = Mesh()
        for colour in Q_COLOURS:
            series.add(np.zeros((2 * (CHART_POINTS - 1), 3, 2)), colour)
        self._q_lines = self._mesh(series, 5)

    # ------------------------------------------------------------------ each frame

    def update(self, view: NetworkView | None, x: float, y: float, width: float,
               height: float, scale: float = 1.0, title: str = "",
               q_history: Sequence[tuple[float, float | None]] = (),
               lineage: dict | None = None) -> None:
        """Show ``view`` (None: a driver without a network) in the box of ``width`` x
        ``height`` px whose bottom-left corner is (x, y); ``title`` heads it; ``q_history``
        the (Q1, Q2 or None) of the last frames, newest last (a chart when not empty);
        ``lineage``: inspect.lineage's dict (EA). Builds shapes only when the network's
        shape, the box, the scale or which parts show changed."""
        sizes = view.sizes if view is not None else None
        drawn = tuple(min(n, MAX_NEURONS) for n in sizes) if sizes else None
        has_q, has_lineage = len(q_history) > 0 and sizes is not None, lineage is not None
        key = (sizes, x, y, width, height, scale, has_q, has_lineage)
        built = key != self._key
        if built:
            self._clear()
            self._key = key
            self._build(sizes, drawn, x, y, width, height, scale, has_q, has_lineage)
        told = lineage_text(lineage) if has_lineage else None
        seen = (title, told, None if view is None else (
            np.concatenate([np.ravel(a) for a in view.activations]).tobytes(), view.outputs,
            view.output_activation), (len(q_history), q_history[-1]) if has_q else None)
        if built or seen != self._seen:
            self._seen = seen
            self._show(view, sizes, title, told, q_history, has_q)
        if built:
            self.catch_up()
        else:
            for name in list(self._stale)[:TEXT_PER_FRAME]:
                self._relabel(name)

    def _show(self, view, sizes, title, told, q_history, has_q) -> None:
        """Write what ``view`` shows into the shapes and the labels' texts."""
        self._text("title", title)
        if view is None:
            self._text("message", "this driver has no network to show")
        else:
            self._text("shape", "network " + "-".join(map(str, sizes)))
            if told is not None:
                self._text("lineage", told)
            self._neurons(view)
            self._connections(view)
            for k, value in enumerate(view.activations[0][:len(INPUTS)]):
                self._text(f"input{k}", f"{INPUTS[k]} {float(value):.2f}")
            self._gauges(*view.outputs, actor=view.output_activation == "tanh")
            if has_q:
                self._chart(q_history)

    def _text(self, name: str, text: str) -> None:
        """Ask label ``name`` to show ``text`` (laid out again within a few frames)."""
        if self.texts.get(name) != text and name in self.labels:
            self.texts[name] = text
            self._stale[name] = None

    def _relabel(self, name: str) -> None:
        del self._stale[name]
        set_text(self.labels[name], self.texts[name])  # new digits: in place

    def catch_up(self) -> None:
        """Lay out every label whose text changed now (what a screenshot wants)."""
        for name in list(self._stale):
            self._relabel(name)

    def _neurons(self, view: NetworkView) -> None:
        values = colour_values(view)
        self.shown = [shown_neurons(a) for a in view.activations]
        self.neuron_colours = diverging(np.concatenate(
            [v[i] for v, i in zip(values, self.shown, strict=True)]))
        self._disc_colours[self._fill_from:] = np.repeat(self.neuron_colours,
                                                         self._disc_repeats, axis=0)
        _write(self._discs, "colors", self._disc_colours)

    def _connections(self, view: NetworkView) -> None:
        """Each pair of layers' connections between shown neurons, the MAX_LINES of largest
        |w| where there are more: coloured by sign, as wide (and opaque) as |w| is to the
        layer's largest."""
        index, weights, sizes, starts, ends = [], [], [], [], []
        for layer, (w, a, b) in enumerate(zip(view.weights, self.shown[:-1], self.shown[1:],
                                              strict=True)):
            w = np.asarray(w, dtype=np.float64)
            sub = w[np.ix_(a, b)].ravel()
            pick = np.arange(len(sub))
            if len(sub) > MAX_LINES:
                pick = np.sort(np.argsort(-np.abs(sub), kind="stable")[:MAX_LINES])
            src, dst = np.divmod(pick, len(b))
            index.append(np.stack([np.full(len(pick), layer), a[src], b[dst]], axis=1))
            weights.append(sub[pick])
            sizes.append(np.abs(sub[pick]) / max(float(np.abs(w).max()), 1e-12))
            starts.append(self.centres[layer][src])
            ends.append(self.centres[layer + 1][dst])
        index, weights, size = map(np.concatenate, (index, weights, sizes))
        drawn = np.concatenate([index.ravel(), weights, size])
        if self._drawn is not None and np.array_equal(drawn, self._drawn):
            return  # the same car, the same shown neurons: nothing to redraw
        self._drawn, self.line_index, self.line_weights = drawn, index, weights
        self.line_widths = (0.5 + 2.5 * size) * self._key[5]
        rgb = np.where((weights < 0)[:, None], NEGATIVE, POSITIVE)
        alpha = (40 + 200 * size * size)[:, None]  # the small weights faint
        self.line_colours = np.concatenate([rgb, alpha], axis=1).astype(np.uint8)
        tris = segments_as_lines(np.concatenate(starts), np.concatenate(ends),
                                 self.line_widths[:, None])
        _write(self._lines, "position", tris.astype(np.float32))
        _write(self._lines, "colors", np.repeat(self.line_colours, 6, axis=0))

    def _gauges(self, steer: float, throttle: float, actor: bool = False) -> None:
        """``actor``: TD3's, whose output is not the car's action (the HUD's, with noise)."""
        gx, gw = self._gauge_box
        steer, throttle = float(np.clip(steer, -1, 1)), float(np.clip(throttle, 0, 1))
        self.gauges = {"steer": steer, "throttle": throttle}
        half = abs(steer) * gw / 2  # left (positive) fills from the centre leftwards
        self._steer.x, self._steer.width = gx + gw / 2 - (half if steer > 0 else 0), half
        self._throttle.width = throttle * gw
        self._text("steer", ("actor output: " if actor else "") + f"steer {steer:+.2f}")
        self._text("throttle", f"throttle {throttle:.2f}")

    def _chart(self, q_history: Sequence[tuple[float, float | None]]) -> None:
        recent = list(q_history)[-Q_POINTS:]
        q = np.array([[q1, math.nan if q2 is None else q2] for q1, q2 in recent], float)
        finite = q[np.isfinite(q)]
        low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        if high - low < 1e-6:
            low, high = low - 0.5, high + 0.5
        bx, by, bw, bh = self._q_box
        ages = np.arange(len(q)) + Q_POINTS - len(q)  # Q_POINTS - 1: the newest
        keep = np.unique(np.linspace(len(q) - 1, 0, CHART_POINTS).round().astype(int))
        q, xs = q[keep], bx + bw * ages[keep] / (Q_POINTS - 1)
        tris = np.zeros((2, 2 * (CHART_POINTS - 1), 3, 2))
        self.q_series = []
        for k in range(2):
            ok = np.isfinite(q[:, k])
            pts = np.stack([xs, by + bh * (q[:, k] - low) / (high - low)], axis=1)[ok]
            self.q_series.append(pts)
            if len(pts) >= 2:
                segs = segments_as_lines(pts[:-1], pts[1:], self._q_thickness)
                tris[k, :len(segs)] = segs
                tris[k, len(segs):] = pts[-1]  # the unused segments: collapsed, invisible
        _write(self._q_lines, "position", tris.astype(np.float32))
        q1, q2 = recent[-1]
        self._text("q1", f"Q1 {q1:.2f}")
        self._text("q2", "" if q2 is None else f"Q2 {q2:.2f}")
        decimals = min(3, max(0, 1 - math.floor(math.log10(high - low))))
        self._text("q_high", f"{high:.{decimals}f}")
        self._text("q_low", f"{low:.{decimals}f}")

    def draw(self) -> None:
        """Draw the panel (as last updated)."""
        self.batch.draw()

    def delete(self) -> None:
        """Free every shape and label (draws nothing afterwards until the next update)."""
        self._clear()
        self._key = None
