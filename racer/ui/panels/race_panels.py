"""The race page's panels, drawn in window px over the world: the HUD (top left), the
leaderboard (top right), the live chart (bottom right), the minimap (bottom left) and the
selected car's network (V, beside the HUD). Each lays itself out from the window's size
and ``scale`` every frame and rebuilds only what changed."""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING

from racer.agents.inspect import lineage, network_of, q_values
from racer.race.lap_times import standings
from racer.training.history import WINDOW
from racer.ui.panels.chart import MAX_POINTS, LiveChart
from racer.ui.panels.hud import Hud
from racer.ui.panels.leaderboard import Leaderboard
from racer.ui.panels.minimap import Minimap, view_rect
from racer.ui.panels.network_view import Q_POINTS, NetworkPanel

if TYPE_CHECKING:
    from racer.ui.pages.race import RacePage

LEADERBOARD_ROWS = 8
CHART_ROWS = MAX_POINTS + WINDOW
"""The newest history rows the chart needs (its 10-point averages look back)."""
MARGIN = 8
NETWORK_SIZE = (420, 300)
"""The network panel's size, px at scale 1."""
TRAINING_VIEW = ["", "TRAINING VIEW: the track is not drawn, so learning runs faster;",
                 "N shows it again"]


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

    def draw(self, page: RacePage, lines: list[str], width: int, height: int,
             scale: float) -> None:
        """Every panel for the race page's run (its session, selection, lap clocks, camera);
        ``lines``: the HUD's."""
        world = page.session.world
        if page.training_view:
            lines = lines + TRAINING_VIEW
        self.hud.update(lines, page.message, width, height, scale)
        self.hud.draw()
        race = page.lap_times.race_best
        self.leaderboard.update(self.standings(page), page.selected, width - MARGIN,
                                height - MARGIN, scale, race[0] if race else None,
                                page.lap_times.run_best)
        self.leaderboard.draw()
        bottom = MARGIN + 40 * scale  # above the message line
        chart_w, chart_h = 320 * scale, 160 * scale
        self.chart.update(page.session.history.tail(CHART_ROWS), page.kind.unit,
                          width - chart_w - MARGIN, bottom, chart_w, chart_h, scale)
        self.chart.draw()
        left = MARGIN
        if self.show_network:
            self.draw_network(page, left, bottom, scale)
            left += NETWORK_SIZE[0] * scale + MARGIN
        if self.show_minimap:
            camera = page.camera
            self.minimap.update(world, page.selected,
                                view_rect(camera.x, camera.y, camera.zoom, width, height),
                                left, bottom, 260 * scale, 160 * scale, scale)
            self.minimap.draw()

    def draw_network(self, page: RacePage, x: float, y: float, scale: float) -> None:
        """The selected car's network, its inputs and outputs live; TD3's Q values over the
        last seconds; the EA's parents and fitness so far."""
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
        self.network.update(network_of(brain, car, obs), x, y, NETWORK_SIZE[0] * scale,
                            NETWORK_SIZE[1] * scale, scale,
                            title=f"car {car + 1} - {page.kind.title}",
                            q_history=self.q_history, lineage=lineage(brain, car))
        self.network.draw()

    @staticmethod
    def standings(page: RacePage) -> list[dict]:
        """The leaderboard's rows: the leaders and the selected car; in a race of several
        drivers, with their names."""
        rows = standings(page.session.world, page.lap_times, top=LEADERBOARD_ROWS,
                         also=page.selected)
        if page.record is not None:
            for row in rows:
                row["name"] = page.record.names[row["car"]]
        return rows

    def map_click(self, x: float, y: float) -> tuple[float, float] | None:
        """The world point under a click on the minimap, if it shows and was hit."""
        return self.minimap.world_point(x, y) if self.show_minimap else None

    def delete(self) -> None:
        self.minimap.delete()
        self.network.delete()
