"""The scripted reference driver: it knows the centre line, steers for a point ahead on
it (pure pursuit) and keeps under a speed profile planned from the road's curvature, so
that it can always coast down in time for the next bend. It is the yardstick for what a
learned driver could score on a track.

Two facts of the car's dynamics make the plan exact rather than tuned:
- at speed v (px/tick) a full-lock turn has radius v / omega (omega = rotation_speed in
  radians per tick), so a bend of curvature k is taken at up to omega / k;
- coasting (throttle 0) multiplies speed by friction each tick while moving v px, so the
  speed falls by (1 - friction) per px travelled, whatever the speed.
"""

from __future__ import annotations

import numpy as np

from racer.agents.base import Brain
from racer.car.params import CarParams
from racer.car.physics import DEG

STEP = 8.0
"""Spacing (px) of the resampled centre line the driver plans on."""


MARGINS = (2.2, 1.9, 1.7, 1.5, 1.3, 1.1, 0.9)
"""Corner margins the driver practises with, boldest first (see plan)."""


class PursuitController:
    """Drives N cars on one track. ``act(x, y, angle, speed) -> (N, 2)`` steer, throttle.

    corner_margin: how much faster than the centre line's curvature allows the plan takes
    a bend (the car cuts inside it). None: practise first, as a driver who knows the track
    would: race the track alone with each of MARGINS, boldest first, and keep the first
    that stays clear of the walls for the whole episode.
    """

    def __init__(self, track, params: CarParams | None = None, *,
                 corner_margin: float | None = None,
                 look_ahead: tuple[float, float] = (80.0, 6.0), ticks: int = 1200) -> None:
        self.params = params or CarParams()
        self.look_ahead = look_ahead  # px: base + factor * speed
        if corner_margin is None:
            corner_margin = practise(track, self.params, look_ahead, ticks)
        self.corner_margin = corner_margin
        self.points, self.speed_plan = plan(track.centerline, self.params, corner_margin)

    def act(self, x: np.ndarray, y: np.ndarray, angle: np.ndarray,
            speed: np.ndarray) -> np.ndarray:
        """Actions (N, 2) for cars at x, y (N,) px, facing angle (N,) deg, at speed (N,)."""
        p = self.params
        q = len(self.points)
        dx = self.points[None, :, 0] - x[:, None]
        dy = self.points[None, :, 1] - y[:, None]
        d2 = dx * dx + dy * dy
        here = d2.argmin(axis=1)
        ahead = np.rint(self.look_ahead[0] / STEP + self.look_ahead[1] * speed / STEP)
        target = self.points[(here + ahead.astype(np.int64)) % q]
        bearing = np.degrees(np.arctan2(target[:, 1] - y, target[:, 0] - x))
        error = (bearing - angle + 180.0) % 360.0 - 180.0
        steer = np.clip(error / p.rotation_speed, -1.0, 1.0)
        # The plan one tick ahead: the throttle that lands exactly on it, when it can.
        limit = self.speed_plan[(here + np.rint(speed / STEP).astype(np.int64) + 1) % q]
        throttle = np.clip((limit / p.friction - speed) / p.acceleration, 0.0, 1.0)
        return np.stack([steer, throttle], axis=1)

    def act_world(self, world) -> np.ndarray:
        """Actions (N, 2) for the cars of a World."""
        return self.act(world.x, world.y, world.angle, world.speed)


class PursuitFleet:
    """The controllers of several tracks driving the cars of a World over them in one call:
    car i follows the plan of its track, ``track_index[i]``, and gets exactly the actions
    that controller gives it alone (the plans padded to one length with far-away points)."""

    FAR = 1.0e12
    """Where the padding points lie (px): never the nearest point of a plan."""

    def __init__(self, controllers: list[PursuitController]) -> None:
        first = controllers[0]
        if any((c.params, c.look_ahead) != (first.params, first.look_ahead)
               for c in controllers):
            raise ValueError("a fleet's controllers must share car params and look-ahead")
        self.params, self.look_ahead = first.params, first.look_ahead
        self.sizes = np.array([len(c.points) for c in controllers])  # (T,) Q of each plan
        self.points = np.full((len(controllers), self.sizes.max(), 2), self.FAR)
        self.speed_plan = np.zeros((len(controllers), self.sizes.max()))
        for t, c in enumerate(controllers):
            self.points[t, :self.sizes[t]] = c.points
            self.speed_plan[t, :self.sizes[t]] = c.speed_plan

    def act(self, x: np.ndarray, y: np.ndarray, angle: np.ndarray, speed: np.ndarray,
            track_index: np.ndarray) -> np.ndarray:
        """Actions (N, 2), as PursuitController.act for each car on its own track."""
        p = self.params
        q = self.sizes[track_index]
        points = self.points[track_index]  # (N, Q, 2)
        dx = points[:, :, 0] - x[:, None]
        dy = points[:, :, 1] - y[:, None]
        d2 = dx * dx + dy * dy
        here = d2.argmin(axis=1)
        ahead = np.rint(self.look_ahead[0] / STEP + self.look_ahead[1] * speed / STEP)
        target = self.points[track_index, (here + ahead.astype(np.int64)) % q]
        bearing = np.degrees(np.arctan2(target[:, 1] - y, target[:, 0] - x))
        error = (bearing - angle + 180.0) % 360.0 - 180.0
        steer = np.clip(error / p.rotation_speed, -1.0, 1.0)
        plan = (here + np.rint(speed / STEP).astype(np.int64) + 1) % q
        limit = self.speed_plan[track_index, plan]
        throttle = np.clip((limit / p.friction - speed) / p.acceleration, 0.0, 1.0)
        return np.stack([steer, throttle], axis=1)

    def act_world(self, world) -> np.ndarray:
        """Actions (N, 2) for the cars of a World over several tracks."""
        return self.act(world.x, world.y, world.angle, world.speed, world.track_index)


class PursuitBrain(Brain):
    """The pursuit controller as a brain: it reads the world's state, not the sensors, so it
    plans afresh on each track it starts on; on a World over several tracks it plans each
    of them and drives every car in one call (PursuitFleet)."""

    def __init__(self, n_cars: int = 1, params: CarParams | None = None) -> None:
        self.n_cars = n_cars
        self.params = params or CarParams()
        self._controller: PursuitController | PursuitFleet | None = None
        self._tracks: list = []
        self._plans: dict[int, tuple[object, PursuitController]] = {}  # id(track) -> plan
        self._world = None

    def start(self, world) -> None:
        # A world is reused from race to race: compare tracks, not worlds.
        tracks = list(world.tracks)  # a World's T, or a TrackView's one
        if (self._controller is None or len(tracks) != len(self._tracks)
                or any(a is not b for a, b in zip(tracks, self._tracks, strict=True))):
            plans = {}
            for track in tracks:
                known = self._plans.get(id(track))
                if id(track) not in plans:
                    plans[id(track)] = (track, known[1] if known and known[0] is track
                                        else PursuitController(track, self.params))
            controllers = [plans[id(track)][1] for track in tracks]
            self._controller = controllers[0] if len(plans) == 1 else PursuitFleet(controllers)
            self._plans, self._tracks = plans, tracks
        self._world = world

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self._controller.act_world(self._world)


def practise(track, params: CarParams, look_ahead: tuple[float, float], ticks: int) -> float:
    """The boldest of MARGINS that drives the track for ``ticks`` without a crash."""
    from racer.world import World

    for margin in MARGINS:
        world = World(track, 1, params, max_ticks=ticks)
        driver = PursuitController(track, params, corner_margin=margin, look_ahead=look_ahead)
        while not world.step(driver.act_world(world)).done:
            pass
        if world.alive[0]:
            return margin
    return MARGINS[-1]


def plan(centerline: np.ndarray, params: CarParams,
         corner_margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample the closed centre line every STEP px; returns points (Q, 2) and the
    planned speed (Q,) px/tick at each point."""
    closed = np.vstack([centerline, centerline[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    q = max(8, int(s[-1] // STEP))
    t = np.arange(q) * (s[-1] / q)
    points = np.stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])], axis=1)

    delta = np.roll(points, -1, axis=0) - points
    heading = np.degrees(np.arctan2(delta[:, 1], delta[:, 0]))
    turn = (np.roll(heading, -1) - heading + 180.0) % 360.0 - 180.0
    # Curvature over a window of a few samples, and the worst of it nearby: the car cannot
    # follow a polyline's kinks exactly, and this keeps it off the inner walls.
    window = 5
    kernel = np.ones(window) / (window * s[-1] / q)
    curvature = np.abs(np.convolve(np.concatenate([turn[-window:], turn, turn[:window]]),
                                   kernel, mode="same")[window:-window]) * DEG
    spread = np.max([np.roll(curvature, k) for k in range(-window, window + 1)], axis=0)

    omega = params.rotation_speed * DEG
    top = min(params.max_speed, params.top_speed / params.friction) * params.friction
    limit = np.minimum(top, corner_margin * omega / np.maximum(spread, 1e-9))
    # Coasting loses (1 - friction) px/tick of speed per px: plan backwards round the loop
    # (twice, for the wrap) so that every bend can be reached at its limit.
    drop = (1.0 - params.friction) * (s[-1] / q)
    twice = np.concatenate([limit, limit])
    ramp = drop * np.arange(2 * q)
    allowed = np.minimum.accumulate((twice + ramp)[::-1])[::-1] - ramp
    speed_plan = np.maximum(allowed[:q], 0.5)
    return points, speed_plan
