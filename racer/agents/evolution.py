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

from racer.agents.base import MISSING, Brain, saved_count, saved_floats
from racer.agents.mlp import MLPPopulation, genome_size
from racer.agents.models import NETWORK_FILE, save_network
from racer.agents.network import NetworkBrain
from racer.car.params import CarParams
from racer.car.score import rank
from racer.config import EvolutionConfig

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


def sources(p: int, size: int, elitism: bool) -> np.ndarray:
    """Which of p parents (best first) each of breed's ``size`` children copies, (size,):
    with elitism the parents themselves first, then parent k mod p for the k-th mutant."""
    kept = np.arange(p) if elitism else np.arange(0)
    return np.concatenate([kept, np.arange(size - len(kept)) % p])


def breed(parents: np.ndarray, size: int, config: EvolutionConfig,
          rng: np.random.Generator) -> np.ndarray:
    """The next generation (size, P) from parents (p, P), best first: child k is a mutated
    copy of parent k mod p; with elitism the parents come first, unmutated (``sources``)."""
    rows = sources(len(parents), size, config.elitism)
    keep = len(parents) if config.elitism else 0
    return np.concatenate([parents[rows[:keep]], mutate(parents[rows[keep:]], config, rng)])


class Evolution(Brain):
    """A population of ``config.population`` networks that evolves after every generation.

    Its rounds can race at once (``parallel_rounds``): ``act`` then takes the cars of k
    rounds, (k * population, 6), round r's in rows r * population .. (r + 1) * population,
    every network driving one car on each track, and ``finish`` is called once per round,
    in order, as when the rounds race one after another: the same fitness, bit for bit."""

    extra_columns = ()
    model_file = NETWORK_FILE
    parallel_rounds = True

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
        # Lineage, for the window's network panel (read only; not part of the saved state):
        self.parents = np.zeros((self.n_cars, 0), dtype=np.int64)
        """(N, k): each car's parents, indices into the previous generation (k = 1: a child
        is a mutated copy of one parent; k = 0 for the first generation and after a resume)."""
        self.kept = np.zeros(self.n_cars, dtype=bool)
        """(N,): the car is its parent kept unmutated (elitism)."""
        self.parent_fitness = np.zeros(0)
        """(N,) of the previous generation: each car's fitness (checkpoints, all rounds)."""
        self._world = None

    def start(self, world) -> None:
        self._world = world

    def act(self, obs: np.ndarray) -> np.ndarray:
        # Crashed cars do not move: their networks are not run (their rows get zeros).
        world = self._world
        live = world.alive if world is not None and world.n_cars == len(obs) else None
        if len(obs) == self.n_cars:
            return self.population.act(obs, live)
        return self._tiles(len(obs) // self.n_cars).act(obs, live)

    def _tiles(self, k: int) -> MLPPopulation:
        """The population repeated k times, one copy per round raced at once (parallel
        rounds), kept until the population changes."""
        tiled = getattr(self, "_tiled", None)
        if tiled is None or tiled[0] is not self.population or tiled[1] != k:
            p = self.population
            tiled = (p, k, MLPPopulation(np.tile(p.genomes, (k, 1)), p.shape, p.biases,
                                         p.hidden))
            self._tiled = tiled
        return tiled[2]

    def fitness_so_far(self) -> np.ndarray:
        """(N,) each car's fitness in this generation so far: checkpoints of the rounds
        finished and of the one racing now."""
        racing = self._world.score if self._world is not None else 0.0
        return self._score + racing

    def finish(self, world) -> dict[str, float] | None:
        self._score += world.score
        self._distance += world.next_checkpoint_distance
        self._rounds += 1
        self._world = None  # counted in _score now
        if self._rounds < self.rounds:
            return None
        order = rank(self._score, self._distance)
        c = self.config
        self.parents = order[sources(c.parents, c.population, c.elitism)][:, None]
        self.kept = np.arange(c.population) < (c.parents if c.elitism else 0)
        self.parent_fitness = self._score.copy()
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
        shape = (self.config.population, genome_size(self.config.shape, self.config.biases))
        genomes = state.get("genomes", MISSING)
        if isinstance(genomes, np.ndarray) and genomes.shape != shape:
            raise ValueError(f"genomes has shape {genomes.shape}: the saved population does "
                             f"not fit the run's configuration; allowed: shape {shape}")
        genomes = saved_floats(genomes, "genomes", shape, np.float64)
        generation = saved_count(state.get("index", MISSING), "index")
        self.population = MLPPopulation(genomes, self.config.shape, self.config.biases,
                                        self.config.hidden)
        self.generation = generation
        self.parents = np.zeros((self.n_cars, 0), dtype=np.int64)  # not saved: unknown
        self.kept[:] = False
        self.parent_fitness = np.zeros(0)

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
