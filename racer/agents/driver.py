"""Drivers that do not learn: a saved network, and the scripted pursuit driver, as brains."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racer.agents.base import Brain
from racer.agents.mlp import MLPPopulation
from racer.agents.pursuit import PursuitDriver
from racer.car.params import CarParams


class NetworkDriver(Brain):
    """One network driving ``n_cars`` cars (all the same), or a population, one car each."""

    name = "network"

    def __init__(self, networks: MLPPopulation, params: CarParams | None = None,
                 n_cars: int | None = None) -> None:
        if n_cars is not None and n_cars != len(networks):
            if len(networks) != 1:
                raise ValueError(f"{len(networks)} networks cannot drive {n_cars} cars")
            networks = networks.repeat(n_cars)
        self.networks = networks
        self.n_cars = len(networks)
        self.params = params or CarParams()

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.networks.act(obs)

    def save(self, path: str | Path) -> None:
        from racer.agents.models import save_network

        save_network(path, self.networks, 0, self.params)


class PursuitBrain(Brain):
    """The scripted reference driver (agents/pursuit.py): it reads the world's state, not
    the sensors, so it plans afresh on each track it starts on."""

    name = "pursuit"

    def __init__(self, n_cars: int = 1, params: CarParams | None = None) -> None:
        self.n_cars = n_cars
        self.params = params or CarParams()
        self._driver: PursuitDriver | None = None
        self._world = None

    def start(self, world) -> None:
        if self._driver is None or self._world is None or self._world.track is not world.track:
            self._driver = PursuitDriver(world.track, self.params)
        self._world = world

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self._driver.act_world(self._world)
