"""TD3 and DDPG as brains: N cars, one actor, each car its own exploration noise, every
car's transitions into one memory; the learner and its update: ``racer.agents.learner``.

Actions live in the actor's tanh space, a in [-1, 1]^2; the car gets steer = a0 and
throttle = (a1 + 1) / 2.

Resume: ``state()`` is the whole checkpoint, one dict that the run directory writes last and
atomically as state.npz: the episode about to run, the learner (weights, targets,
optimizers), every counter (transitions, which also places the warmup, the update credit)
and every random state (the brain's numpy generator, which the exploration noise draws from,
the learner's, which the smoothing noise draws from, the OU processes), and with
``save_memory`` the replay memory and its sampling generator. model.pt is what eval drives;
a kill between it and state.npz leaves it one episode ahead, and the resumed run writes that
episode again. With ``save_memory`` a resumed run is exact: its history is the uninterrupted
run's. Without it the memory starts empty, so learning waits for it to refill and the run
goes on differently (consistently: the counters still match the weights).
"""

from __future__ import annotations

import io
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn

from racer.agents.base import (
    MISSING,
    Brain,
    finished,
    restore_random_state,
    saved_bytes,
    saved_count,
    saved_number,
    saved_text,
    shown,
)
from racer.agents.learner import TD3, Group, drive, mlp
from racer.agents.models import TORCH_FILE, check_torch_file
from racer.agents.noise import GaussianNoise, OUNoise
from racer.car.params import OBS_SIZE, CarParams, car_table
from racer.config import TD3_HIDDEN_ALLOWED, TD3Config, td3_hidden_ok
from racer.errors import ConfigError, RacerError
from racer.files import atomic_write, read_npz, short_reason
from racer.reward import Reward

FORMAT = "racer-td3"
LEARNER = "learner"
"""state()'s key of the learner, counters and random states: torch.save bytes, as uint8."""
VERSION = 3
"""model.pt's version: 3 since the learner is numpy (its optimizers are racer's own Adam);
an older model.pt drives but cannot continue training."""
OLDER = ("saved by an older racer, whose learner was torch's: its actor drives (eval, play) "
         "but training cannot continue from it; start the run afresh")
MEMORY = "memory_"
"""Prefix of state()'s keys of the replay memory's arrays (with save_memory)."""


def to_car_actions(a: np.ndarray) -> np.ndarray:
    """Tanh-space actions (N, 2) to the car's: steer = a0, throttle = (a1 + 1) / 2."""
    car = np.empty(a.shape, dtype=np.float64)
    car[:, 0] = a[:, 0]
    car[:, 1] = (a[:, 1] + 1.0) / 2.0
    return car


class TD3Brain(Brain):
    """TD3 or DDPG driving ``config.cars`` cars: one batched actor call, each car its own
    exploration noise, every car's transitions into one memory."""

    extra_columns = ("transitions", "updates")
    model_file = TORCH_FILE

    def __init__(self, config: TD3Config, seed: int = 0,
                 params: CarParams | None = None) -> None:
        self.config = config
        self.seed = seed
        self.params = params or CarParams()
        self.n_cars = config.cars
        self.learner = TD3(config, seed)
        self.rng = np.random.default_rng([seed, 0x7D3])
        if config.noise == "ou":
            self.noise = OUNoise(self.n_cars, 2, config.ou_theta, config.ou_sigma, config.ou_dt,
                                 rng=self.rng)
        else:
            self.noise = GaussianNoise(self.n_cars, 2, config.ou_sigma, rng=self.rng)
        self.transitions = 0
        self.episode = 0
        self._update_credit = 0.0
        self.reward = Reward(config.reward, config.crash_penalty, self.params.top_speed)
        self._last: np.ndarray | None = None
        self._episode_updates = 0
        self._rate_mark, self._rate = (time.perf_counter(), 0), 0.0  # phase()'s updates/s

    def start(self, world) -> None:
        self.world = world
        self.noise.reset()
        self.reward.start(world)
        self._episode_updates = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.transitions < self.config.warmup:
            a = self.rng.uniform(-1.0, 1.0, (self.n_cars, 2))
        else:
            a = np.clip(self.learner.act(obs) + self.noise.sample(), -1.0, 1.0)
        self._last = a
        return to_car_actions(a)

    def observe(self, obs: np.ndarray, actions: np.ndarray, result) -> None:
        live = result.crashed | self.world.alive  # the cars that moved this tick
        reward = self.reward.step(self.world, result)
        if live.any():
            self.learner.memory.add(obs[live], self._last[live].astype(np.float32),
                                    reward[live], result.obs[live],
                                    result.crashed[live].astype(np.float32))
            self.transitions += int(live.sum())
        if self._can_learn():
            steps = int(live.sum()) if self.config.updates_per == "car_step" else 1
            self._update_credit += self.config.updates * steps
            while self._update_credit >= 1.0:
                self.learner.update()
                self._episode_updates += 1
                self._update_credit -= 1.0

    def _can_learn(self) -> bool:
        return len(self.learner.memory) >= max(self.config.learning_starts,
                                               self.config.batch_size)

    def finish(self, world) -> dict[str, float]:
        return finished(self.finishing(world))

    def finishing(self, world):
        """The updates the episode still owes (at least ``min_episode_updates`` an episode),
        one a piece, then the row's values."""
        values, owed = self.finish_later(world)
        if owed is not None:
            yield from owed
        return values

    def finish_later(self, world):
        """The row's values now, and the updates the episode still owes, one a piece: what
        finishing() does in that order, split for the window, whose next episode drives
        while they run (its row counts them as done)."""
        owed = (self.config.min_episode_updates - self._episode_updates
                if self._can_learn() else 0)
        self.episode += 1
        values = {"transitions": self.transitions,
                  "updates": self.learner.critic_updates + max(owed, 0)}
        return values, self._owed_updates(owed) if owed > 0 else None

    def _owed_updates(self, n: int):
        for _ in range(n):
            self.learner.update()
            yield

    def state(self) -> dict[str, np.ndarray]:
        """The whole checkpoint (see the module's docstring), as arrays for np.savez."""
        state = {"index": np.array(self.episode), LEARNER: _to_bytes(self._checkpoint())}
        if self.config.save_memory:
            memory = self.learner.memory.state_dict()
            state.update({MEMORY + key: value for key, value in memory.items()})
        return state

    def _checkpoint(self) -> dict:
        return {
            **self.learner.state_dict(),
            "learner_rng": self.learner.random_state(),
            "rng": json.dumps(self.rng.bit_generator.state),
            "noise": {k: torch.from_numpy(v) for k, v in self.noise.state_dict().items()},
            "episode": self.episode, "transitions": self.transitions,
            "update_credit": self._update_credit, "episode_updates": self._episode_updates,
        }

    def driver(self) -> Brain:
        """A frozen copy of the actor, without noise."""
        return ActorBrain(self.learner.actor.copy(), self.params)

    def status(self) -> list[str]:
        """The HUD's lines: the phase (warm-up: random actions; learning: updates a wall
        second, over the last second or more of calls), then the replay memory."""
        return [self.phase(), f"replay {len(self.learner.memory):,} transitions, "
                f"{self.learner.critic_updates:,} updates"]

    def phase(self) -> str:
        """Which phase TD3 is in, in words: "warm-up: random actions (840 of 2,000
        transitions)", with ", learning: N updates/s" once updates have begun; then
        "learning: N updates/s" while the actor drives, with exploration noise."""
        now, updates = time.perf_counter(), self.learner.critic_updates
        at, before = self._rate_mark
        if now - at >= 1.0:
            self._rate = (updates - before) / (now - at)
            self._rate_mark = (now, updates)
        learning = f"learning: {self._rate:,.0f} updates/s"
        if self.transitions < self.config.warmup:
            return (f"phase: warm-up: random actions ({self.transitions:,} of "
                    f"{self.config.warmup:,} transitions)"
                    + (f", {learning}" if self._can_learn() else ", no updates yet"))
        return f"phase: {learning}"

    @property
    def action_label(self) -> str:
        """What the cars' actions are, for the HUD: the actor's output is the network
        panel's, not these."""
        if self.transitions < self.config.warmup:
            return "random action (warm-up)"
        return "action with exploration noise"

    def save(self, path: str | os.PathLike[str]) -> None:
        """model.pt: the actor (what eval and play drive with), the critics, targets,
        optimizers and counters; loadable with torch.load(weights_only=True)."""
        c = self.config
        payload = {
            "format": FORMAT, "version": VERSION,
            "actor_hidden": list(c.actor_hidden), "critic_hidden": list(c.critic_hidden),
            "twin_critics": c.twin_critics,
            "car": self.params.as_dict(),
            "episode": self.episode, "transitions": self.transitions,
            **self.learner.state_dict(),
        }
        # torch.save into memory, then one plain write: torch's own file writer turns a full
        # disk into a RuntimeError from inside its zip container ("unexpected pos 128 vs 0"),
        # where a write of ours raises the system's OSError (ENOSPC) naming the file.
        buffer = io.BytesIO()
        torch.save(payload, buffer)
        atomic_write(path, lambda temp: _write(temp, buffer.getbuffer()), suffix=".pt")

    def load_state(self, state: dict[str, np.ndarray], model: Path | None) -> None:
        """Continue a run from its checkpoint, state() (the model file is not read: it may
        be an episode ahead). ValueError for a damaged or inconsistent one, naming the
        array (or the learner's entry) and what is wrong."""
        index = saved_count(state.get("index", MISSING), "index")
        if LEARNER not in state:
            self._load_old_state(index, model)
            return
        payload = _from_bytes(saved_bytes(state[LEARNER], LEARNER))
        memory = {k[len(MEMORY):]: v for k, v in state.items() if k.startswith(MEMORY)}
        try:
            self._load_checkpoint(index, payload)
            if memory:
                self.learner.memory.load_state_dict(memory, MEMORY)
        except KeyError as error:
            raise ValueError(f"a damaged saved state (no {error.args[0]!r})") from None
        except (RuntimeError, TypeError, AttributeError, IndexError, OverflowError) as error:
            raise ValueError(f"a damaged saved state ({short_reason(error, 100)})") from None

    def _load_checkpoint(self, index: int, payload: dict) -> None:
        if not isinstance(payload, dict):
            raise ValueError(f"{LEARNER}: holds {type(payload).__name__}; allowed: a table "
                             "as racer train writes it")
        if "actor_adam" not in payload and "actor_opt" in payload:
            raise ValueError(OLDER)
        where = f"{LEARNER}."
        episode = saved_count(payload.get("episode", MISSING), where + "episode")
        if episode != index:
            raise ValueError(f"a damaged saved state (episode {episode}, index {index})")
        transitions = saved_count(payload.get("transitions", MISSING), where + "transitions")
        credit = saved_number(payload.get("update_credit", MISSING), where + "update_credit",
                              0.0, 1.0, below=True)
        updates = saved_count(payload.get("episode_updates", MISSING),
                              where + "episode_updates")
        noise = payload.get("noise", MISSING)
        if not isinstance(noise, dict):
            raise ValueError(f"{where}noise = {shown(noise)}; allowed: a table of tensors")
        self.learner.load_state_dict(payload, where)
        self.learner.load_random_state(payload.get("learner_rng", MISSING),
                                       where + "learner_rng")
        restore_random_state(self.rng, saved_text(payload.get("rng", MISSING), where + "rng"),
                             where + "rng")
        self.noise.load_state_dict(noise, where + "noise.")
        self.episode, self.transitions = index, transitions
        self._update_credit, self._episode_updates = credit, updates

    def _load_old_state(self, index: int, model: Path | None) -> None:
        """A state.npz of racer before the checkpoint held the learner: resumable only
        before its first episode, when nothing was learned yet."""
        if model is not None and model.is_file():
            raise ValueError(OLDER)
        self.episode = index

    def restore(self, path: str | os.PathLike[str]) -> None:
        """Continue from a saved model.pt (and memory.npz beside it, when there is one)."""
        payload = load_payload(path)
        if payload.get("version", 0) < VERSION:
            raise RacerError(f"{path}: {OLDER}")
        try:
            self.learner.load_state_dict(payload)
            self.episode, self.transitions = int(payload["episode"]), int(payload["transitions"])
        except KeyError as error:
            raise RacerError(f"{path}: a damaged TD3 model (no {error.args[0]!r}; allowed: a "
                             "model.pt as racer train writes it, optimizers included)") from None
        except (RuntimeError, TypeError, ValueError) as error:
            raise RacerError(f"{path}: a damaged TD3 model ({short_reason(error, 100)})"
                             ) from None
        memory = Path(path).with_name("memory.npz")
        if memory.is_file():
            state = read_npz(memory, "a replay memory")
            try:
                self.learner.memory.load_state_dict(state)
            except (ValueError, KeyError) as error:
                raise RacerError(f"{memory}: cannot restore the replay memory "
                                 f"({short_reason(error)})") from None
        # without the memory, learning waits for it to refill: no updates on too few


class ActorBrain(Brain):
    """A trained TD3 / DDPG actor driving, without noise: for eval, validation and the
    window. The actor is numpy (learner.numpy_actor of a loaded torch one): a torch call
    per tick cost more than the tick itself."""

    def __init__(self, actor: Group, params: CarParams, n_cars: int = 1) -> None:
        self.actor, self.params, self.n_cars = actor, params, n_cars

    def act(self, obs: np.ndarray) -> np.ndarray:
        return to_car_actions(drive(self.actor, obs))


def _write(path: str, data) -> None:
    with open(path, "wb") as f:
        f.write(data)


def _to_bytes(payload: dict) -> np.ndarray:
    """torch.save's bytes of payload, as a uint8 array (an .npz holds it without pickle)."""
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    return np.frombuffer(buffer.getvalue(), dtype=np.uint8)


def _from_bytes(data: bytes) -> dict:
    raw = io.BytesIO(data)
    try:
        return torch.load(raw, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises many kinds for bytes that are not its own
        raise ValueError(f"{LEARNER}: not a checkpoint torch can read (damaged: "
                         f"{short_reason(error, 100)})") from None


def load_payload(path: str | os.PathLike[str]) -> dict:
    """A model.pt of ours, loaded without pickle and without torch's warnings: checked to be
    a whole archive first; RacerError naming the file otherwise."""
    source = str(path)
    raw = check_torch_file(path)  # the bytes checked are the bytes loaded
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            payload = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises many kinds for a file that is not its own
        raise RacerError(f"{source}: not a racer TD3 model ({short_reason(error, 100)})"
                         ) from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise RacerError(f"{source}: not a racer TD3 model (no format '{FORMAT}')")
    return payload


def load_actor(path: str | os.PathLike[str]) -> tuple[nn.Module, CarParams]:
    """The actor of a saved model.pt and the car it was trained with: its layer sizes
    bounded as td3.actor_hidden is, its weights finite."""
    payload = load_payload(path)
    hidden = payload.get("actor_hidden")
    if not isinstance(hidden, list) or not td3_hidden_ok(hidden):
        raise RacerError(f"{path}: actor_hidden = {str(hidden)[:60]}; allowed: "
                         f"{TD3_HIDDEN_ALLOWED}")
    try:
        actor = mlp([OBS_SIZE, *hidden, 2], nn.Tanh)
        actor.load_state_dict(payload["actor"])
        params = CarParams.from_dict(car_table(payload["car"]), f"{path}: car")
    except ConfigError as error:
        raise RacerError(str(error)) from None
    except (KeyError, RuntimeError, TypeError, ValueError, AttributeError) as error:
        raise RacerError(f"{path}: a damaged TD3 model ({short_reason(error, 100)})") from None
    if not all(torch.isfinite(p).all() for p in actor.parameters()):
        raise RacerError(f"{path}: the actor's weights hold NaN or infinity; allowed: "
                         "finite numbers")
    return actor.eval(), params
