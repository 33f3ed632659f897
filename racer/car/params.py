"""The car's numbers: dynamics, body, sensors and scoring, as the paper's game has them.

Units: px, ticks (1 tick = 0.025 s), degrees counter-clockwise from +x, y up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import astuple, dataclass, fields

import numpy as np

from racer.errors import ConfigError

CAR_RADIUS = 30.0
"""A car whose centre comes closer than this to a wall has crashed (px)."""

CHECKPOINT_RADIUS = 120.0
"""The next checkpoint counts once the car's centre is closer than this to it (px)."""

RAY_ENDS = np.array(
    [(25.0, 140.0), (190.0, 100.0), (300.0, 0.0), (190.0, -100.0), (25.0, -140.0)]
)
"""The 5 ray ends in the car's frame as (forward, left) px, ordered left to right as the
driver sees them; the original game's order and signs, so its saved networks drive here."""

RAY_LENGTHS = np.hypot(RAY_ENDS[:, 0], RAY_ENDS[:, 1])
MAX_RAY_LENGTH = float(RAY_LENGTHS.max())
N_RAYS = len(RAY_ENDS)
OBS_SIZE = N_RAYS + 1
"""Observation: the 5 readings in [0, 1] and speed / max_speed."""

ACCELERATION, FRICTION, MAX_SPEED, ROTATION_SPEED = range(4)
"""Rows of the (4, N) parameter array that the ticks read (``params[MAX_SPEED, i]``), in the
order of CarParams' fields: one definition for the numba tick, the numpy tick and files."""


@dataclass(frozen=True)
class CarParams:
    """Dynamics of one car; per tick:
    ``speed = min(speed + acceleration * throttle, max_speed) * friction``,
    ``angle += rotation_speed * steer``, then move ``speed`` px along ``angle``.
    """

    acceleration: float = 1.0
    """Speed gained per tick at full throttle, before friction (px/tick per tick)."""
    friction: float = 0.95
    """Share of the speed kept each tick, in (0, 1)."""
    max_speed: float = 30.0
    """Cap on the speed before friction (px/tick)."""
    rotation_speed: float = 4.0
    """Turn per tick at full steer (degrees)."""

    def __post_init__(self) -> None:
        limits = {
            "acceleration": (0.0, 2 * CAR_RADIUS),
            "friction": (0.0, 1.0),
            "max_speed": (0.0, 2 * CAR_RADIUS),
            "rotation_speed": (0.0, 180.0),
        }
        for name, (lo, hi) in limits.items():
            value = getattr(self, name)
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if not number or not math.isfinite(value) or not lo < value <= hi:
                # A step longer than the car's diameter could jump a wall unseen.
                raise ConfigError(f"car: {name} = {value!r}; allowed: a number in ({lo}, {hi}]")
        if self.friction >= 1.0:
            raise ConfigError(f"car: friction = {self.friction!r}; allowed: a number in (0, 1)")

    @property
    def top_speed(self) -> float:
        """The fixed point of the speed at full throttle (px/tick): 19 with the defaults."""
        return min(self.friction * self.acceleration / (1 - self.friction),
                   self.max_speed * self.friction)

    def as_array(self) -> np.ndarray:
        """(4,) float64 in the rows' order: ACCELERATION, FRICTION, MAX_SPEED, ROTATION_SPEED."""
        return np.array(astuple(self), dtype=np.float64)

    def as_dict(self) -> dict[str, float]:
        """The car as a table of names, as model files store it."""
        return {name: float(value) for name, value in zip(NAMES, astuple(self), strict=True)}

    @classmethod
    def from_dict(cls, data: Mapping[str, object], source: str = "car") -> CarParams:
        """The car of a table of names (missing names take the paper's values); ConfigError
        naming source and key for an unknown name or a value out of range."""
        unknown = sorted(set(data) - set(NAMES))
        if unknown:
            raise ConfigError(
                f"{source}: unknown key {unknown[0]!r}; allowed: {', '.join(NAMES)}"
            )
        return cls(**{k: float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                      for k, v in data.items()})


NAMES: tuple[str, ...] = tuple(f.name for f in fields(CarParams))
"""The parameters' names, in the rows' order."""


def params_array(params: CarParams | Sequence[CarParams] | None, n: int) -> np.ndarray:
    """(4, N) float64 C-contiguous: one column of the parameters per car (rows as NAMES)."""
    if params is None:
        params = CarParams()
    if isinstance(params, CarParams):
        return np.ascontiguousarray(np.repeat(params.as_array()[:, None], n, axis=1))
    if len(params) != n:
        raise ValueError(f"{len(params)} car params for {n} cars")
    return np.ascontiguousarray(np.array([p.as_array() for p in params]).T)


def car_table(stored: object) -> dict[str, object]:
    """The car of a model file as a table of names: a mapping (model.pt), a numpy record
    with one field per name (model.npz), or, in files written before the table, the 4
    numbers in NAMES order. ValueError for anything else."""
    if isinstance(stored, Mapping):
        return dict(stored)
    if isinstance(stored, np.ndarray) and stored.dtype.names is not None:
        return {name: float(stored[name]) for name in stored.dtype.names}
    values = list(np.asarray(stored, dtype=np.float64).ravel())
    if len(values) != len(NAMES):
        raise ValueError(f"{len(values)} car numbers; expected {len(NAMES)}: {', '.join(NAMES)}")
    return dict(zip(NAMES, values, strict=True))


def car_record(params: CarParams) -> np.ndarray:
    """The car as a numpy record, one float64 field per name, for .npz files."""
    return np.array(astuple(params), dtype=[(name, np.float64) for name in NAMES])
