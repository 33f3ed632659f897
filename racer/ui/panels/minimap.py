"""The minimap: the whole track in a corner of the window, every car a dot on it, and the
camera's view as a rectangle; a click on it says where in the world to look.

Drawn in window px (the App sets ``window.view`` to the identity first, as for the HUD).
The map keeps the track's proportions: world px ``(X, Y)`` lands at window px
``(ox + (X - xmin) * s, oy + (Y - ymin) * s)``, with ``(xmin, ymin)`` from
``track.bounds`` and ``s`` the largest scale that fits the bounds in the box less a margin,
the track centred in it. The track's triangles are rebuilt only when the track, the box or
the scale change; a frame in which a car moved or the camera did rewrites the dots, the
selected car's mark and the camera's rectangle (one memory copy each; a frame without a
tick, the camera still, writes nothing), and the dots' colours change only when a car
crashes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyglet

from racer.ui.world.mesh import (
    Mesh,
    MeshGroup,
    closed_strip,
    discs,
    flat_shader,
    quads,
    rgba,
    ring,
    segments_as_lines,
    write,
)
from racer.ui.world.render import CAR_COLOURS, HIGHLIGHT

if TYPE_CHECKING:
    from racer.track import Track
    from racer.world import World

PANEL = (16, 20, 24, 200)
BORDER = (210, 214, 220, 150)
ROAD = (160, 166, 176, 255)
START = (250, 250, 250, 255)
VIEW = (255, 255, 255, 230)
"""The camera's rectangle."""
CRASHED_ALPHA = 70
"""Opacity (of 255) of a crashed car's dot."""
PAD = 6.0
"""Margin between the box's edge and the track, px at scale 1."""
DOT_RADIUS = 3.0
SELECTED_RADIUS = 4.5
RING_RADIUS, RING_WIDTH = 8.0, 2.0
"""The selected car: a bigger dot in a HIGHLIGHT ring, px at scale 1."""
LINE = 1.5
"""Width of the border and of the camera's rectangle, px at scale 1."""
DOT_SEGMENTS = 10


def view_rect(x: float, y: float, zoom: float, width: float,
              height: float) -> tuple[float, float, float, float]:
    """The world px (left, bottom, right, top) a camera at (x, y) px with ``zoom`` (window
    px per world px) shows in a window of ``width`` x ``height`` px (camera.py's view:
    window = (world - camera) * zoom + size / 2)."""
    half_w, half_h = width / 2 / zoom, height / 2 / zoom
    return x - half_w, y - half_h, x + half_w, y + half_h


def fit_track(track: Track, width: float, height: float,
              margin: float = 0.05) -> tuple[float, float, float]:
    """``(centre_x, centre_y, zoom)`` of the camera that shows the whole of ``track`` (its
    walls' bounds) in a window of ``width`` x ``height`` px, ``margin`` of the window's size
    left clear on each side. For the key that fits the whole track on screen."""
    x0, y0, x1, y1 = track.bounds
    room_w, room_h = width * (1 - 2 * margin), height * (1 - 2 * margin)
    zoom = min(room_w / max(x1 - x0, 1.0), room_h / max(y1 - y0, 1.0))
    return (x0 + x1) / 2, (y0 + y1) / 2, float(zoom)


def _same(a: tuple, b: tuple) -> bool:
    """Whether two tuples of arrays and plain values hold the same values."""
    return all(np.array_equal(u, v) if isinstance(u, np.ndarray) else u == v
               for u, v in zip(a, b, strict=True))


def _outline(x0: float, y0: float, x1: float, y1: float, width: float) -> np.ndarray:
    """``(8, 3, 2)`` triangles: the four sides of a rectangle as lines ``width`` px wide,
    those of ``segments_as_lines`` round its corners (written out: the camera's rectangle
    is drawn anew each frame: 37 us, not numpy's 200 in small steps)."""
    if not (x1 > x0 and y1 > y0):  # a side of no length: segments_as_lines' own way
        a = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
        return segments_as_lines(a, np.roll(a, -1, axis=0), width)
    h, tris = width / 2, []
    for (sx, sy), (ex, ey), (dx, dy) in (((x0, y0), (x1, y0), (h, 0.0)),
                                          ((x1, y0), (x1, y1), (0.0, h)),
                                          ((x1, y1), (x0, y1), (-h, 0.0)),
                                          ((x0, y1), (x0, y0), (0.0, -h))):
        ax, ay, bx, by, nx, ny = sx - dx, sy - dy, ex + dx, ey + dy, -dy, dx
        a0, b0 = (ax + nx, ay + ny), (ax - nx, ay - ny)
        a1, b1 = (bx + nx, by + ny), (bx - nx, by - ny)
        tris += [a0, b0, a1, a1, b0, b1]
    return np.array(tris).reshape(8, 3, 2)


class Minimap:
    """The corner map. Call :meth:`update` every frame, then :meth:`draw`."""

    def __init__(self) -> None:
        self.batch = pyglet.graphics.Batch()
        program = flat_shader()
        self._groups = [MeshGroup(program, order=k) for k in range(4)]
        self.static = self.view_box = self.dots = self.mark = None
        """Vertex lists: the panel and road (built per track and box), the camera's
        rectangle, one dot a car, the selected car's mark (their positions set per frame)."""
        self._key: tuple | None = None
        self._track: Track | None = None
        self._dot_key: tuple | None = None
        self._alive: np.ndarray | None = None
        self._selected: tuple[int, bool] | None = None
        self._shown: tuple | None = None  # what the vertex data shows: x, y, alive, car, view
        self.builds = 0
        """How many times the track's triangles were built (tests: not per frame)."""
        self.box = (0.0, 0.0, 0.0, 0.0)
        """The map's window px (x, y, width, height), as last updated."""
        self.origin, self.bounds_low, self.map_scale = (0.0, 0.0), (0.0, 0.0), 1.0
        """The transform: window = origin + (world - bounds_low) * map_scale."""

    # ------------------------------------------------------------------ transform

    def map_points(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """World px ``x, y (N,)`` -> ``(N, 2)`` window px on the map (not clipped)."""
        p = np.stack([np.asarray(x, float), np.asarray(y, float)], axis=-1)
        return np.asarray(self.origin) + (p - np.asarray(self.bounds_low)) * self.map_scale

    def world_point(self, x: float, y: float) -> tuple[float, float] | None:
        """The world px under window px (x, y) when that lies inside the map's box, else
        None (for "click the map to move the camera there")."""
        bx, by, bw, bh = self.box
        if not (bx <= x <= bx + bw and by <= y <= by + bh) or bw <= 0 or bh <= 0:
            return None
        (ox, oy), (lx, ly), s = self.origin, self.bounds_low, self.map_scale
        return lx + (x - ox) / s, ly + (y - oy) / s

    # ------------------------------------------------------------------ update

    def update(self, world: World, selected: int, camera_rect: tuple[float, float, float, float],
               x: float, y: float, width: float, height: float, scale: float = 1.0) -> None:
        """Show ``world`` (its track, every car's ``x, y`` and ``alive``; car ``selected``
        marked) and ``camera_rect`` (world px left, bottom, right, top: :func:`view_rect`)
        in the window px box at (x, y) of ``width`` x ``height``, sizes ``scale`` times
        those at 1280 x 720."""
        key = (float(x), float(y), float(width), float(height), float(scale))
        built = world.track is not self._track or key != self._key
        if built:
            self._build_track(world.track, key)
        n = int(world.n_cars)
        if self._dot_key != (n, scale):
            self._build_dots(n, scale)
            built = True
        alive = np.asarray(world.alive, dtype=bool)
        car = int(selected) % n
        shown = (np.asarray(world.x, float), np.asarray(world.y, float), alive, car,
                 tuple(float(v) for v in camera_rect))
        if not built and self._shown is not None and _same(shown, self._shown):
            return  # a frame without a tick, the camera still: nothing to write
        self._shown = tuple(np.array(v) if isinstance(v, np.ndarray) else v for v in shown)
        bx, by, bw, bh = self.box
        lo, hi = np.array([bx, by]), np.array([bx + bw, by + bh])
        at = np.clip(self.map_points(world.x, world.y), lo, hi)
        write(self.dots, "position", self._dot_shape[None] + at[:, None, None, :])
        if self._alive is None or not np.array_equal(alive, self._alive):
            write(self.dots, "colors", self._dot_colours(alive))
            self._alive = alive.copy()
        if self._selected != (car, bool(alive[car])):
            write(self.mark, "colors", self._mark_colours(car, bool(alive[car])))
            self._selected = (car, bool(alive[car]))
        write(self.mark, "position", self._mark_shape + at[car])
        left, bottom, right, top = camera_rect
        (x0, y0), (x1, y1) = np.clip(self.map_points([left, right], [bottom, top]), lo, hi)
        write(self.view_box, "position", _outline(x0, y0, x1, y1, LINE * scale))

    def _build_track(self, track: Track, key: tuple) -> None:
        """The panel, its border, the road and the start line, for ``track`` in box ``key``."""
        bx, by, bw, bh, scale = key
        x0, y0, x1, y1 = track.bounds
        pad = PAD * scale
        room_w, room_h = max(bw - 2 * pad, 1.0), max(bh - 2 * pad, 1.0)
        s = min(room_w / max(x1 - x0, 1.0), room_h / max(y1 - y0, 1.0))
        self.box, self.map_scale, self.bounds_low = (bx, by, bw, bh), s, (x0, y0)
        self.origin = (bx + (bw - (x1 - x0) * s) / 2, by + (bh - (y1 - y0) * s) / 2)
        left = self.map_points(track.left[:, 0], track.left[:, 1])
        right = self.map_points(track.right[:, 0], track.right[:, 1])
        gate = self.map_points(track.gates[0, :, 0], track.gates[0, :, 1])
        mesh = Mesh()
        corner = np.array([[bx, by]]), np.array([[bx + bw, by + bh]])
        mesh.add(quads(corner[0], np.array([[bx, by + bh]]), np.array([[bx + bw, by]]),
                       corner[1]), PANEL)
        mesh.add(_outline(bx, by, bx + bw, by + bh, LINE * scale), BORDER)
        mesh.add(closed_strip(left, right), ROAD)
        mesh.add(segments_as_lines(gate[:1], gate[1:], 2.0 * scale), START)
        if self.static is not None:
            self.static.delete()
        self.static = mesh.vertex_list(self.batch, self._groups[0])
        if self.view_box is None:
            view = Mesh()
            view.add(np.zeros((8, 3, 2)), VIEW)
            self.view_box = view.vertex_list(self.batch, self._groups[1])
        self._track, self._key = track, key
        self.builds += 1

    def _build_dots(self, n: int, scale: float) -> None:
        """One disc a car, and the selected car's mark (a bigger disc in a ring)."""
        for old in (self.dots, self.mark):
            if old is not None:
                old.delete()
        self._dot_shape = discs(np.zeros((1, 2)), DOT_RADIUS * scale, DOT_SEGMENTS)
        dots = Mesh()
        dots.add(np.zeros((n * DOT_SEGMENTS, 3, 2)), (0, 0, 0))
        self.dots = dots.vertex_list(self.batch, self._groups[2])
        mark = Mesh()
        mark.add(discs(np.zeros((1, 2)), RING_RADIUS * scale, 20), (0, 0, 0, 90))
        mark.add(ring(RING_RADIUS * scale, RING_WIDTH * scale, 20), HIGHLIGHT)
        mark.add(discs(np.zeros((1, 2)), SELECTED_RADIUS * scale, 14), (0, 0, 0))
        self._mark_shape = mark.positions().reshape(-1, 2)
        self.mark = mark.vertex_list(self.batch, self._groups[3])
        self._n_mark = (20, 40, 14)
        self._dot_key, self._alive, self._selected, self._shown = (n, scale), None, None, None

    def _dot_colours(self, alive: np.ndarray) -> np.ndarray:
        """Flat RGBA bytes of every dot's vertices: car i in ``CAR_COLOURS[i % 10]``,
        crashed ones at CRASHED_ALPHA."""
        n = len(alive)
        tints = np.array([CAR_COLOURS[i % len(CAR_COLOURS)][:3] for i in range(n)])
        rgba_ = np.hstack([tints, np.where(alive, 255, CRASHED_ALPHA)[:, None]])
        return np.repeat(rgba_, 3 * DOT_SEGMENTS, axis=0).astype(np.uint8).reshape(-1)

    def _mark_colours(self, car: int, alive: bool) -> np.ndarray:
        shade, band, dot = self._n_mark
        tint = (*CAR_COLOURS[car % len(CAR_COLOURS)][:3], 255 if alive else 140)
        colours = [(0, 0, 0, 90)] * shade + [rgba(HIGHLIGHT)] * band + [tint] * dot
        return np.repeat(np.array(colours, np.uint8), 3, axis=0).reshape(-1)

    # ------------------------------------------------------------------ draw

    def draw(self) -> None:
        """Draw the map (after :meth:`update`; in window px: ``window.view`` the identity)."""
        if self.static is not None and self.dots is not None:
            self.batch.draw()

    def delete(self) -> None:
        """Free the vertex lists (draws nothing afterwards, until the next update)."""
        for item in (self.static, self.view_box, self.dots, self.mark):
            if item is not None:
                item.delete()
        self.static = self.view_box = self.dots = self.mark = None
        self._track = self._key = self._dot_key = self._shown = None
