"""What RaceVectorEnv computes for all its sub-envs at once, as N RaceEnvs would one by one:
the progress reward's centre lines (one per sub-env's track), each step's rewards, ends
and infos, and the infos batched the way gymnasium's ``VectorEnv._add_info`` batches N
RaceEnv infos (the same keys, dtypes and ``_key`` masks).

A step's numbers are written in one compiled pass (numba, as racer.car.fast; RACER_NO_NUMBA
turns it off) into three fresh blocks, ints, floats and flags (``new_rows``), whose rows are
the arrays the step returns: ``KERNELS`` is that pass, ``NUMBA`` or its numpy twin ``NUMPY``
(the tests hold the two equal)."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from racer.car.fast import CACHE, njit
from racer.reward import (
    REWARDS,
    SAFE_READING,
    SPEED_BONUS,
    SPEED_STEPS,
    USEFUL_SPEED,
    CentreLine,
    shaped_reward,
)

FAR = 1.0e12
"""Where padding points lie (px): never the nearest point of a centre line."""

SCORE, GAINED, TICK, LAP, CHECKPOINT, PER_LAP = range(6)
"""Rows of a step's ints block (int64)."""
REWARD, PROGRESS, X, Y, ANGLE, SPEED = range(6)
"""Rows of a step's floats block (float64): the rewards, then infos."""
TERMINATED, TRUNCATED, CRASHED, FINISHED, MASKS = range(5)
"""Rows of a step's flags block (bool): rows MASKS on are the infos' 14 ``_key`` masks."""
INFO_KEYS = ("score", "gained", "tick", "lap", "lap_finished", "checkpoint",
             "checkpoints_per_lap", "progress", "crashed", "x", "y", "angle", "speed",
             "track_seed")
K, BEGUN = range(2)
"""Rows of the vector env's (2, N) int64 per sub-env numbers: the checkpoints of its track
and the World tick at which it was last put on the start."""
NEXT_STEP, SAME_STEP, DISABLED = range(3)
"""Autoreset modes as the step pass takes them."""
PAPER, PROGRESS_REWARD, CHECKPOINTS = (REWARDS.index(k) for k in ("paper", "progress",
                                                                 "checkpoints"))
# numpy compares float32 readings with a Python float in float32: these are those float32
# thresholds, exactly, as float64.
_SAFE = float(np.float32(SAFE_READING))
_USEFUL = float(np.float32(USEFUL_SPEED))
_STEPS = np.ascontiguousarray(SPEED_STEPS, dtype=np.float64)
_BONUS = np.ascontiguousarray(SPEED_BONUS, dtype=np.float64)


def new_rows(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fresh (uninitialised) ints, floats and flags blocks of one step of n sub-envs."""
    return (np.empty((6, n), dtype=np.int64), np.empty((6, n)),
            np.empty((MASKS + len(INFO_KEYS), n), dtype=bool))


# ------------------------------------------------------------------ the compiled step pass


def car_reward(kind, obs, i, gained, crashed, progress, crash_penalty, top_speed):
    """racer.reward.shaped_reward of car i alone (kind: its index in REWARDS), as float64
    of the float32 it returns."""
    if kind == PAPER:
        speed = obs[i, 5]
        good = speed > _USEFUL
        for r in range(5):
            good = good and obs[i, r] > _SAFE
        steps = 0
        for step in _STEPS:  # searchsorted(side="right"): the steps at or below the speed
            steps += step <= speed
        reward = (5.0 if good else -0.5) + _BONUS[steps]
    elif kind == PROGRESS_REWARD:
        reward = progress / top_speed - crash_penalty * crashed
    else:
        reward = gained - crash_penalty * crashed
    return float(np.float32(reward))


def _info(i, gained, ticks, alive, score, x, y, angle, speed, k, ints, floats, flags):
    """Column i of the info rows (car_infos' numbers); whether the car finished a lap."""
    s = score[i]
    done = max(s - 1, 0)
    lap = done // k
    in_lap = done - lap * k  # done % k, and s % k from it: one division, not three
    finished = gained > 0 and lap > max(done - gained, 0) // k
    ints[SCORE, i], ints[GAINED, i], ints[TICK, i], ints[LAP, i] = s, gained, ticks, lap
    ints[CHECKPOINT, i] = 0 if s == 0 or in_lap + 1 == k else in_lap + 1
    ints[PER_LAP, i] = k
    floats[PROGRESS, i] = in_lap / k
    floats[X, i], floats[Y, i], floats[ANGLE, i], floats[SPEED, i] = x[i], y[i], angle[i], speed[i]
    flags[CRASHED, i], flags[FINISHED, i] = not alive[i], finished
    return finished


def _first_bad_row(actions):
    """The first row of actions (N, 2) with a NaN or an infinity; -1 if none."""
    for i in range(actions.shape[0]):
        if not (math.isfinite(actions[i, 0]) and math.isfinite(actions[i, 1])):
            return i
    return -1


def _step_rows(gained, crashed, obs, alive, score, x, y, angle, speed, tick, env, ended,
               progress, mode, kind, max_ticks, crash_penalty, top_speed, restart, ints,
               floats, flags):
    """One step's rewards, ends and infos of every sub-env after the World's tick (its
    gained, crashed, obs; ``progress``: the centre-line px gained, for that reward), as
    RaceVectorEnv.step has them before any reset. ``ended``: the sub-envs that ended last
    step (NEXT_STEP resets them now and throws their tick away), then those that ended now
    (SAME_STEP leaves it: it resets them at once). Lists the sub-envs to reset now in
    ``restart``; returns how many those are, how many ended, how many closed a lap."""
    restarts = ended_now = finished = 0
    for i in range(gained.shape[0]):
        ticks = tick - env[BEGUN, i]
        term = crashed[i]
        trunc = ticks >= max_ticks and not term
        reward = car_reward(kind, obs, i, gained[i], crashed[i], progress[i], crash_penalty,
                            top_speed)
        if mode == NEXT_STEP and ended[i]:
            reward, term, trunc = 0.0, False, False
            restart[restarts] = i
            restarts += 1
        elif mode == SAME_STEP and (term or trunc):
            restart[restarts] = i
            restarts += 1
        if mode != SAME_STEP:
            ended[i] = term or trunc
        ended_now += term or trunc
        floats[REWARD, i], flags[TERMINATED, i], flags[TRUNCATED, i] = reward, term, trunc
        finished += _info(i, gained[i], ticks, alive, score, x, y, angle, speed, env[K, i],
                          ints, floats, flags)
    flags[MASKS:] = True
    return restarts, ended_now, finished


def _restart_rows(cars, tick, alive, score, x, y, angle, speed, env, ints, floats, flags):
    """The info columns of the sub-envs ``cars`` just reset (gained 0, as a reset's), after
    step_rows."""
    for i in cars:
        _info(i, 0, tick - env[BEGUN, i], alive, score, x, y, angle, speed, env[K, i], ints,
              floats, flags)


def _line_position(start, delta, length2, offset, count, i, x, y):
    """Px along line i (CentreLines' arrays) of the point nearest (x, y)."""
    best, nearest, at = np.inf, 0, 0.0
    for j in range(count[i]):  # the padding is never nearest
        wx, wy = x - start[i, j, 0], y - start[i, j, 1]
        u = min(max((wx * delta[i, j, 0] + wy * delta[i, j, 1]) / length2[i, j], 0.0), 1.0)
        dx, dy = wx - u * delta[i, j, 0], wy - u * delta[i, j, 1]
        distance2 = dx * dx + dy * dy
        if distance2 != distance2:  # NaN, a segment of length 0: numpy's argmin takes it
            return np.nan
        if distance2 < best:
            best, nearest, at = distance2, j, u
    return offset[i, nearest] + at * math.sqrt(length2[i, nearest])


def _line_positions(envs, start, delta, length2, offset, count, x, y, out):
    for j in range(envs.shape[0]):
        out[j] = _line_position(start, delta, length2, offset, count, envs[j], x[j], y[j])


def _line_steps(start, delta, length2, offset, count, lap, x, y, position, progress):
    for i in range(x.shape[0]):
        after = _line_position(start, delta, length2, offset, count, i, x[i], y[i])
        progress[i] = (after - position[i] + lap[i] / 2) % lap[i] - lap[i] / 2
        position[i] = after


# -------------------------------------------------------------------- its numpy twin


def _first_bad_row_numpy(actions):
    finite = np.isfinite(actions).all(axis=1)
    return -1 if finite.all() else int(np.argmin(finite))


def _step_rows_numpy(gained, crashed, obs, alive, score, x, y, angle, speed, tick, env, ended,
                     progress, mode, kind, max_ticks, crash_penalty, top_speed, restart, ints,
                     floats, flags):
    ticks = tick - env[BEGUN]
    rewards = shaped_reward(REWARDS[kind], obs, progress, gained, crashed, crash_penalty,
                            top_speed)
    terminated = crashed.copy()
    truncated = (ticks >= max_ticks) & ~terminated
    again = np.flatnonzero(terminated | truncated) if mode == SAME_STEP else restart[:0]
    if mode == NEXT_STEP:
        again = np.flatnonzero(ended)
        rewards[ended] = 0.0
        terminated[ended] = truncated[ended] = False
    if mode != SAME_STEP:
        ended[:] = terminated | truncated
    restart[:len(again)] = again
    floats[REWARD], flags[TERMINATED], flags[TRUNCATED] = rewards, terminated, truncated
    finished = _info_numpy(slice(None), gained, ticks, alive, score, x, y, angle, speed,
                           env[K], ints, floats, flags)
    flags[MASKS:] = True
    return len(again), int((terminated | truncated).sum()), finished


def _info_numpy(cars, gained, ticks, alive, score, x, y, angle, speed, k, ints, floats, flags):
    score = score[cars]
    done = np.maximum(score - 1, 0)
    lap = done // k
    finished = (gained > 0) & (lap > np.maximum(done - gained, 0) // k)
    for row, values in ((SCORE, score), (GAINED, gained), (TICK, ticks), (LAP, lap),
                        (CHECKPOINT, score % k), (PER_LAP, k)):
        ints[row, cars] = values
    for row, values in ((PROGRESS, (done % k) / k), (X, x[cars]), (Y, y[cars]),
                        (ANGLE, angle[cars]), (SPEED, speed[cars])):
        floats[row, cars] = values
    flags[CRASHED, cars], flags[FINISHED, cars] = ~alive[cars], finished
    return int(np.count_nonzero(finished))


def _restart_rows_numpy(cars, tick, alive, score, x, y, angle, speed, env, ints, floats,
                        flags):
    _info_numpy(cars, 0, tick - env[BEGUN, cars], alive, score, x, y, angle, speed,
                env[K, cars], ints, floats, flags)


def _line_positions_numpy(envs, start, delta, length2, offset, count, x, y, out):
    start, delta, length2 = start[envs], delta[envs], length2[envs]
    wx = x[:, None] - start[:, :, 0]
    wy = y[:, None] - start[:, :, 1]
    u = np.clip((wx * delta[:, :, 0] + wy * delta[:, :, 1]) / length2, 0.0, 1.0)
    dx, dy = wx - u * delta[:, :, 0], wy - u * delta[:, :, 1]
    nearest = (dx * dx + dy * dy).argmin(axis=1)
    rows = np.arange(len(envs))
    out[:] = offset[envs, nearest] + u[rows, nearest] * np.sqrt(length2[rows, nearest])


def _line_steps_numpy(start, delta, length2, offset, count, lap, x, y, position, progress):
    after = np.empty(len(x))
    _line_positions_numpy(np.arange(len(x)), start, delta, length2, offset, count, x, y, after)
    progress[:] = (after - position + lap / 2) % lap - lap / 2
    position[:] = after


class Kernels(NamedTuple):
    """The step pass: compiled (NUMBA) or in numpy (NUMPY), the same numbers."""

    first_bad_row: Any
    step_rows: Any
    restart_rows: Any
    line_positions: Any
    line_steps: Any


NUMPY = Kernels(_first_bad_row_numpy, _step_rows_numpy, _restart_rows_numpy,
                _line_positions_numpy, _line_steps_numpy)
if njit is not None:
    # error_model: divisions as numpy's (a 0 / 0 is NaN, not ZeroDivisionError)
    _compile = njit(cache=CACHE, nogil=True, error_model="numpy")
    car_reward = _compile(car_reward)
    _info = _compile(_info)
    _line_position = _compile(_line_position)
    NUMBA: Kernels | None = Kernels(*(_compile(f) for f in (
        _first_bad_row, _step_rows, _restart_rows, _line_positions, _line_steps)))
else:  # pragma: no cover - the numpy twin serves
    NUMBA = None
KERNELS = NUMBA or NUMPY
"""What RaceVectorEnv (at its construction) and CentreLines use."""


class CentreLines:
    """The centre lines of N sub-envs' tracks, padded to one length: ``position`` and
    ``gained`` of each sub-env's car, exactly as its own ``racer.reward.CentreLine``."""

    def __init__(self, n: int, kernels: Kernels | None = None) -> None:
        self._kernels = kernels or KERNELS
        self._lines: list[CentreLine | None] = [None] * n
        self._tracks: list[Any] = [None] * n
        self.count = np.zeros(n, dtype=np.int64)  # (N,) points of each line, the rest padding
        self._alloc(1)

    def _alloc(self, q: int) -> None:
        n = len(self._lines)
        self.start = np.full((n, q, 2), FAR)
        self.delta = np.zeros((n, q, 2))
        self.delta[:, :, 0] = 1.0
        self.length2 = np.ones((n, q))
        self.offset = np.zeros((n, q))
        self.lap = np.ones(n)
        for i, line in enumerate(self._lines):
            if line is not None:
                self._write(i, line)

    def _write(self, i: int, line: CentreLine) -> None:
        q = len(line.start)
        self.start[i] = FAR
        self.delta[i] = (1.0, 0.0)
        self.length2[i] = 1.0
        self.offset[i] = 0.0
        self.start[i, :q], self.delta[i, :q] = line.start, line.delta
        self.length2[i, :q], self.offset[i, :q], self.lap[i] = line.length2, line.offset, line.lap
        self.count[i] = q

    def set(self, i: int, track) -> None:
        """Sub-env i races ``track`` from now on."""
        if self._tracks[i] is track:
            return
        line = CentreLine(track.centerline)
        self._lines[i], self._tracks[i] = line, track
        if len(line.start) > self.start.shape[1]:
            self._alloc(len(line.start))
        else:
            self._write(i, line)

    def position(self, envs: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(m,) px along its line of the car of each sub-env in ``envs``, at x, y (m,)."""
        out = np.empty(len(envs))
        self._kernels.line_positions(np.asarray(envs, dtype=np.int64), self.start, self.delta,
                                     self.length2, self.offset, self.count,
                                     np.ascontiguousarray(x, dtype=np.float64),
                                     np.ascontiguousarray(y, dtype=np.float64), out)
        return out

    def gained(self, envs: np.ndarray, before: np.ndarray, after: np.ndarray) -> np.ndarray:
        """(m,) px moved forward along each line, across its start line too."""
        lap = self.lap[envs]
        return (after - before + lap / 2) % lap - lap / 2

    def step(self, x: np.ndarray, y: np.ndarray, position: np.ndarray,
             progress: np.ndarray) -> None:
        """Every sub-env's car now at x, y (N,), last at ``position`` along its line: its
        ``gained`` into ``progress`` and its new position into ``position``."""
        self._kernels.line_steps(self.start, self.delta, self.length2, self.offset,
                                 self.count, self.lap, x, y, position, progress)


def car_infos(world, envs: np.ndarray | None, gained: np.ndarray, ticks: np.ndarray,
              seeds: np.ndarray) -> dict[str, np.ndarray]:
    """RaceEnv's info of the car of each sub-env in ``envs`` (None: every one; sub-env i
    races car i of ``world``, alone on its track), from this tick's ``gained`` and the
    sub-envs' ``ticks`` and track ``seeds`` (all (m,)): (m,) arrays of
    ``racer.env.race.car_info``'s keys, in the dtypes gymnasium batches those Python
    values into (ints int64, floats float64, ``crashed`` bool; ``lap_finished``, a numpy
    bool in RaceEnv's info, an object array; ``track_seed`` int64, or object where a
    track has no seed)."""
    every = slice(None) if envs is None else envs
    score = world.score[every]
    k = world.checkpoint_count[every]
    done = np.maximum(score - 1, 0)  # checkpoints past the spawn's (racer.car.score.laps)
    lap = done // k
    finished = (gained > 0) & (lap > np.maximum(done - gained, 0) // k)
    return {
        "score": score, "gained": gained.astype(np.int64), "tick": ticks.astype(np.int64),
        "lap": lap, "lap_finished": _NUMPY_BOOLS[finished.view(np.uint8)],
        "checkpoint": score % k, "checkpoints_per_lap": k, "progress": (done % k) / k,
        "crashed": ~world.alive[every], "x": world.x[every], "y": world.y[every],
        "angle": world.angle[every], "speed": world.speed[every], "track_seed": seeds,
    }


_NUMPY_BOOLS = np.array([np.False_, np.True_], dtype=object)
"""lap_finished's values as RaceEnv gives them, numpy bools, indexed by False / True."""


def batched(infos: dict[str, np.ndarray], envs: np.ndarray | None, n: int,
            into: dict[str, Any] | None = None) -> dict[str, Any]:
    """The vector env's info dict of these sub-envs' infos ((m,) arrays for the sub-envs
    ``envs``; None: all n): each key an (n,) array, zeros (None for objects) where a
    sub-env gave none, and its ``_key`` mask; added to ``into`` (an info dict of the same
    step) if given."""
    out = {} if into is None else into
    every_one = np.ones(n, dtype=bool)
    for key, values in infos.items():
        array = out.get(key)
        if envs is None and array is None:  # every sub-env: the values are the array
            out[key], out[f"_{key}"] = values, every_one.copy()
            continue
        if array is None:
            array = (np.full(n, None, dtype=object) if values.dtype == object
                     else np.zeros(n, dtype=values.dtype))
        every = slice(None) if envs is None else envs
        array[every] = values
        mask = out.get(f"_{key}")
        if mask is None:
            mask = np.zeros(n, dtype=bool)
        mask[every] = True
        out[key], out[f"_{key}"] = array, mask
    return out


_FALSES: dict[int, np.ndarray] = {}
"""An (n,) object array of numpy False for each n seen: lap_finished when no lap closed."""


def step_infos(ints: np.ndarray, floats: np.ndarray, flags: np.ndarray, seeds: np.ndarray,
               finished: int) -> dict[str, Any]:
    """The info dict of a step of every sub-env from its rows (``new_rows``), as
    ``batched(car_infos(...), None, n)`` gives it: the rows themselves (one fresh block a
    step, so no step changes what an earlier one returned), lap_finished (``finished``:
    how many are True) and a copy of the track ``seeds``."""
    score, gained, tick, lap, checkpoint, per_lap = ints
    _, progress, x, y, angle, speed = floats
    (_, _, crashed, closed, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12,
     m13) = flags
    if finished:
        laps = _NUMPY_BOOLS[closed.view(np.uint8)]
    else:
        falses = _FALSES.get(len(closed))
        if falses is None:
            falses = _FALSES[len(closed)] = _NUMPY_BOOLS[np.zeros(len(closed), int)]
        laps = falses.copy()
    return {"score": score, "_score": m0, "gained": gained, "_gained": m1, "tick": tick,
            "_tick": m2, "lap": lap, "_lap": m3, "lap_finished": laps, "_lap_finished": m4,
            "checkpoint": checkpoint, "_checkpoint": m5, "checkpoints_per_lap": per_lap,
            "_checkpoints_per_lap": m6, "progress": progress, "_progress": m7,
            "crashed": crashed, "_crashed": m8, "x": x, "_x": m9, "y": y, "_y": m10,
            "angle": angle, "_angle": m11, "speed": speed, "_speed": m12,
            "track_seed": seeds.copy(), "_track_seed": m13}
