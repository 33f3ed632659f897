"""A saved network driving: one network for ``n_cars`` cars, or a population, one car each.
It does not learn; ``racer eval`` and the window's "watch" drive with it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from racer.agents.base import Brain
from racer.agents.mlp import MLPPopulation
from racer.agents.models import NETWORK_FILE, save_network
from racer.car.params import CarParams


class NetworkBrain(Brain):
    """Networks (MLPPopulation) driving their cars, the car dynamics they were trained on."""

    model_file = NETWORK_FILE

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
        save_network(path, self.networks, 0, self.params)
