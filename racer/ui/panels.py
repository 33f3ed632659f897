"""The race screen's panels, drawn in window px over the world: the HUD (top left), the
leaderboard (top right), the live chart (bottom right), the minimap (bottom left) and the
selected car's network (V, beside the HUD). Each lays itself out from the window's size
and ``scale`` every frame and rebuilds only what changed."""

from __future__ import annotations

from racer.laps import standings
from racer.training.history import WINDOW
from racer.ui.chart import MAX_POINTS, LiveChart
from racer.ui.hud import Hud
from racer.ui.leaderboard import Leaderboard
from racer.ui.minimap import Minimap, view_rect

LEADERBOARD_ROWS = 8
CHART_ROWS = MAX_POINTS + WINDOW
"""The newest history rows the chart needs (its 10-point averages look back)."""
MARGIN = 8
TRAINING_VIEW = ["", "TRAINING VIEW: the track is not drawn, so learning runs faster;",
                 "N shows it again"]


class RacePanels:
    def __init__(self) -> None:
        self.hud, self.chart, self.leaderboard = Hud(), LiveChart(), Leaderboard()
        self.minimap = Minimap()
        self.show_minimap = True

    def draw(self, app, lines: list[str], width: int, height: int, scale: float) -> None:
        """Every panel for the App's race (its session, selection, lap clocks, camera)."""
        world = app.session.world
        if app.training_view:
            lines = lines + TRAINING_VIEW
        self.hud.update(lines, app.message, width, height, scale)
        self.hud.draw()
        race = app.lap_times.race_best
        self.leaderboard.update(self.standings(app), app.selected, width - MARGIN,
                                height - MARGIN, scale, race[0] if race else None,
                                app.lap_times.run_best)
        self.leaderboard.draw()
        bottom = MARGIN + 40 * scale  # above the message line
        chart_w, chart_h = 320 * scale, 160 * scale
        self.chart.update(app.session.history.tail(CHART_ROWS), app.kind.unit,
                          width - chart_w - MARGIN, bottom, chart_w, chart_h, scale)
        self.chart.draw()
        if self.show_minimap:
            camera = app.camera
            self.minimap.update(world, app.selected,
                                view_rect(camera.x, camera.y, camera.zoom, width, height),
                                MARGIN, bottom, 260 * scale, 160 * scale, scale)
            self.minimap.draw()

    @staticmethod
    def standings(app) -> list[dict]:
        """The leaderboard's rows: the leaders and the selected car; in a race of several
        drivers, with their names."""
        rows = standings(app.session.world, app.lap_times, top=LEADERBOARD_ROWS,
                         also=app.selected)
        if app.record is not None:
            for row in rows:
                row["name"] = app.record.names[row["car"]]
        return rows

    def map_click(self, x: float, y: float) -> tuple[float, float] | None:
        """The world point under a click on the minimap, if it shows and was hit."""
        return self.minimap.world_point(x, y) if self.show_minimap else None

    def delete(self) -> None:
        self.minimap.delete()
