"""GL plumbing and triangle geometry for drawing in world px (x right, y up).

The one job of this module: turn plain numpy triangles into something pyglet draws. It
knows nothing of tracks or cars (the views in :mod:`racer.ui.world.render` do):

- :func:`flat_shader` and :class:`MeshGroup`: a small flat-colour shader of our own (the
  camera's ``window.view`` maps world px onto the screen) and the group that binds it;
- :class:`Mesh`: triangles ``(T, 3, 2)`` px with one RGBA colour each, gathered back to
  front and flattened into one ``GL_TRIANGLES`` vertex list; :class:`DynamicMesh`: such a
  list whose positions are rewritten whole each frame;
- pure-numpy builders of triangles: :func:`quads`, :func:`closed_strip`, :func:`discs`,
  :func:`ring`, :func:`segments_as_lines`, :func:`kerb_blocks`, and :func:`centre_curvature`
  of a closed polyline.
"""

from __future__ import annotations

import math

import numpy as np
import pyglet
from pyglet import gl

Colour = tuple[int, int, int] | tuple[int, int, int, int]
"""An RGB or RGBA colour, 0-255 a channel (RGB is opaque)."""

_VERTEX_SOURCE = """#version 150 core
in vec2 position;
in vec4 colors;
out vec4 vertex_colors;

uniform WindowBlock
{
    mat4 projection;
    mat4 view;
} window;

void main()
{
    gl_Position = window.projection * window.view * vec4(position, 0.0, 1.0);
    vertex_colors = colors;
}
"""

_FRAGMENT_SOURCE = """#version 150 core
in vec4 vertex_colors;
out vec4 final_colors;

void main()
{
    final_colors = vertex_colors;
}
"""


def flat_shader() -> pyglet.graphics.shader.ShaderProgram:
    """The flat-colour shader (attributes ``position`` vec2 px, ``colors`` vec4), one per
    GL context (pyglet caches programs by source)."""
    return pyglet.gl.current_context.create_program(
        (_VERTEX_SOURCE, "vertex"), (_FRAGMENT_SOURCE, "fragment")
    )


class MeshGroup(pyglet.graphics.Group):
    """Binds the flat shader; with ``blend``, enables alpha blending (opaque geometry
    draws faster without: a software renderer fills the screen about twice as fast)."""

    def __init__(self, program: pyglet.graphics.shader.ShaderProgram, order: int = 0,
                 parent: pyglet.graphics.Group | None = None, *, blend: bool = True) -> None:
        super().__init__(order, parent)
        self.program = program
        self.blend = blend

    def set_state(self) -> None:
        self.program.use()
        if self.blend:
            gl.glEnable(gl.GL_BLEND)
            gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)

    def unset_state(self) -> None:
        if self.blend:
            gl.glDisable(gl.GL_BLEND)
        self.program.stop()

    def __eq__(self, other: object) -> bool:
        # pyglet's Group compares class, order and parent only: a batch would merge a
        # blending and a non-blending MeshGroup of the same order.
        return (isinstance(other, MeshGroup) and self.order == other.order
                and self.parent == other.parent and self.program == other.program
                and self.blend == other.blend)

    def __hash__(self) -> int:
        return hash((self.order, self.parent, self.program, self.blend))


class Mesh:
    """Triangles with one colour each, gathered back to front, then made a vertex list."""

    def __init__(self) -> None:
        self._tris: list[np.ndarray] = []
        self._colours: list[np.ndarray] = []

    def add(self, tris: np.ndarray, colour: Colour | np.ndarray) -> None:
        """Add ``tris (T, 3, 2)`` in one ``colour`` or per-triangle colours ``(T, 4)``."""
        tris = np.asarray(tris, dtype=np.float32).reshape(-1, 3, 2)
        if isinstance(colour, np.ndarray) and colour.ndim == 2:
            cols = colour.astype(np.uint8)
        else:
            cols = np.tile(np.array(rgba(colour), dtype=np.uint8), (len(tris), 1))
        self._tris.append(tris)
        self._colours.append(cols)

    @property
    def n_vertices(self) -> int:
        return 3 * sum(len(t) for t in self._tris)

    def positions(self) -> np.ndarray:
        """``(V * 2,)`` float32 flat vertex positions."""
        return np.concatenate(self._tris).reshape(-1) if self._tris else np.zeros(0, np.float32)

    def vertex_list(self, batch: pyglet.graphics.Batch, group: MeshGroup,
                    ) -> pyglet.graphics.vertexdomain.VertexList:
        """One ``GL_TRIANGLES`` vertex list in ``batch`` holding every triangle added."""
        colours = np.repeat(np.concatenate(self._colours), 3, axis=0).reshape(-1)
        return group.program.vertex_list(
            self.n_vertices, gl.GL_TRIANGLES, batch=batch, group=group,
            position=("f", self.positions()), colors=("Bn", colours),
        )


def write(vertex_list, name: str, data) -> None:
    """Rewrite attribute ``name`` of ``vertex_list`` whole from ``data`` (any shape, its
    size the attribute's), in one memory copy: a ctypes slice assignment from a numpy
    array converts element by element (40 cars' minimap dots: about 4% of a frame)."""
    view = np.ctypeslib.as_array(getattr(vertex_list, name))  # (marks the data to upload)
    view[:] = np.asarray(data).reshape(-1)


class DynamicMesh:
    """A vertex list of fixed triangles with fixed colours whose positions are rewritten
    whole, in one write, each frame."""

    def __init__(self, mesh: Mesh, batch: pyglet.graphics.Batch, group: MeshGroup) -> None:
        self.vertex_list = mesh.vertex_list(batch, group)
        self.n_vertices = mesh.n_vertices

    def set(self, positions: np.ndarray) -> None:
        """Set every vertex position from ``positions (V, 2)`` or ``(T, 3, 2)`` px."""
        write(self.vertex_list, "position", positions)

    def delete(self) -> None:
        self.vertex_list.delete()


# ---------------------------------------------------------------------- geometry (numpy)


def rgba(colour: Colour) -> tuple[int, int, int, int]:
    """``colour`` as RGBA (alpha 255 when it has none)."""
    return (*colour[:3], colour[3] if len(colour) == 4 else 255)  # type: ignore[return-value]


def unit(v: np.ndarray) -> np.ndarray:
    """Rows of ``v (n, 2)`` scaled to length 1 (zero rows stay zero)."""
    n = np.hypot(v[:, 0], v[:, 1])[:, None]
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def quads(a0: np.ndarray, b0: np.ndarray, a1: np.ndarray, b1: np.ndarray) -> np.ndarray:
    """``(2n, 3, 2)`` triangles filling the n quads with corners ``a0, b0, b1, a1``, each
    ``(n, 2)`` (a0 -> a1 along one side, b0 -> b1 along the other)."""
    t0 = np.stack([a0, b0, a1], axis=1)
    t1 = np.stack([a1, b0, b1], axis=1)
    return np.stack([t0, t1], axis=1).reshape(-1, 3, 2)


def closed_strip(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``(2P, 3, 2)`` triangles filling the closed strip between polylines ``p`` and ``q``
    ``(P, 2)`` matched index by index (P-1 joins 0)."""
    return quads(p, q, np.roll(p, -1, axis=0), np.roll(q, -1, axis=0))


def discs(centres: np.ndarray, radius: float, segments: int = 16) -> np.ndarray:
    """``(n * segments, 3, 2)`` triangle fans: a disc of ``radius`` px round each centre."""
    a = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    rim = radius * np.stack([np.cos(a), np.sin(a)], axis=1)  # (segments + 1, 2)
    fan = np.stack([np.zeros((segments, 2)), rim[:-1], rim[1:]], axis=1)  # (segments, 3, 2)
    centres = np.asarray(centres, dtype=float).reshape(-1, 1, 1, 2)
    return (centres + fan).reshape(-1, 3, 2)


def ring(radius: float, width: float, segments: int = 48,
         centre: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """``(2 * segments, 3, 2)`` triangles: a ring of ``width`` px centred on ``radius``."""
    a = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    u = np.stack([np.cos(a), np.sin(a)], axis=1)
    return closed_strip(u * (radius + width / 2), u * (radius - width / 2)) + np.asarray(centre)


def segments_as_lines(starts: np.ndarray, ends: np.ndarray, thickness: float) -> np.ndarray:
    """``(2n, 3, 2)`` triangles: each segment ``starts[i] -> ends[i]`` as a rectangle
    ``thickness`` px wide, extended by half the thickness at both ends (so joints close)."""
    d = unit(ends - starts) * (thickness / 2)
    n = np.stack([-d[:, 1], d[:, 0]], axis=1)
    a, b = starts - d, ends + d
    return quads(a + n, a - n, b + n, b - n)


def centre_curvature(centre: np.ndarray) -> np.ndarray:
    """``(P,)`` signed curvature (1/px, positive = turning left) of the closed polyline
    ``centre (P, 2)`` at each point: the turn there over the mean of the two segments."""
    d = np.roll(centre, -1, axis=0) - centre  # segment i: point i -> i + 1
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = (heading - np.roll(heading, 1) + math.pi) % (2 * math.pi) - math.pi
    length = np.hypot(d[:, 0], d[:, 1])
    mean = (length + np.roll(length, 1)) / 2
    return np.divide(turn, mean, out=np.zeros_like(turn), where=mean > 0)


def kerb_blocks(wall: np.ndarray, outward: np.ndarray, curved: np.ndarray, *,
                width: float, block: float) -> tuple[np.ndarray, np.ndarray]:
    """Kerb blocks along the closed ``wall (P, 2)`` where segment i (point i -> i + 1) is
    ``curved[i]``, reaching ``width`` px along ``outward (P, 2)`` (unit, per point).

    The wall is cut into an even number of blocks of about ``block`` px of arc length, so the
    colours alternate all round. Returns the triangles ``(T, 3, 2)`` and ``(T,)`` bool, True
    for red blocks.
    """
    nxt = np.roll(wall, -1, axis=0)
    seg = np.hypot(*(nxt - wall).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    n_blocks = max(2, 2 * round(total / (2 * block)))
    s = total * np.arange(n_blocks + 1) / n_blocks
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(wall) - 1)
    f = np.divide(s - cum[i], seg[i], out=np.zeros_like(s), where=seg[i] > 0)[:, None]
    j = (i + 1) % len(wall)
    inner = wall[i] + f * (wall[j] - wall[i])
    outer_line = wall + outward * width
    outer = outer_line[i] + f * (outer_line[j] - outer_line[i])
    keep = curved[i[:-1]]
    red = (np.arange(n_blocks) % 2 == 0)[keep]
    tris = quads(inner[:-1][keep], outer[:-1][keep], inner[1:][keep], outer[1:][keep])
    return tris, np.repeat(red, 2)
