"""The numpy reference of the compiled tick (car/fast.py): the same tick, for N cars, a few
whole-array operations a step, short enough to check against the spec (DESIGN.md) by eye.

What World(backend="numpy") runs, what tests/test_backends.py holds the compiled tick to
(1e-9 px at every tick of full rollouts), and what runs where numba is missing
(RACER_NO_NUMBA=1). It computes the same numbers as fast.py by other means: its rays and
crash test scan every wall segment a WallGrid lists for the car's cell (car/sensors.py),
where the compiled tick walks a walkable road's quads (car/walk.py).

Arrays over cars, as World holds them: ``state`` (4, N) float64, rows x, y (px, y up),
angle (degrees counter-clockwise from +x, in [0, 360)) and speed (px a tick); ``alive``
(N,) bool; ``score`` (N,) int64 checkpoints reached, in order; ``params`` (4, N) float64,
rows ACCELERATION .. ROTATION_SPEED (car/params.py); ``track_index`` (N,) int64, each car's
track, an index into ``grids`` (one WallGrid a track); ``obs`` (N, 6) float32, the 5
readings in [0, 1], left to right, and speed / max_speed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from racer.car.fast import NEVER
from racer.car.params import CAR_RADIUS, CHECKPOINT_RADIUS, MAX_SPEED
from racer.car.physics import move_cars
from racer.car.sensors import read_sensors, wall_clearance
from racer.car.wallgrid import WallGrid


def tick(state: np.ndarray, alive: np.ndarray, score: np.ndarray, params: np.ndarray,
         actions: np.ndarray, track_index: np.ndarray, grids: Sequence[WallGrid],
         checkpoint_count: np.ndarray, checkpoint_base: np.ndarray,
         checkpoints: np.ndarray, obs: np.ndarray, gained: np.ndarray,
         crashed: np.ndarray) -> int:
    """One tick of every car, in place, as fast.tick: move (physics.move_cars), crash where
    closer than CAR_RADIUS to a wall (the car stops and stays out), score the next
    checkpoint where within CHECKPOINT_RADIUS of it, read the rays.

    actions (N, 2) float64: steer (clipped to [-1, 1]) and throttle (to [0, 1]).
    checkpoints (P, 2) px: every track's checkpoints; car i's K = checkpoint_count[i] of
    them begin at row checkpoint_base[i] (a TrackPack's), its next is ``score[i] % K``.
    gained (N,) int64 and crashed (N,) bool: written, this tick's checkpoints and crashes.
    Rows of cars dead before the tick keep their readings.

    Returns -(row + 1) for the first row of actions that is not finite (nothing changed
    then), else the number of cars alive after the tick."""
    finite = np.isfinite(actions).all(axis=1)
    if not finite.all():
        return -int(np.argmin(finite)) - 1
    x, y, angle, speed = state
    live = np.flatnonzero(alive)  # the cars that move this tick
    steer = np.clip(actions[:, 0], -1.0, 1.0)
    throttle = np.clip(actions[:, 1], 0.0, 1.0)
    move_cars(x, y, angle, speed, alive, steer, throttle, params)
    crashed[:] = False
    for t, cars in by_track(track_index, live):
        crashed[cars] = wall_clearance(grids[t], x[cars], y[cars]) < CAR_RADIUS
    alive &= ~crashed
    speed[crashed] = 0.0
    nxt = checkpoints[checkpoint_base + score % checkpoint_count]
    reached = alive & (np.hypot(nxt[:, 0] - x, nxt[:, 1] - y) < CHECKPOINT_RADIUS)
    score += reached
    gained[:] = reached
    for t, cars in by_track(track_index, live):
        obs[cars, :5] = read_sensors(grids[t], x[cars], y[cars], angle[cars])
    obs[live, 5] = speed[live] / params[MAX_SPEED, live]
    return int(alive.sum())


def sense(cars: np.ndarray, state: np.ndarray, params: np.ndarray, track_index: np.ndarray,
          grids: Sequence[WallGrid], obs: np.ndarray) -> None:
    """obs[cars] (``cars``: (n,) indices) where those cars stand, each on its own track, as
    fast.sense_cars: the 5 readings and speed / max_speed."""
    x, y, angle, speed = state
    for t, own in by_track(track_index, cars):
        obs[own, :5] = read_sensors(grids[t], x[own], y[own], angle[own])
    obs[cars, 5] = speed[cars] / params[MAX_SPEED, cars]


def track_ends(alive: np.ndarray, track_index: np.ndarray, started: np.ndarray, tick: int,
               max_ticks: int, ends: np.ndarray) -> tuple[int, int]:
    """Which tracks' races are over at World tick ``tick``, as fast.track_ends: ends (T,)
    bool, written, true where none of the track's cars is alive (alive (N,) bool) or
    ``max_ticks`` have passed since its reset (started (T,) int64, the tick of it). Returns
    (how many are over, the next tick at which one not over runs out of time, or NEVER)."""
    racing = np.zeros(len(ends), dtype=bool)
    racing[track_index[alive]] = True
    ends[:] = ~racing | (tick - started >= max_ticks)
    pending = started[~ends]
    return int(ends.sum()), int(pending.min()) + max_ticks if len(pending) else NEVER


def by_track(track_index: np.ndarray, cars: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """(track, the cars of ``cars`` on it, in order) for each track with any, ascending."""
    on = track_index[cars]
    if len(on) and on[0] == on[-1] and (on == on[0]).all():  # one track: no split
        return [(int(on[0]), cars)]
    return [(t, cars[on == t]) for t in np.unique(on).tolist()]
