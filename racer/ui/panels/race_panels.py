"""The race page's panels, drawn in window px over the world: the HUD (top left), the
leaderboard (top right), the live chart (bottom right), the minimap (bottom left) and the
selected car's network (V, under the HUD), where racer/ui/panels/layout.py finds room for
them and for the followed car (a small window keeps fewer panels, and fewer leaders on the
board). Each lays itself out from the window's size and ``scale`` every frame and rebuilds
only what changed."""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING

import numpy as np

from racer.agents.inspect import lineage, network_of, q_values
from racer.race.lap_times import standings
from racer.training.history import WINDOW
from racer.ui.panels.chart import MAX_POINTS, LiveChart
from racer.ui.panels.hud import Hud
from racer.ui.panels.layout import (
    MARGIN,
    PanelLayout,
    Plan,
    Rect,
    free_area,
    layout_panels,
    leaderboard_rows,
    plan_panels,
)
from racer.ui.panels.leaderboard import Leaderboard
from racer.ui.panels.minimap import Minimap, view_rect
from racer.ui.panels.network_view import Q_POINTS, NetworkPanel

if TYPE_CHECKING:
    from racer.ui.pages.race import RacePage

CHART_ROWS = MAX_POINTS + WINDOW
"""The newest history rows the chart needs (its 10-point averages look back)."""
TRAINING_VIEW = ["", "TRAINING VIEW: the track is not drawn, so learning runs faster;",
                 "N shows it again"]


def headline(unit: str, session) -> str:
    """The HUD's big line, for a viewer across the room: the ``unit`` (generation,
    episode, race) under way and the best score so far (the brain's best column:
    checkpoints, or a car's mean a track where a brain races several)."""
    text = f"{unit} {session.index + 1}"
    if session.history.last is not None:
        best = float(np.nanmax(session.history.column(session.brain.best_column)))
        text += f"   best {best:g}" if best.is_integer() else f"   best {best:.1f}"
    return text


class RacePanels:
    def __init__(self) -> None:
        self.hud, self.chart, self.leaderboard = Hud(), LiveChart(), Leaderboard()
        self.minimap = Minimap()
        self.show_minimap = True
        self.network = NetworkPanel()
        self.show_network = False
        self.q_history: deque = deque(maxlen=Q_POINTS)
        """TD3's twin Q values of the selected car, a point a frame that ticked."""
        self._q_for: tuple = ()
        self._q_tick = -1
        self._plan_for: tuple = ()
        self._free: tuple = ()
        """(the rounded rects, the window's size) that ``free`` was found for."""
        self.layout: PanelLayout | None = None
        """Where the panels went in the last frame drawn (racer/ui/panels/layout.py)."""
        self.plan, self.rows = Plan(), leaderboard_rows(720, 1.0, False)
        """Which panels the window's size leaves room for (layout.plan_panels); the
        leaders the leaderboard shows (layout.leaderboard_rows)."""
        self.free: Rect = (0.0, 0.0, 1.0, 1.0)
        """The roomiest part of the window that no panel covers, where the followed car
        shows (layout.free_area of the panels' rectangles to 32 px: no jitter), window px."""

    def draw(self, page: RacePage, lines: list[str], width: int, height: int,
             scale: float) -> None:
        """Every panel for the race page's run (its session, selection, lap clocks, camera);
        ``lines``: the HUD's. The HUD and the leaderboard are laid out first; the bottom
        row goes where racer/ui/panels/layout.py finds room (``self.layout``)."""
        world = page.session.world
        if page.training_view:
            lines = lines + TRAINING_VIEW
        key = (width, height, scale, self.show_network, self.show_minimap)
        if self._plan_for != key:  # (lays the panels out a few times: only on a change)
            self.plan = plan_panels(*key)
            self.rows = leaderboard_rows(height, scale, self.plan.compact)
            self._plan_for = key
        self.hud.update(lines, page.message, width, height, scale,
                        headline(page.kind.unit, page.session))
        race = page.lap_times.race_best
        self.leaderboard.update(self.standings(page), page.selected, width - MARGIN,
                                height - MARGIN, scale, race[0] if race else None,
                                page.lap_times.run_best)
        self.layout = layout = layout_panels(
            width, height, scale, (self.hud.panel.width, self.hud.panel.height),
            (self.leaderboard.panel.width, self.leaderboard.height), self.plan)
        self.hud.draw()
        self.leaderboard.draw()
        if layout.chart is not None:
            self.chart.update(page.session.history.tail(CHART_ROWS), page.kind.unit,
                              *layout.chart, scale)
            self.chart.draw()
        if layout.network is not None:
            self.draw_network(page, layout.network, scale)
        if layout.minimap is not None:
            camera = page.camera
            self.minimap.update(world, page.selected, view_rect(
                *camera.window_centre(), camera.magnification, width, height),
                *layout.minimap, scale)
            self.minimap.draw()
        over = list(layout.rects().values())
        results = page.app.overlay
        if page.waiting == "finished" and results.visible == "results":  # the finish screen:
            panel = results.panel  # the winner the camera shows beside it, not under it
            over.append((panel.x, panel.y, panel.width, panel.height))
        rects = tuple(tuple(32 * round(v / 32) for v in r) for r in over)
        if self._free != (rects, width, height):  # (slow-ish: only when panels move)
            self.free = free_area(list(rects), width, height)
            self._free = (rects, width, height)
        x, y, w, h = self.free
        page.camera.focus = (x + w / 2 - width / 2, y + h / 2 - height / 2)

    def draw_network(self, page: RacePage, rect: Rect, scale: float) -> None:
        """The selected car's network, its inputs and outputs live; TD3's Q values over the
        last seconds; the EA's parents and fitness so far; in ``rect``, window px."""
        brain, world, car = page.session.brain, page.session.world, page.selected
        obs = world.observe()[car]
        if self._q_for != (id(brain), car):  # another car or brain: a fresh chart
            self.q_history.clear()
            self._q_for = (id(brain), car)
        if world.tick != self._q_tick:  # a point a frame that ticked (none while paused)
            q = q_values(brain, obs)
            if q is not None:
                self.q_history.append(q)
            self._q_tick = world.tick
        self.network.update(network_of(brain, car, obs), *rect, scale,
                            title=f"car {car + 1} - {page.kind.title}",
                            q_history=self.q_history, lineage=lineage(brain, car))
        self.network.draw()

    def standings(self, page: RacePage) -> list[dict]:
        """The leaderboard's rows: the leaders (``rows`` of them: fewer in a short window)
        and the selected car; in a race of several drivers, with their names, in the order
        of its results (RaceRecord.standings)."""
        world, top, also = page.session.world, self.rows, page.selected
        if page.record is not None:  # the results' order: finished cars first, by time
            return page.record.standings(world, top=top, also=also)
        return standings(world, page.lap_times, top=top, also=also)

    def map_click(self, x: float, y: float) -> tuple[float, float] | None:
        """The world point under a click on the minimap, if it shows and was hit."""
        shown = self.layout is not None and self.layout.minimap is not None
        return self.minimap.world_point(x, y) if shown else None

    def delete(self) -> None:
        self.minimap.delete()
        self.network.delete()
