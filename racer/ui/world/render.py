"""The views of the race: the track, the cars and the debug overlay, in world coordinates.

Everything here is drawn in world px (x right, y up, angles in degrees counter-clockwise
from +x); the camera sets ``window.view`` to map the world onto the screen, so nothing in
this module transforms anything itself. This module says what the world looks like (its
colours, sizes and shapes); :mod:`racer.ui.world.mesh` holds the shader, vertex lists and numpy
triangle builders it draws with. Each view owns one ``pyglet.graphics.Batch``:

- :class:`TrackDrawing`: the static track (grass, asphalt, white edge lines, red and white
  kerbs on the bends, the chequered start line), one vertex list built once per track and
  drawn in one call;
- :class:`CarsView`: N tinted car sprites, the selected car's highlight ring and optional
  labels, moved from the world's arrays each frame without making new shapes; crashed cars
  faded, and in a race a car that finished in full colour inside a chequered ring, a
  crashed one under a red cross too;
- :class:`DebugView`: the walls as thin lines, every checkpoint as a dot, the selected
  car's next checkpoint, its 5 rays to where they hit with their readings, its crash disc.

Text (:class:`WorldText`) stands at a world point but keeps its size in window px at any
zoom; ``zoom`` (window px per world px) says how much world it covers (:func:`declutter`).

Draw them in that order: track, cars, debug.
"""

from __future__ import annotations

import math
from importlib.resources import files
from typing import TYPE_CHECKING

import numpy as np
import pyglet

from racer.car.params import CAR_RADIUS, CHECKPOINT_RADIUS, RAY_ENDS
from racer.ui.panels.layout import readable
from racer.ui.world.mesh import (
    Colour,
    DynamicMesh,
    Mesh,
    MeshGroup,
    centre_curvature,
    closed_strip,
    discs,
    flat_shader,
    kerb_blocks,
    quads,
    rgba,
    ring,
    segments_as_lines,
    unit,
)
from racer.ui.world.worldtext import (  # noqa: F401
    PT,
    TextClock,
    WorldText,
    declutter,
    screen_text_shader,
)

if TYPE_CHECKING:
    from racer.track import Track
    from racer.world import World

ASSETS = files("racer") / "assets"
"""The sprites and icon made by ``racer/assets/make_assets.py``, package data found through
importlib.resources."""


def load_image(name: str) -> pyglet.image.AbstractImage:
    """The picture ``name`` of ASSETS (``car.png``, ``icon.png``)."""
    with (ASSETS / name).open("rb") as file:  # closed here: pyglet leaves a file it opened open
        return pyglet.image.load(name, file=file)

GRASS: Colour = (86, 164, 78)
GRASS_STRIPE: Colour = (80, 154, 72)
"""Every other band of mown grass."""
ASPHALT: Colour = (92, 96, 106)
EDGE: Colour = (246, 246, 246)
KERB_RED: Colour = (214, 52, 52)
KERB_WHITE: Colour = (250, 250, 250)
START: Colour = (250, 250, 250)
START_DARK: Colour = (30, 30, 34)
"""The dark squares of the chequered start line (START is the light ones)."""
CHECKPOINT: Colour = (255, 214, 64, 210)
NEXT_CHECKPOINT: Colour = (64, 220, 255, 255)
RAY: Colour = (255, 236, 90, 230)
HIT: Colour = (255, 64, 64, 255)
DEBUG_WALL: Colour = (20, 24, 32, 255)
HIGHLIGHT: Colour = (255, 220, 40, 255)
"""The ring round the selected car."""
FLAG_DARK: Colour = (24, 24, 28, 255)
FLAG_LIGHT: Colour = (250, 250, 250, 255)
"""The squares of the chequered ring round a car that finished (a finish flag's)."""
CROSS: Colour = (235, 40, 40, 255)
CROSS_EDGE: Colour = (20, 20, 24, 235)
"""The cross over a crashed car, and its dark edge (it reads on a red car and on kerbs)."""

CAR_COLOURS: tuple[Colour, ...] = (
    (230, 57, 70),    # red
    (40, 120, 230),   # blue
    (255, 190, 30),   # yellow
    (40, 180, 90),    # green
    (255, 120, 30),   # orange
    (150, 80, 220),   # purple
    (30, 200, 210),   # cyan
    (240, 90, 180),   # pink
    (250, 250, 250),  # white
    (60, 60, 70),     # black
)
"""Tints of the (white) car sprite, car i takes ``CAR_COLOURS[i % 10]``."""

CRASHED_OPACITY = 70
"""Opacity (of 255) of a crashed car (a finished one, parked, keeps its full colour)."""
FLAG_RADII = (38.0, 47.0, 56.0)
"""The chequered ring's two rows of squares, from and to these radii, world px: clear of
the car's sprite (its corners are 37 px from its centre)."""
FLAG_SQUARES = 26
"""Squares a row of the chequered ring (about 11 px long on its middle circle)."""
CROSS_ARM = 27.0
"""Half the length of each bar of a crashed car's cross, along the diagonals, world px."""
CROSS_WIDTH, CROSS_EDGE_WIDTH = 7.0, 13.0
"""Widths of the cross's bars and of the dark bars under them, world px."""
EDGE_WIDTH = 6.0
"""Width of the white line along each wall, on the road side, px."""
KERB_WIDTH = 18.0
"""Width of a kerb, outside the wall, px."""
KERB_BLOCK = 32.0
"""Length of one red or white kerb block along the wall, px (about)."""
KERB_MIN_CURVATURE = 1.0 / 800.0
"""A cross-section whose centre line bends tighter than a 800 px radius gets kerbs, 1/px."""
START_SQUARE = 24.0
"""Side of a square of the chequered start line, px (about: a whole number fit the road)."""
GRASS_MARGIN = 4000.0
"""Grass reaches this far (plus the track's own size) beyond the track's bounds, px."""
GRASS_BAND = 256.0
"""Width of a band of mown grass, px."""


# ---------------------------------------------------------------------------- track mesh


def _grass(track: Track) -> Mesh:
    """The lawn, well beyond the track's bounds: bands of two greens side by side (each
    pixel filled once, which keeps a software renderer fast)."""
    x0, y0, x1, y1 = track.bounds
    pad = GRASS_MARGIN + max(x1 - x0, y1 - y0)
    y0, y1 = y0 - pad, y1 + pad
    first = math.floor((x0 - pad) / GRASS_BAND)
    index = np.arange(first, math.ceil((x1 + pad) / GRASS_BAND))
    left = (index * GRASS_BAND)[:, None]
    right = left + GRASS_BAND
    bottom, top = np.full_like(left, y0), np.full_like(left, y1)
    tris = quads(np.hstack([left, bottom]), np.hstack([left, top]),
                 np.hstack([right, bottom]), np.hstack([right, top]))
    stripe = np.repeat(index % 2 == 1, 2)[:, None]
    mesh = Mesh()
    mesh.add(tris, np.where(stripe, rgba(GRASS_STRIPE), rgba(GRASS)))
    return mesh


def track_mesh(track: Track) -> Mesh:
    """Every static triangle of ``track``, back to front: grass, kerbs, asphalt, edge
    lines, start line."""
    left = np.asarray(track.left, dtype=float)
    right = np.asarray(track.right, dtype=float)
    across = unit(right - left)  # from the left wall towards the right one
    mesh = _grass(track)

    # Kerbs, outside both walls, along the bends (segments touching a tight point).
    tight = np.abs(centre_curvature(track.centerline)) > KERB_MIN_CURVATURE
    curved = tight | np.roll(tight, -1)
    for wall, outward in ((left, -across), (right, across)):
        tris, red = kerb_blocks(wall, outward, curved, width=KERB_WIDTH, block=KERB_BLOCK)
        colours = np.where(red[:, None], rgba(KERB_RED), rgba(KERB_WHITE))
        mesh.add(tris, colours)

    mesh.add(closed_strip(left, right), ASPHALT)
    mesh.add(closed_strip(left, left + EDGE_WIDTH * across), EDGE)
    mesh.add(closed_strip(right, right - EDGE_WIDTH * across), EDGE)
    mesh.add(*_start_line(track))
    return mesh


def flag_ring() -> tuple[np.ndarray, np.ndarray]:
    """The chequered ring round a finished car, about (0, 0): two rows of FLAG_SQUARES
    squares between FLAG_RADII, dark and light in turn, each row's offset by one; the
    triangles (T, 3, 2) and their colours (T, 4)."""
    a = np.linspace(0.0, 2.0 * math.pi, FLAG_SQUARES, endpoint=False)
    u = np.stack([np.cos(a), np.sin(a)], axis=1)
    tris, dark = [], []
    for row, (inner, outer) in enumerate(zip(FLAG_RADII[:-1], FLAG_RADII[1:], strict=True)):
        tris.append(closed_strip(u * outer, u * inner))
        dark.append(np.repeat((np.arange(FLAG_SQUARES) + row) % 2 == 0, 2))
    dark = np.concatenate(dark)[:, None]
    return np.concatenate(tris), np.where(dark, rgba(FLAG_DARK), rgba(FLAG_LIGHT))


def crash_cross() -> tuple[np.ndarray, np.ndarray]:
    """The cross over a crashed car, about (0, 0): two red bars along the diagonals over
    two wider dark ones; the triangles (T, 3, 2) and their colours (T, 4)."""
    d = CROSS_ARM / math.sqrt(2.0)
    starts, ends = np.array([[-d, -d], [-d, d]]), np.array([[d, d], [d, -d]])
    edge = segments_as_lines(starts, ends, CROSS_EDGE_WIDTH)
    bars = segments_as_lines(starts, ends, CROSS_WIDTH)
    colours = np.vstack([np.tile(rgba(CROSS_EDGE), (len(edge), 1)),
                         np.tile(rgba(CROSS), (len(bars), 1))])
    return np.concatenate([edge, bars]), colours


def _start_line(track: Track) -> tuple[np.ndarray, np.ndarray]:
    """The chequered band across gate 0: two rows of squares, centred on the gate."""
    g_left, g_right = np.asarray(track.gates[0], dtype=float)
    width = float(np.hypot(*(g_right - g_left)))
    across = (g_right - g_left) / width
    forward = np.array([-across[1], across[0]])
    cols = max(2, round(width / START_SQUARE))
    side = width / cols
    c, r = np.meshgrid(np.arange(cols), np.arange(2))
    c, r = c.reshape(-1, 1), r.reshape(-1, 1)
    corner = g_left + c * side * across + (r - 1) * side * forward
    a0, a1 = corner, corner + side * across
    b0, b1 = corner + side * forward, corner + side * (across + forward)
    dark = ((c + r) % 2 == 1).reshape(-1)
    colours = np.where(np.repeat(dark, 2)[:, None], rgba(START_DARK), rgba(START))
    return quads(a0, b0, a1, b1), colours


# --------------------------------------------------------------------------------- views


class TrackDrawing:
    """Static geometry of one track, built once per track (never per frame) into its own
    Batch: grass well beyond ``track.bounds``, asphalt, white edge lines, red and white
    kerbs on the bends, the chequered start line across gate 0. One draw call."""

    def __init__(self, track: Track) -> None:
        self.batch = pyglet.graphics.Batch()
        self._group = MeshGroup(flat_shader(), blend=False)
        self._list = track_mesh(track).vertex_list(self.batch, self._group)

    def draw(self) -> None:
        """Draw the track."""
        self.batch.draw()

    def delete(self) -> None:
        """Free the vertex list (the view draws nothing afterwards)."""
        if self._list is not None:
            self._list.delete()
            self._list = None


class CarsView:
    """N car sprites, updated from the world's arrays each frame (no per-frame allocation
    of shapes): car i tinted ``CAR_COLOURS[i % len(CAR_COLOURS)]``, crashed cars faded to
    ``CRASHED_OPACITY``; in a race (``update``'s ``finished`` given) a crashed car under a
    red cross too and a car that finished in full colour inside a chequered ring; the
    selected car ringed and drawn over the others, optional labels above them, decluttered;
    each car's number on it where it does not overlap another's."""

    RING_RADIUS = 44.0
    LABEL_OFFSET = 52.0
    """Height of a label's baseline above its car's centre, world px (clear of the ring)."""
    LABEL_FONT = 12.0
    """Size of a label, points on screen at scale 1, whatever the zoom."""
    NUMBER_FONT = 8.0
    """Size of the number on each car (``numbers``), points at scale 1: the car's mark is
    its colour and this number, as the leaderboard shows it."""

    SELECTED_FINISHED = (FLAG_RADII[-1] + 6.0) / RING_RADIUS
    """The highlight ring of a selected car that finished, this much larger: round its
    chequered ring."""

    def __init__(self, n_cars: int) -> None:
        self.n_cars = n_cars
        self.batch = pyglet.graphics.Batch()
        ring_group = MeshGroup(flat_shader(), order=0)
        car_group = pyglet.graphics.Group(order=1)
        self._groups = car_group, pyglet.graphics.Group(order=2)  # the selected car: on top
        self._on_top: int | None = None
        self.marked = np.zeros(n_cars, dtype=np.int8)
        """Each car's mark as last drawn: 0 none, FINISHED or CRASHED (in a race)."""
        self._mark_at = np.full((n_cars, 2), np.nan)
        shapes = [flag_ring(), crash_cross()]  # above the cars, under their numbers
        mesh = Mesh()
        for tris, colours in shapes:
            for _ in range(n_cars):
                mesh.add(tris, colours)
        self._mark_shapes = [tris.astype(np.float64) for tris, _ in shapes]
        self._marks = DynamicMesh(mesh, self.batch, MeshGroup(flat_shader(), order=3))
        self._place_marks(np.zeros(n_cars, dtype=np.int8), self._mark_at)
        image = load_image("car.png")
        image.anchor_x, image.anchor_y = image.width // 2, image.height // 2
        self.sprites = [pyglet.sprite.Sprite(image, batch=self.batch, group=car_group)
                        for _ in range(n_cars)]
        self._tints = [rgba(CAR_COLOURS[i % len(CAR_COLOURS)]) for i in range(n_cars)]
        for sprite, tint in zip(self.sprites, self._tints, strict=True):
            sprite.color = tint
        halo = Mesh()
        halo.add(discs(np.zeros((1, 2)), self.RING_RADIUS, 32), (*HIGHLIGHT[:3], 60))
        halo.add(ring(self.RING_RADIUS, 5.0, 32), HIGHLIGHT)
        self._ring_shape = halo.positions().reshape(-1, 2)
        self._ring = DynamicMesh(halo, self.batch, ring_group)
        self._ring.set(self._ring_shape + 1e9)  # out of sight until a car is selected
        self.labels: dict[int, WorldText] = {}  # car -> its label, made once, on first use
        self.numbers: list[WorldText] = []
        """Car i's number, i + 1, on its roof (made on the first update with numbers)."""
        self._number_shown = np.zeros(n_cars, dtype=bool)
        self._number_clock, self._number_for = TextClock(), None
        self._scale = 1.0
        self._state = np.full((4, n_cars), np.nan)  # x, y, angle, alive as last drawn

    FINISHED, CRASHED = 1, 2

    def _place_marks(self, marked: np.ndarray, at: np.ndarray) -> None:
        """The chequered rings of the FINISHED cars and the crosses of the CRASHED at ``at``
        (N, 2), the others' out of sight; written only when a mark changed or moved."""
        self.marked, self._mark_at = marked, at
        frames = []
        for kind, shape in zip((self.FINISHED, self.CRASHED), self._mark_shapes, strict=True):
            where = np.where((marked == kind)[:, None], at, 1e9)  # (N, 2)
            frames.append(shape[None] + where[:, None, None, :])
        self._marks.set(np.concatenate([f.reshape(-1, 2) for f in frames]))

    def update(self, x: np.ndarray, y: np.ndarray, angle: np.ndarray, alive: np.ndarray,
               selected: int | None = None, labels: dict[int, str] | list[str] | None = None,
               *, zoom: float = 1.0, scale: float = 1.0, numbers: bool = False,
               avoid: np.ndarray | None = None, finished: np.ndarray | None = None) -> None:
        """Move the sprites to the cars: ``x, y`` px, ``angle`` degrees CCW, ``alive`` bool,
        each ``(N,)``; ``finished`` (N,) bool, in a race: the cars that finished (parked,
        not alive, yet not crashed: full colour in a chequered ring; the other cars not
        alive crashed: faded under a cross; without it, only faded); ring car ``selected``
        and draw it over the others. ``labels``: car -> text, highest priority first (a
        list: car i -> ``labels[i]``), each shown unless its box at ``zoom`` (window px per
        world px) overlaps one before it. ``numbers``: each car's number on it where it does
        not overlap one before it: the selected car's, then the live and finished cars',
        then the crashed, each the last drawn (on top) first, so that on a pile the number
        shown is the seen car's. Text is ``scale`` times its size at 1280 x 720 (never under
        layout.MIN_PT); ``avoid``: boxes (B, 4) of centre x, y, width, height, world px, that
        labels and numbers keep clear of (the debug view's readings). Only sprites whose
        state changed move."""
        new = np.stack([np.asarray(x, float), np.asarray(y, float),
                        np.asarray(angle, float), np.asarray(alive, float)])
        if new.shape != (4, self.n_cars):
            raise ValueError(f"expected arrays of {self.n_cars} cars, got shape {new.shape[1:]}")
        done = (np.zeros(self.n_cars, dtype=bool) if finished is None
                else np.asarray(finished, dtype=bool) & (new[3] == 0))
        crashed = (new[3] == 0) & ~done
        marked = (np.where(done, self.FINISHED, np.where(crashed, self.CRASHED, 0))
                  if finished is not None else np.zeros(self.n_cars, dtype=np.int8))
        changed = np.flatnonzero((new != self._state).any(axis=0) | (marked != self.marked))
        for i in changed.tolist():
            sprite = self.sprites[i]
            xi, yi, ai, _ = new[:, i].tolist()
            sprite.position = (xi, yi, 0.0)
            sprite.rotation = -ai  # pyglet rotates sprites clockwise
            r, g, b, _ = self._tints[i]
            colour = (r, g, b, CRASHED_OPACITY if crashed[i] else 255)
            if sprite.color != colour:
                sprite.color = colour
        self._state = new
        top = selected if selected is not None and 0 <= selected < self.n_cars else None
        if top != self._on_top:  # a car drawn over the others is one group up
            for car, group in ((self._on_top, self._groups[0]), (top, self._groups[1])):
                if car is not None:
                    self.sprites[car].group = group
            self._on_top = top
        at = new[:2].T
        moved = (marked > 0) & (at != self._mark_at).any(axis=1)
        if (marked != self.marked).any() or moved.any():  # a mark came, went or moved
            self._place_marks(marked.astype(np.int8), at.copy())
        if selected is not None and 0 <= selected < self.n_cars:
            grow = self.SELECTED_FINISHED if marked[selected] == self.FINISHED else 1.0
            self._ring.set(self._ring_shape * grow + new[:2, selected])
        else:
            self._ring.set(self._ring_shape + 1e9)
        if isinstance(labels, list | tuple):
            labels = dict(enumerate(labels))
        if scale != self._scale:  # a new window size: every text at its new size
            self._scale = scale
            for text in self.labels.values():
                text.font_size = readable(self.LABEL_FONT * scale)
            for text in self.numbers:
                text.font_size = readable(self.NUMBER_FONT * scale)
        avoid = np.zeros((0, 4)) if avoid is None else np.asarray(avoid, dtype=float)
        ranks = self._update_labels(new, labels or {}, zoom, avoid)
        if numbers:  # clear of the readings and of the rank labels shown
            self._update_numbers(new, changed, selected, zoom, np.vstack([avoid, ranks]),
                                 crashed)
        elif self.numbers:
            self._set_numbers_shown(np.zeros(self.n_cars, dtype=bool))

    def _update_numbers(self, state: np.ndarray, changed: np.ndarray, selected: int | None,
                        zoom: float, avoid: np.ndarray, crashed: np.ndarray) -> None:
        if not self.numbers:
            font = readable(self.NUMBER_FONT * self._scale)
            self.numbers = [WorldText(self.batch, 4, font_size=font, weight="bold",
                                      anchor_x="center", anchor_y="center")
                            for _ in range(self.n_cars)]
            for i, text in enumerate(self.numbers):
                text.set(str(i + 1), float(state[0, i]), float(state[1, i]), zoom)
            changed = np.arange(self.n_cars)
            self._number_shown = np.ones(self.n_cars, dtype=bool)
        for i in changed.tolist():
            self.numbers[i].move(float(state[0, i]), float(state[1, i]), zoom)
        if not self._number_clock.due(selected != self._number_for):
            return  # which numbers show: 10 times a second
        self._number_for = selected
        # the selected car first (drawn over the others), then the live and finished cars,
        # then the crashed, each the last drawn first: on a pile, the number of the car seen
        order = np.lexsort((-np.arange(self.n_cars), crashed))
        if selected is not None and 0 <= selected < self.n_cars:
            order = np.concatenate([[selected], order[order != selected]])
        px = readable(self.NUMBER_FONT * self._scale) * PT
        # a digit's width of room between two numbers side by side ("25 40", not "2540")
        widths = (np.array([len(str(i + 1)) for i in order]) + 1) * 0.62 * px / zoom
        shown = np.zeros(self.n_cars, dtype=bool)
        shown[order] = declutter_around(avoid, state[0, order], state[1, order], widths,
                                        np.full(self.n_cars, (0.75 * px + 3) / zoom))
        self._set_numbers_shown(shown)

    def _set_numbers_shown(self, shown: np.ndarray) -> None:
        for i in np.flatnonzero(shown != self._number_shown).tolist():
            self.numbers[i].show(bool(shown[i]))
        self._number_shown = shown

    def _update_labels(self, state: np.ndarray, labels: dict[int, str], zoom: float,
                       avoid: np.ndarray) -> np.ndarray:
        """Place and show the labels; returns the boxes of those shown (L, 4)."""
        cars = [i for i, text in labels.items() if 0 <= i < self.n_cars and text]
        px = readable(self.LABEL_FONT * self._scale) * PT
        # Box of a label, world px: bold digits are about 0.62 em wide, 0.75 em tall.
        widths = (np.array([len(labels[i]) for i in cars]) * 0.62 * px + 6) / zoom
        height = (0.75 * px + 4) / zoom
        x, y = state[0, cars], state[1, cars] + self.LABEL_OFFSET + height / 2
        shown = dict(zip(cars, declutter_around(avoid, x, y, widths,
                                                np.full(len(cars), height)).tolist(),
                         strict=True))
        for i in cars:
            if i not in self.labels:
                self.labels[i] = WorldText(self.batch, 2,
                                           font_size=readable(self.LABEL_FONT * self._scale),
                                           weight="bold", anchor_x="center")
        for i, text in self.labels.items():
            text.set(labels.get(i, ""), float(state[0, i]),
                     float(state[1, i]) + self.LABEL_OFFSET, zoom, visible=shown.get(i, False))
        keep = np.array([shown[i] for i in cars], dtype=bool)
        boxes = np.column_stack([x, y, widths, np.full(len(cars), height)]).reshape(-1, 4)
        return boxes[keep] if len(cars) else np.zeros((0, 4))

    def draw(self) -> None:
        """Draw the ring, the cars and the labels."""
        self.batch.draw()

    def delete(self) -> None:
        """Free the sprites, labels, ring and marks."""
        for item in [*self.sprites, *self.labels.values(), *self.numbers]:
            item.delete()
        self.sprites, self.labels, self.numbers = [], {}, []
        for mesh in (self._ring, self._marks):
            if mesh is not None:
                mesh.delete()
        self._ring = self._marks = None


def declutter_around(avoid: np.ndarray, x, y, widths, heights) -> np.ndarray:
    """:func:`declutter` of the boxes (x, y, widths, heights) with the boxes ``avoid``
    (B, 4: centre x, y, width, height) shown before them all: which of them show, (L,)."""
    a = np.asarray(avoid, dtype=float).reshape(-1, 4)
    shown = declutter(np.concatenate([a[:, 0], x]), np.concatenate([a[:, 1], y]),
                      np.concatenate([a[:, 2], widths]), np.concatenate([a[:, 3], heights]),
                      first=len(a))
    return shown[len(a):]


def spread_out(centre: np.ndarray, out: np.ndarray, distance: np.ndarray, texts: list[str],
               em: float) -> np.ndarray:
    """The distances from ``centre`` along the unit directions ``out`` (L, 2) at which the
    texts stand so that no two of their boxes (about 0.62 ``em`` a character by 0.8 ``em``,
    world px, anchored on the side towards the car) overlap: each, in order, moves outwards
    until it clears those before it (near a wall the rays are short and their readings
    would pile up at the car). Returns the distances (L,) and the boxes (L, 4: centre x,
    y, width, height)."""
    d = np.array(distance, dtype=float)
    w = np.array([len(t) for t in texts]) * 0.62 * em + 0.3 * em
    h = 0.8 * em + 0.2 * em
    side = np.digitize(out, [-0.4, 0.4]) - 1.0  # -1, 0, 1: the anchor's side, as drawn
    boxes = []
    for i in range(len(d)):
        for _ in range(40):
            cx, cy = centre + out[i] * d[i] + side[i] * np.array([w[i], h]) / 2
            if not any(abs(cx - bx) < (w[i] + bw) / 2 and abs(cy - by) < h
                       for bx, by, bw in boxes):
                break
            d[i] += 0.25 * h
        boxes.append((cx, cy, w[i]))
    return d, np.array([(bx, by, bw, h) for bx, by, bw in boxes])


class DebugView:
    """The debug overlay: walls as thin lines, all checkpoints as small dots with the next
    one of the selected car bigger (with the 120 px circle in which it counts), the selected
    car's crash disc and its 5 rays from its centre to their hit points (ray end * reading)
    with a dot at each hit and its reading beyond it (``tip_labels``), the speed input below
    the car (``speed_label``). The rays of other cars are not drawn."""

    WALL_THICKNESS = 3.0
    RAY_THICKNESS = 3.0
    DOT_RADIUS = 8.0
    NEXT_RADIUS = 18.0
    HIT_RADIUS = 8.0
    FONT = 9.0
    """The readings' size, points at scale 1."""
    READINGS_PER_TURN = 3
    """Readings written anew each time their clock is due (the rest the next time)."""
    CLEAR = 56.0
    """The least distance of a reading from its car, window px at scale 1."""

    def __init__(self, track: Track) -> None:
        self.batch = pyglet.graphics.Batch()
        program = flat_shader()
        self.checkpoints = np.asarray(track.checkpoints, dtype=float)
        walls = np.asarray(track.walls, dtype=float)
        static = Mesh()
        static.add(segments_as_lines(walls[:, 0], walls[:, 1], self.WALL_THICKNESS), DEBUG_WALL)
        static.add(discs(self.checkpoints, self.DOT_RADIUS, 12), CHECKPOINT)
        self._static = static.vertex_list(self.batch, MeshGroup(program, order=0))

        # The moving part: fixed triangles (colours set here), positions rewritten per frame.
        n_rays = len(RAY_ENDS)
        self._pieces: dict[str, slice] = {}
        moving = Mesh()
        parts = (
            ("reach", ring(CHECKPOINT_RADIUS, 3.0, 48), (*NEXT_CHECKPOINT[:3], 140)),
            ("next", discs(np.zeros((1, 2)), self.NEXT_RADIUS, 20), NEXT_CHECKPOINT),
            ("body", ring(CAR_RADIUS, 2.5, 32), (255, 255, 255, 200)),
            ("rays", np.zeros((2 * n_rays, 3, 2)), RAY),
            ("hits", discs(np.zeros((n_rays, 2)), self.HIT_RADIUS, 12), HIT),
        )
        start = 0
        for name, tris, colour in parts:
            moving.add(tris, colour)
            self._pieces[name] = slice(start, start + len(tris))
            start += len(tris)
        self._shapes = np.concatenate([p[1] for p in parts]).astype(np.float64)
        self._moving = DynamicMesh(moving, self.batch, MeshGroup(program, order=1))
        self._frame = self._shapes.copy()
        self._moving.set(self._frame + 1e9)
        texts = [WorldText(self.batch, 2, font_size=self.FONT, weight="bold")
                 for _ in range(n_rays + 1)]
        self.tip_labels, self.speed_label = texts[:-1], texts[-1]
        self._clock, self._car, self._scale, self._turn = TextClock(), -1, 1.0, 0
        self.boxes = np.zeros((0, 4))
        """The readings' boxes as last placed (centre x, y, width, height, world px)."""

    def update(self, world: World, car: int, *, zoom: float = 1.0, scale: float = 1.0) -> None:
        """Follow car ``car`` of ``world``: its rays and readings (``world.observe()[car]``),
        its next checkpoint; ``zoom`` (window px per world px) keeps the text clear of both;
        text ``scale`` times its size at 1280 x 720 (never under layout.MIN_PT)."""
        if scale != self._scale:
            self._scale = scale
            for text in (*self.tip_labels, self.speed_label):
                text.font_size = readable(self.FONT * scale)
        x, y = float(world.x[car]), float(world.y[car])
        a = math.radians(float(world.angle[car]))
        obs = world.observe()[car]
        readings = np.asarray(obs[: len(RAY_ENDS)], dtype=float)
        forward = np.array([math.cos(a), math.sin(a)])
        left = np.array([-math.sin(a), math.cos(a)])
        centre = np.array([x, y])
        hits = centre + (RAY_ENDS[:, :1] * forward + RAY_ENDS[:, 1:] * left) * readings[:, None]
        target = self.checkpoints[int(world.next_checkpoint[car])]

        p, frame, shapes = self._pieces, self._frame, self._shapes
        frame[p["reach"]] = shapes[p["reach"]] + target
        frame[p["next"]] = shapes[p["next"]] + target
        frame[p["body"]] = shapes[p["body"]] + centre
        starts = np.broadcast_to(centre, hits.shape)
        frame[p["rays"]] = segments_as_lines(starts, hits, self.RAY_THICKNESS)
        frame[p["hits"]] = discs(hits, self.HIT_RADIUS, 12)
        self._moving.set(frame)
        # Each reading beyond its dot, on the side away from the car, at least 56 window px
        # from the car (short rays fan their text out); the speed behind, where no ray is.
        out = np.vstack([unit(hits - centre), -forward])
        reach = np.append(np.hypot(*(hits - centre).T) + self.HIT_RADIUS + 3 / zoom,
                          CarsView.RING_RADIUS + 3 / zoom)
        clear = self.CLEAR * self._scale / zoom
        distance = np.maximum(reach, [clear] * len(readings) + [0])
        values = [f"{v:.2f}" for v in readings] + [f"speed {float(obs[-1]):.2f}"]
        distance, self.boxes = spread_out(centre, out, distance, values,
                                          readable(self.FONT * self._scale) * PT / zoom)
        at = centre + out * distance[:, None]
        texts = [*self.tip_labels, self.speed_label]
        fresh = car != self._car or not texts[0].label.text
        if not self._clock.due(fresh):  # 10 a second: a relayout is slow
            values = [t.label.text or v for t, v in zip(texts, values, strict=True)]
        elif not fresh:  # and then READINGS_PER_TURN of them, in turn
            turn = {(self._turn + k) % len(texts) for k in range(self.READINGS_PER_TURN)}
            self._turn = (self._turn + self.READINGS_PER_TURN) % len(texts)
            values = [v if i in turn else t.label.text
                      for i, (t, v) in enumerate(zip(texts, values, strict=True))]
        self._car = car
        side = np.digitize(out, [-0.4, 0.4])  # 0, 1, 2: the text's side towards the car
        for text, value, (lx, ly), (sx, sy) in zip([*self.tip_labels, self.speed_label], values,
                                                  at.tolist(), side.tolist(), strict=True):
            text.set(value, lx, ly, zoom, (("right", "center", "left")[sx],
                                           ("top", "center", "bottom")[sy]))

    def draw(self) -> None:
        """Draw the overlay."""
        self.batch.draw()

    def delete(self) -> None:
        """Free the vertex lists and labels (the view draws nothing afterwards)."""
        if self._static is not None:
            self._static.delete()
            self._moving.delete()
            for text in (*self.tip_labels, self.speed_label):
                text.delete()
            self._static = self._moving = None

