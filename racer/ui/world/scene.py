"""The race as the window draws it in world px: the track, the cars with their rank labels
and the debug view of the selected car, rebuilt when the world moves to another track."""

from __future__ import annotations

import numpy as np

from racer.car.score import rank
from racer.ui.world.render import CarsView, DebugView, TrackDrawing
from racer.world import World

GHOST_ALIVE = np.array([False])
"""The ghost is drawn as a crashed car is out of a race: translucent."""
LABELLED_LEADERS = 3
"""Cars labelled with their rank besides the selected one."""


def rank_labels(world: World, selected: int) -> dict[int, str]:
    """Car -> its rank ("#1" the leader, as the leaderboard's # column; the car's own
    number is on its roof), the selected car first, then the leaders: the order in which
    CarsView keeps labels that would overlap."""
    order = rank(world.score, world.next_checkpoint_distance)
    place = {int(car): i + 1 for i, car in enumerate(order)}
    labels = {selected: f"#{place[selected]}"}
    for car in order[:LABELLED_LEADERS]:
        labels.setdefault(int(car), f"#{place[int(car)]}")
    return labels


class RaceScene:
    def __init__(self) -> None:
        self._track = None
        self.track_view = self.cars_view = self.debug_view = self.ghost_view = None

    def sync(self, world: World) -> bool:
        """Rebuild the views if the world races another track (or another number of cars);
        True when it did."""
        if (self._track is world.track and self.cars_view is not None
                and len(self.cars_view.sprites) == world.n_cars):
            return False
        cars = self.cars_view  # kept for the same number of cars: its labels are made
        if cars is not None and len(cars.sprites) == world.n_cars:  # once (slow)
            self.cars_view = None
        else:
            cars = CarsView(world.n_cars)
        self.delete()
        self.track_view = TrackDrawing(world.track)
        self.cars_view = cars
        self.debug_view = DebugView(world.track)
        self._track = world.track
        return True

    def draw(self, world: World, selected: int, labels: bool, debug: bool,
             zoom: float, ghost=None, scale: float = 1.0,
             finished: np.ndarray | None = None) -> None:
        """``ghost``: your best lap's car, (x, y, angle), drawn translucent; or None;
        ``zoom``: window px per world px; ``scale``: the text's (1 at 1280 x 720);
        ``finished``: (N,) bool, the cars that finished a race (drawn as finished, not as
        crashed), or None. Every car carries its number, as the leaderboard shows it."""
        self.sync(world)
        self.track_view.draw()
        if ghost is not None:
            if self.ghost_view is None:
                self.ghost_view = CarsView(1)
            self.ghost_view.update(ghost[:1], ghost[1:2], ghost[2:3], GHOST_ALIVE)
            self.ghost_view.draw()
        if debug:  # first: the cars' labels keep clear of its readings
            self.debug_view.update(world, selected, zoom=zoom, scale=scale)
        self.cars_view.update(world.x, world.y, world.angle, world.alive, selected,
                              rank_labels(world, selected) if labels else None, zoom=zoom,
                              scale=scale, numbers=True,
                              avoid=self.debug_view.boxes if debug else None,
                              finished=finished)
        self.cars_view.draw()
        if debug:
            self.debug_view.draw()

    def delete(self) -> None:
        for view in (self.track_view, self.cars_view, self.debug_view):
            if view is not None:
                view.delete()
        if self.ghost_view is not None:
            self.ghost_view.delete()
        self.track_view = self.cars_view = self.debug_view = self.ghost_view = None
        self._track = None
