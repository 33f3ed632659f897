"""Neuroevolution as the paper runs it: a population of small networks, one car each;
after every generation the best 3 cars become the parents, and the next generation is
mutated copies of them, taken in turn (no parent survives unless elitism is on); every
weight of a child moves by U(-0.3, 0.3) (mutation rate 0.6).

Randomness: the first population comes from ``default_rng([seed, INIT])`` and the
mutations after generation g from ``default_rng([seed, g, BREED])``; nothing else is
random, so a run resumed from its saved population continues exactly as it would have.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from racer.agents.base import Brain
from racer.agents.mlp import MLPPopulation, genome_size
from racer.agents.models import NETWORK_FILE, save_network
from racer.agents.network import NetworkBrain
from racer.car.params import CarParams
from racer.config import EvolutionConfig
from racer.world import rank

INIT, BREED = 0xE0, 0xE1


def mutate(genomes: np.ndarray, config: EvolutionConfig, rng: np.random.Generator) -> np.ndarray:
    """Mutated copies of genomes (n, P): each weight, with chance mutation_share, moves by
    U(-rate / 2, rate / 2) ("uniform", the original game's step) or by N(0, rate / sqrt(12))
    ("gaussian", the same variance)."""
    rate = config.mutation_rate
    if config.mutation == "gaussian":
        step = rng.normal(0.0, rate / math.sqrt(12.0), genomes.shape)
    else:
        step = (rng.random(genomes.shape) - 0.5) * rate
    if config.mutation_share < 1.0:
        step *= rng.random(genomes.shape) < config.mutation_share
    return genomes + step


def breed(parents: np.ndarray, size: int, config: EvolutionConfig,
          rng: np.random.Generator) -> np.ndarray:
    """The next generation (size, P) from parents (p, P), best first: child k is a mutated
    copy of parent k mod p; with elitism the parents come first, unmutated."""
    keep = parents if config.elitism else parents[:0]
    children = parents[np.arange(size - len(keep)) % len(parents)]
    return np.concatenate([keep, mutate(children, config, rng)])


class Evolution(Brain):
    """A population of ``config.population`` networks that evolves after every generation."""

    extra_columns = ()
    model_file = NETWORK_FILE

    def __init__(self, config: EvolutionConfig, seed: int = 0,
                 params: CarParams | None = None) -> None:
        self.config = config
        self.seed = seed
        self.params = params or CarParams()
        self.generation = 0
        self.population = MLPPopulation.random(np.random.default_rng([seed, INIT]),
                                               config.population, config.shape,
                                               config.init_scale, config.biases, config.hidden)
        self.n_cars = config.population
        self.best: MLPPopulation | None = None
        """The best network of the last finished generation."""
        self._score = np.zeros(self.n_cars)
        self._distance = np.zeros(self.n_cars)
        self._rounds = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.population.act(obs)

    def finish(self, world) -> dict[str, float] | None:
        self._score += world.score
        self._distance += world.next_checkpoint_distance
        self._rounds += 1
        if self._rounds < self.rounds:
            return None
        order = rank(self._score, self._distance)
        self._score[:], self._distance[:], self._rounds = 0, 0, 0
        parents = self.population.genomes[order[: self.config.parents]]
        self.best = self.population.subset(order[:1])
        rng = np.random.default_rng([self.seed, self.generation, BREED])
        self.population = MLPPopulation(breed(parents, self.config.population, self.config, rng),
                                        self.config.shape, self.config.biases, self.config.hidden)
        self.generation += 1
        return {}

    def state(self) -> dict[str, np.ndarray]:
        """What a resumed run needs: the population about to race, and its index."""
        return {"index": np.array(self.generation), "genomes": self.population.genomes}

    def load_state(self, state: dict[str, np.ndarray], model: Path | None) -> None:
        """The population and generation of a saved state (the model file is not needed)."""
        genomes = state.get("genomes")
        if genomes is None or genomes.shape != (self.config.population,
                                                 genome_size(self.config.shape,
                                                             self.config.biases)):
            raise ValueError("the saved population does not fit the run's configuration")
        self.population = MLPPopulation(genomes, self.config.shape, self.config.biases,
                                        self.config.hidden)
        self.generation = int(state["index"])

    @property
    def can_save(self) -> bool:
        return self.best is not None

    def driver(self) -> Brain | None:
        """The best network of the last finished generation: model.npz."""
        return None if self.best is None else NetworkBrain(self.best, self.params)

    @property
    def rounds(self) -> int:
        return self.config.tracks_per_generation

    def save(self, path: str | Path) -> None:
        """The best network of the last generation, as model.npz."""
        if self.best is None:
            raise ValueError("no generation has finished yet")
        save_network(path, self.best, self.generation, self.params)
