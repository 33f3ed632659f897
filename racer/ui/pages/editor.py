"""The track editor page: lay a loop on the 5 x 3 grid of tiles with the mouse, move its
ports, see the road drawn live with the validation's verdict, then save, race or train.

The model is :class:`racer.track.edit.TrackDraft` (pure Python); ``Editor`` draws it in
window px (the App sets ``window.view`` to the identity first, as for the picker) and
turns mouse and keys into edits, answering with what the window is to do (save, race,
train, back); ``EditorPage`` is the Editor as a page of the window, whose event handlers
do those with the App (tracks are saved under runs/../tracks, never over a file).

World px ``(X, Y)`` of the grid land at window px ``(gx + X * z, gy + Y * z)``: the grid's
3840 x 2304 px fitted between the title and the bottom lines. A valid draft is drawn as
the race draws it (render.track_mesh: grass, kerbs, asphalt, edge lines, start line),
clipped to the grid; an unfinished one as the pieces it has so far, on the laid cells.
Shapes are rebuilt only when the draft, the window size or the message change.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyglet
from pyglet.event import EVENT_HANDLED
from pyglet.window import key, mouse

from racer.agents import registry
from racer.errors import RacerError, TrackError
from racer.track import HALF_WIDTH, TILE, Track
from racer.track.edit import TrackDraft, port_position
from racer.track.layouts import COLS, ROWS, Cell
from racer.ui.world.mesh import Mesh, MeshGroup, discs, flat_shader, quads, ring, segments_as_lines
from racer.ui.world.render import ASPHALT, EDGE, GRASS, HIGHLIGHT, track_mesh

if TYPE_CHECKING:
    from racer.ui.app import App

PAGE = (20, 23, 27, 255)
BACKGROUND = (34, 40, 46, 255)
"""The page, and the grid's cells not laid."""
GRID_LINE = (90, 100, 110, 160)
LAID = (*GRASS, 255)
PORT = (235, 238, 240, 170)
"""The two slots of a crossing not chosen."""
TEXT = (235, 238, 240, 255)
GOOD = (120, 220, 130, 255)
BAD = (255, 150, 110, 255)
BUTTON = (52, 60, 68, 255)
BUTTON_OFF = (40, 44, 50, 255)
FONT_SIZE = 11.0
"""Points at scale 1 (a 1280 x 720 window)."""
TOP, BOTTOM, SIDE = 44.0, 118.0, 24.0
"""Room above, below and beside the grid, px at scale 1: title; verdict, help, buttons."""
PORT_RADIUS, CHOSEN_RADIUS = 4.0, 8.0
"""A slot not chosen and the chosen one, px at scale 1."""

BUTTONS = (("save", "Save  S"), ("race", "Race this  R"), ("train", "Train on this  E"),
           ("undo", "Undo  Z"), ("clear", "Clear  Del"), ("back", "Back  Esc"))
"""The buttons under the grid: (action, caption)."""
KEYS = {key.S: "save", key.R: "race", key.E: "train", key.Z: "undo", key.BACKSPACE: "undo",
        key.DELETE: "clear", key.ESCAPE: "back"}
"""Key -> action (Ctrl with S or Z too). The page acts on save, race, train and back."""
HELP = ("click or drag through cells: lay the loop   click a laid cell: take it out   "
        "click a port: move it   Z undo   S save   R race this   E train on this   Esc back")
APP_ACTIONS = ("save", "race", "train")
"""What the page does with the App, and only for a draft that races."""


@dataclass(frozen=True)
class Layout:
    """Where the grid lies in the window: its bottom-left corner and window px per world px."""

    x: float
    y: float
    zoom: float
    width: float
    height: float
    scale: float

    def to_window(self, points: np.ndarray) -> np.ndarray:
        """World px ``(..., 2)`` -> window px."""
        return np.asarray(points, dtype=float) * self.zoom + (self.x, self.y)

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        return (x - self.x) / self.zoom, (y - self.y) / self.zoom


def layout(width: float, height: float, scale: float = 1.0) -> Layout:
    """The grid fitted in a ``width`` x ``height`` window, centred across it."""
    room_w = max(width - 2 * SIDE * scale, 10.0)
    room_h = max(height - (TOP + BOTTOM) * scale, 10.0)
    zoom = min(room_w / (COLS * TILE), room_h / (ROWS * TILE))
    x = (width - COLS * TILE * zoom) / 2
    y = BOTTOM * scale + (room_h - ROWS * TILE * zoom) / 2
    return Layout(x, y, zoom, width, height, scale)


class Editor:
    """The editor page over a :class:`TrackDraft` (``draft``). ``Editor(track)`` opens a
    tile track (a generated one: its seed's loop and ports; one the editor saved), else
    an empty grid. ``message``: the last line of news (saved, why an action waits)."""

    def __init__(self, track: Track | None = None) -> None:
        self.draft = TrackDraft()
        self.message = ""
        self.open(track)
        self.layout = layout(1280, 720)
        self.batch: pyglet.graphics.Batch | None = None
        self._vertex_lists: list = []
        self.labels: list[pyglet.text.Label] = []
        """The page's text: title, verdict, message, help, button captions, cell numbers."""
        self._drawn: tuple | None = None
        self._drag: str | None = None  # "add" or "remove" while a press on a cell drags
        self._drag_cell: Cell | None = None

    def open(self, track: Track | None) -> None:
        """Edit ``track`` (or a new empty draft); a track without tiles says why and opens
        the empty grid."""
        self.draft = TrackDraft()
        self.message = ""
        if track is not None:
            try:
                self.draft = TrackDraft.from_track(track)
            except TrackError as error:
                self.message = f"{error}; a new track instead"

    @property
    def track(self) -> Track | None:
        """The draft's Track when it races, else None."""
        return self.draft.track()

    def save(self, path) -> None:
        """Write the draft's Track to ``path`` (Track.save); TrackError if it does not race."""
        track = self.draft.track()
        if track is None:
            raise TrackError(f"{path}: cannot save: {self.draft.verdict()}")
        track.save(path)
        self.message = f"saved {path}"

    # ------------------------------------------------------------------ input

    def key(self, symbol: int, modifiers: int = 0) -> str | None:
        """A key: undo / clear here; "save", "race", "train" (for the page, only when the
        draft races: else the message says why) and "back" returned. Else None."""
        return self._act(KEYS.get(symbol))

    def press(self, x: float, y: float, button: int = mouse.LEFT,
              modifiers: int = 0) -> str | None:
        """A press of the mouse: a button (its action returned as by ``key``), a port
        marker (the chosen one cycles its slot, another slot is chosen), a cell (laid or
        taken out; right button: taken out). Starts a drag that lays (or takes out) the cells it
        passes."""
        self._drag, self._drag_cell = None, None
        for action, (x0, y0, x1, y1) in self.buttons():
            if x0 <= x <= x1 and y0 <= y <= y1:
                return self._act(action)
        port = self.port_at(x, y)
        if port is not None and button == mouse.LEFT:
            crossing, slot = port
            chosen = self.draft.ports[crossing]
            self.draft.set_port(crossing, (slot + 1) % 3 if slot == chosen else slot)
            return None
        cell = self.cell_at(x, y)
        if cell is None:
            return None
        laid = cell in self.draft.cells
        if button == mouse.LEFT or laid:
            self.draft.toggle(cell)
            self._drag, self._drag_cell = ("remove" if laid else "add"), cell
        return None

    def drag(self, x: float, y: float, buttons: int = mouse.LEFT) -> None:
        """The pointer moved with a button down: each new cell it enters is laid (or taken
        out, if the press took one out)."""
        cell = self.cell_at(x, y)
        if self._drag is None or cell is None or cell == self._drag_cell:
            return
        self._drag_cell = cell
        if self._drag == "add":
            self.draft.add(cell)
        elif cell in self.draft.cells:
            self.draft.toggle(cell)

    def release(self) -> None:
        self._drag, self._drag_cell = None, None

    def _act(self, action: str | None) -> str | None:
        if action == "undo":
            if not self.draft.undo():
                self.message = "nothing to undo"
            return None
        if action == "clear":
            self.draft.clear()
            return None
        if action in APP_ACTIONS and self.draft.track() is None:
            self.message = f"cannot {action} yet: the draft does not race (the line above)"
            return None
        return action

    # ------------------------------------------------------------------ geometry

    def cell_at(self, x: float, y: float) -> Cell | None:
        """The grid cell under window px (x, y), or None off the grid."""
        wx, wy = self.layout.to_world(x, y)
        col, row = int(np.floor(wx / TILE)), int(np.floor(wy / TILE))
        return (col, row) if 0 <= col < COLS and 0 <= row < ROWS else None

    def cell_centre(self, cell: Cell) -> tuple[float, float]:
        """Window px of the middle of ``cell``."""
        x, y = self.layout.to_window((np.asarray(cell) + 0.5) * TILE)
        return float(x), float(y)

    def port_centre(self, crossing: int, slot: int) -> tuple[float, float]:
        """Window px of slot ``slot`` of crossing ``crossing`` of the draft."""
        n = len(self.draft.cells)
        a, b = self.draft.cells[crossing], self.draft.cells[(crossing + 1) % n]
        x, y = self.layout.to_window(port_position(a, b, slot))
        return float(x), float(y)

    def port_at(self, x: float, y: float) -> tuple[int, int] | None:
        """(crossing, slot) of the port marker under window px (x, y), or None."""
        lay = self.layout
        reach = min(CHOSEN_RADIUS * 1.6 * lay.scale, 0.45 * 256 * lay.zoom)
        best = None
        for crossing in self.draft.ports:
            for slot in range(3):
                px, py = self.port_centre(crossing, slot)
                d = float(np.hypot(px - x, py - y))
                if d <= reach and (best is None or d < best[0]):
                    best = (d, crossing, slot)
        return None if best is None else best[1:]

    def buttons(self) -> list[tuple[str, tuple[float, float, float, float]]]:
        """(action, (left, bottom, right, top) window px) of each button, left to right."""
        s, lay = self.layout.scale, self.layout
        height, gap = 26 * s, 10 * s
        widths = [(len(caption) * 0.62 * FONT_SIZE * 96 / 72 + 24) * s for _, caption in BUTTONS]
        x = (lay.width - sum(widths) - gap * (len(widths) - 1)) / 2
        out = []
        for (action, _), w in zip(BUTTONS, widths, strict=True):
            out.append((action, (x, 10 * s, x + w, 10 * s + height)))
            x += w + gap
        return out

    # ------------------------------------------------------------------ drawing

    def draw(self, width: float, height: float, scale: float = 1.0) -> None:
        """Draw the page in a ``width`` x ``height`` window at ``scale`` (1 at 1280 x 720)."""
        lay = layout(width, height, scale)
        track = self.draft.track()
        key_ = (self.draft.state(), lay, self.message)
        if self.batch is None or key_ != self._drawn:
            self.layout = lay
            self._rebuild(track)
            self._drawn = key_
        self.batch.draw()

    def _rebuild(self, track: Track | None) -> None:
        for item in self._vertex_lists + self.labels:
            item.delete()
        self._vertex_lists, self.labels = [], []
        self.batch = pyglet.graphics.Batch()
        program = flat_shader()
        groups = [MeshGroup(program, order=k) for k in range(3)]
        text_group = pyglet.graphics.Group(order=4)
        lay = self.layout
        grid_w, grid_h = COLS * TILE * lay.zoom, ROWS * TILE * lay.zoom
        low, high = np.array([lay.x, lay.y]), np.array([lay.x + grid_w, lay.y + grid_h])
        back, road, front = Mesh(), Mesh(), Mesh()
        back.add(_box(0.0, 0.0, lay.width, lay.height), PAGE)
        back.add(_box(lay.x, lay.y, grid_w, grid_h), BACKGROUND)
        for cell in self.draft.cells:
            cx, cy = lay.to_window(np.asarray(cell, float) * TILE)
            back.add(_box(cx, cy, TILE * lay.zoom, TILE * lay.zoom), LAID)
        if track is not None:  # the race's own picture, clipped to the grid
            mesh = track_mesh(track)
            tris = np.clip(lay.to_window(mesh.positions().reshape(-1, 2)), low, high)
            self._vertex_lists.append(mesh.vertex_list(self.batch, groups[1]))
            self._vertex_lists[-1].position[:] = tris.astype(np.float32).reshape(-1)
        else:
            self._preview(road)
        self._grid_lines(front, low, high)
        self._ports(front)
        for action, (x0, y0, x1, y1) in self.buttons():
            on = action not in APP_ACTIONS or track is not None
            front.add(_box(x0, y0, x1 - x0, y1 - y0), BUTTON if on else BUTTON_OFF)
        for mesh, group in ((back, groups[0]), (road, groups[1]), (front, groups[2])):
            if mesh.n_vertices:
                self._vertex_lists.append(mesh.vertex_list(self.batch, group))
        self.labels = self._texts(track, text_group)

    def _preview(self, mesh: Mesh) -> None:
        """The pieces laid so far: asphalt HALF_WIDTH either side of each centre line, a
        round end where the chain stops, and the centre line itself."""
        lay = self.layout
        for points, tangents in self.draft.preview():
            normal = np.stack([-tangents[:, 1], tangents[:, 0]], axis=1) * HALF_WIDTH
            left, right = lay.to_window(points + normal), lay.to_window(points - normal)
            if len(points) > 1:
                mesh.add(quads(left[:-1], right[:-1], left[1:], right[1:]), ASPHALT)
            centre = lay.to_window(points)
            stop = np.all(np.isclose(points % TILE, TILE / 2), axis=1)  # a cell's middle
            mesh.add(discs(centre[stop], HALF_WIDTH * lay.zoom, 20), ASPHALT)
            mesh.add(segments_as_lines(centre[:-1], centre[1:], 1.5 * lay.scale),
                     (*EDGE[:3], 160))

    def _grid_lines(self, mesh: Mesh, low: np.ndarray, high: np.ndarray) -> None:
        lay, t = self.layout, 1.0 * self.layout.scale
        xs = lay.x + np.arange(COLS + 1) * TILE * lay.zoom
        ys = lay.y + np.arange(ROWS + 1) * TILE * lay.zoom
        a = np.concatenate([np.stack([xs, np.full_like(xs, low[1])], 1),
                            np.stack([np.full_like(ys, low[0]), ys], 1)])
        b = np.concatenate([np.stack([xs, np.full_like(xs, high[1])], 1),
                            np.stack([np.full_like(ys, high[0]), ys], 1)])
        mesh.add(segments_as_lines(a, b, t), GRID_LINE)

    def _ports(self, mesh: Mesh) -> None:
        """Each crossing's three slots: the chosen one big in HIGHLIGHT, the others small."""
        s = self.layout.scale
        for crossing, slot in self.draft.ports.items():
            for k in range(3):
                at = np.array([self.port_centre(crossing, k)])
                if k == slot:
                    mesh.add(discs(at, CHOSEN_RADIUS * s, 16), HIGHLIGHT)
                    mesh.add(ring(CHOSEN_RADIUS * s, 1.5 * s, 16, tuple(at[0])), (20, 20, 20))
                else:
                    mesh.add(discs(at, PORT_RADIUS * s, 10), PORT)

    def _texts(self, track: Track | None, group: pyglet.graphics.Group
               ) -> list[pyglet.text.Label]:
        lay, s = self.layout, self.layout.scale
        size = FONT_SIZE * s
        name = self.draft.name or "a new track"
        verdict = self.draft.verdict()
        if track is not None:
            verdict_text, colour = (f"races: {len(self.draft.cells)} cells, "
                                    f"{len(track.checkpoints)} checkpoints, lap "
                                    f"{track.lap_length:,.0f} px"), GOOD
        else:
            verdict_text, colour = verdict, BAD

        def label(text, x, y, colour=TEXT, bold=False, anchor_x="left", size=size):
            return pyglet.text.Label(text, x=x, y=y, font_size=size, color=colour,
                                     weight="bold" if bold else "normal", anchor_x=anchor_x,
                                     anchor_y="center", batch=self.batch, group=group)

        out = [label(f"Track editor: {name}", SIDE * s, lay.height - TOP * s / 2,
                     bold=True, size=size * 1.3),
               label(verdict_text, lay.width / 2, 96 * s, colour, True, "center"),
               label(self.message, lay.width / 2, 74 * s, anchor_x="center"),
               label(HELP, lay.width / 2, 52 * s, (170, 176, 182, 255), anchor_x="center",
                     size=size * 0.85)]
        for action, (x0, y0, x1, y1) in self.buttons():
            caption = dict(BUTTONS)[action]
            out.append(label(caption, (x0 + x1) / 2, (y0 + y1) / 2, anchor_x="center"))
        for i, cell in enumerate(self.draft.cells):  # the order the loop is laid in
            x, y = lay.to_window(np.asarray(cell, float) * TILE)
            out.append(label(str(i + 1), x + 6 * s, y + TILE * lay.zoom - 10 * s,
                             size=size * 0.8))
        return out

    def delete(self) -> None:
        """Free the shapes and labels (the next draw makes them again)."""
        for item in self._vertex_lists + self.labels:
            item.delete()
        self._vertex_lists, self.labels, self.batch, self._drawn = [], [], None, None



class EditorPage(Editor):
    """The editor as the window's page: Save writes the draft to a new file in
    runs/../tracks; Race this races it; Train on this goes to the picker, where every
    brain started races it; Esc goes back to the picker (the draft stays, for next time)."""

    name, animated = "editor", False

    def __init__(self, app: App, track: Track | None = None) -> None:
        super().__init__(track)
        self.app = app

    def update(self, dt: float) -> None:
        pass

    def on_key_press(self, symbol: int, modifiers: int):
        if symbol == key.F1:
            self.app.toggle_help()
        elif symbol == key.ESCAPE and self.app.overlay.visible:
            self.app.overlay.hide()
        else:
            self._do(self.key(symbol, modifiers))
        return EVENT_HANDLED

    def on_mouse_press(self, x: float, y: float, button: int, modifiers: int):
        self._do(self.press(x, y, button, modifiers))
        return EVENT_HANDLED

    def on_mouse_drag(self, x: float, y: float, dx: float, dy: float, buttons: int,
                      modifiers: int):
        self.drag(x, y, buttons)
        return EVENT_HANDLED

    def on_mouse_release(self, x: float, y: float, button: int, modifiers: int):
        self.release()
        return EVENT_HANDLED

    def _do(self, action: str | None) -> None:
        """What the Editor asked for: save the draft, race it, train on it, or go back."""
        app = self.app
        if action == "back":
            app.show(app.picker)
        elif action == "save":
            path = fresh_path(app.options.runs.parent / "tracks", "track", ".json")
            try:
                self.save(path)
            except (RacerError, OSError) as error:
                self.message = str(error)
        elif action in ("race", "train"):
            app.options.track = self.track  # a kept run goes on, on its own track
            if action == "race":
                app.start(next(k.name for k in registry.BRAINS if k.races))
            else:  # the picker, to choose who learns on it (EA, TD3, DDPG)
                app.show(app.picker)
                app.picker.message = ("the edited track: every brain started now races it "
                                      "(a paused run goes on, on its own)")


def fresh_path(folder: Path, stem: str, suffix: str) -> Path:
    """folder/stem-N.suffix with the first N not taken (nothing is overwritten)."""
    folder.mkdir(parents=True, exist_ok=True)
    n = 1
    while (folder / f"{stem}-{n}{suffix}").exists():
        n += 1
    return folder / f"{stem}-{n}{suffix}"

def _box(x: float, y: float, w: float, h: float) -> np.ndarray:
    """``(2, 3, 2)`` triangles of the rectangle at (x, y) of w x h px."""
    return quads(np.array([[x, y]]), np.array([[x, y + h]]), np.array([[x + w, y]]),
                 np.array([[x + w, y + h]]))
