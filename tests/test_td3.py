"""TD3 and DDPG: the target, the delayed actor, smoothing, noise, rewards, saving, and a
real learning signal."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from racer.agents.learner import numpy_actor
from racer.agents.noise import GaussianNoise, OUNoise
from racer.agents.td3 import TD3, ActorBrain, TD3Brain, load_actor, to_car_actions
from racer.config import TD3Config
from racer.errors import RacerError
from racer.reward import CentreLine, paper_reward, shaped_reward

SMALL = replace(TD3Config(), batch_size=8, memory=1000, learning_starts=8, warmup=0)


def filled(config: TD3Config, n: int = 64, seed: int = 0) -> TD3:
    learner = TD3(config, seed)
    rng = np.random.default_rng(seed)
    learner.memory.add(rng.random((n, 6), dtype=np.float32),
                       rng.uniform(-1, 1, (n, 2)).astype(np.float32),
                       rng.standard_normal(n).astype(np.float32),
                       rng.random((n, 6), dtype=np.float32),
                       (rng.random(n) < 0.3).astype(np.float32))
    return learner


def test_the_target_is_the_clipped_double_q_formula():
    learner = filled(replace(SMALL, target_noise=0.0))
    reward = np.array([[1.0], [-2.0], [0.5]], np.float32)
    next_obs = np.random.default_rng(1).random((3, 6), dtype=np.float32)
    done = np.array([[0.0], [1.0], [0.0]], np.float32)
    x = np.concatenate([next_obs, learner.act_target(next_obs)], axis=1)
    q = []
    for critic in learner.critics_target.nets:  # each critic by hand, from its layers
        h = x
        for i, (w, b) in enumerate(critic.layers):
            h = h @ w + b
            if i < len(critic.layers) - 1:
                h = np.maximum(h, 0.0)
        q.append(h)
    expected = reward + 0.99 * (1 - done) * np.minimum(q[0], q[1])
    np.testing.assert_allclose(learner.target_values(reward, next_obs, done), expected,
                               rtol=1e-6)
    assert learner.target_values(reward, next_obs, done)[1, 0] == -2.0  # a crash: no bootstrap


def test_ddpg_uses_its_one_critic():
    learner = filled(replace(SMALL, target_noise=0.0).as_ddpg())
    assert learner.critics.k == 1
    next_obs = np.random.default_rng(2).random((4, 6), dtype=np.float32)
    reward, done = np.zeros((4, 1), np.float32), np.zeros((4, 1), np.float32)
    x = np.concatenate([next_obs, learner.act_target(next_obs)], axis=1)
    q = learner.critics_target.nets[0].forward(x)
    np.testing.assert_allclose(learner.target_values(reward, next_obs, done), 0.99 * q,
                               rtol=1e-6)


def test_the_actor_and_targets_move_only_every_d_critic_steps():
    learner = filled(replace(SMALL, policy_delay=3))
    moved = []
    for _ in range(6):
        actor, target = learner.actor.params.copy(), learner.critics_target.params.copy()
        learner.update()
        changed = not np.array_equal(actor, learner.actor.params)
        assert changed == (not np.array_equal(target, learner.critics_target.params))
        moved.append(changed)
    assert moved == [False, False, True, False, False, True]
    assert learner.critic_updates == 6 and learner.actor_updates == 2


def test_smoothing_noise_stays_clipped():
    learner = TD3(replace(SMALL, target_noise=10.0, target_noise_clip=0.5))
    noise = learner.smoothing_noise((10_000, 2))
    assert np.abs(noise).max() <= 0.5 and (np.abs(noise) == 0.5).mean() > 0.9


def test_hard_target_updates_copy_the_online_networks():
    learner = filled(replace(SMALL, target_update="hard", policy_delay=1))
    learner.update()
    assert np.array_equal(learner.actor.params, learner.actor_target.params)
    assert np.array_equal(learner.critics.params, learner.critics_target.params)


def test_soft_target_updates_move_a_tau_of_the_way():
    learner = filled(replace(SMALL, tau=0.25, policy_delay=1))
    target = learner.actor_target.params.copy()
    learner.update()
    np.testing.assert_allclose(learner.actor_target.params,
                               target + 0.25 * (learner.actor.params - target), rtol=1e-5)


def test_ou_noise_has_its_stationary_statistics_and_resets():
    noise = OUNoise(2000, 2, theta=0.15, sigma=0.2, dt=1.0, rng=np.random.default_rng(0))
    for _ in range(200):
        x = noise.sample()
    stationary = 0.2 * np.sqrt(1.0 / (1.0 - (1.0 - 0.15) ** 2))  # sigma^2 dt / (1 - (1-theta dt)^2)
    assert x.std() == pytest.approx(stationary, rel=0.05)
    assert abs(x.mean()) < 0.02
    lagged = np.corrcoef(x.ravel(), noise.sample().ravel())[0, 1]
    assert lagged == pytest.approx(1 - 0.15, abs=0.03)  # the one-step autocorrelation
    noise.reset()
    assert (noise.x == 0).all()
    assert GaussianNoise(5000, 2, 0.3, np.random.default_rng(1)).sample().std() == \
        pytest.approx(0.3, rel=0.05)


def test_the_papers_reward_on_hand_made_observations():
    obs = np.array([
        [0.9, 0.9, 0.9, 0.9, 0.9, 0.5],   # clear and fast: 5 + 2
        [0.9, 0.9, 0.9, 0.9, 0.9, 0.15],  # clear, useful speed: 5 + 0.5
        [0.9, 0.3, 0.9, 0.9, 0.9, 0.5],   # a wall near: -0.5 + 2
        [0.9, 0.9, 0.9, 0.9, 0.9, 0.05],  # too slow: -0.5 + 0.1
        [0.9, 0.9, 0.9, 0.9, 0.9, 0.0],   # standing: -0.5
        [0.9, 0.9, 0.9, 0.9, 0.9, 0.25],  # 5 + 1
    ], dtype=np.float32)
    np.testing.assert_allclose(paper_reward(obs), [7.0, 5.5, 1.5, -0.4, -0.5, 6.0])


def test_progress_reward_is_distance_along_the_road_and_a_crash_costs():
    square = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0], [0.0, 1000.0]])
    line = CentreLine(square)
    before = line.position(np.array([100.0, 990.0, 10.0]), np.array([5.0, 500.0, 30.0]))
    after = line.position(np.array([119.0, 1010.0, 30.0]), np.array([-5.0, 519.0, 5.0]))
    np.testing.assert_allclose(before, [100.0, 1500.0, 3970.0])
    np.testing.assert_allclose(line.gained(before, after), [19.0, 19.0, 60.0])  # across 0
    reward = shaped_reward("progress", np.zeros((3, 6)), line.gained(before, after),
                           np.zeros(3), np.array([False, True, False]), 5.0, 19.0)
    np.testing.assert_allclose(reward, [1.0, 1.0 - 5.0, 60 / 19], rtol=1e-6)


def test_save_load_drives_with_the_same_actions(tmp_path):
    brain = TD3Brain(SMALL, seed=3)
    obs = np.random.default_rng(0).random((5, 6), dtype=np.float32)
    brain.save(tmp_path / "model.pt")
    actor, params = load_actor(tmp_path / "model.pt")
    np.testing.assert_allclose(ActorBrain(numpy_actor(actor), params, 5).act(obs),
                               to_car_actions(brain.learner.act(obs)), atol=1e-7)
    other = TD3Brain(SMALL, seed=4)
    other.restore(tmp_path / "model.pt")
    np.testing.assert_allclose(other.learner.act(obs), brain.learner.act(obs), atol=1e-7)


@pytest.mark.parametrize("content", [b"not a torch file", b"PK\x03\x04garbage"])
def test_a_file_that_is_not_our_model_is_a_one_line_error(tmp_path, content):
    path = tmp_path / "model.pt"
    path.write_bytes(content)
    with pytest.raises(RacerError, match="not a racer TD3 model") as error:
        load_actor(path)
    assert "model.pt" in str(error.value) and "\n" not in str(error.value)


def test_a_torch_file_of_someone_else_is_refused(tmp_path):
    path = tmp_path / "model.pt"
    torch.save({"weights": torch.zeros(3)}, path)
    with pytest.raises(RacerError, match="no format"):
        load_actor(path)


def test_n_cars_share_one_memory_and_each_has_its_own_noise():
    from racer.track import generate_track
    from racer.training import Session

    brain = TD3Brain(replace(SMALL, cars=4, warmup=0, learning_starts=10**9), seed=0)
    session = Session(brain, seed=0, track=generate_track(2), max_ticks=30)
    session.run(1)
    assert brain.transitions == len(brain.learner.memory) > 30  # 4 cars' transitions
    assert len({tuple(row) for row in brain.noise.x.round(6)}) == 4


@pytest.mark.parametrize("per,expected", [("car_step", 3 * 5), ("tick", 5)])
def test_updates_count_per_car_step_or_per_tick(per, expected):
    """5 ticks of 3 live cars: 15 car-steps, 5 ticks (the memory is ready from the start)."""
    from racer.track import generate_track
    from racer.world import World

    brain = TD3Brain(replace(SMALL, cars=3, learning_starts=1, batch_size=1, updates=1.0,
                             updates_per=per), seed=0)
    world = World(generate_track(2), 3)
    brain.start(world)
    brain.learner.memory.add(*(np.zeros((1, k), np.float32) for k in (6, 2)),
                             np.zeros(1, np.float32), np.zeros((1, 6), np.float32),
                             np.zeros(1, np.float32))
    obs = world.observe()
    for _ in range(5):
        actions = brain.act(obs)
        result = world.step(np.zeros((3, 2)) + [0.0, 0.1])  # slow and straight: all live
        brain.observe(obs, actions, result)
        obs = result.obs
    assert world.alive.all() and brain.learner.critic_updates == expected


def test_an_episode_cut_short_makes_up_its_minimum_of_updates():
    from racer.track import generate_track
    from racer.training import Session

    brain = TD3Brain(replace(SMALL, min_episode_updates=50), seed=0)
    Session(brain, seed=0, track=generate_track(2), max_ticks=20).run(2)
    assert brain.learner.critic_updates >= 100  # 20 ticks each, 50 updates each at least


def test_the_tanh_penalty_pulls_a_saturated_actor_back():
    """An actor whose outputs sit deep in tanh's tail, a critic that wants them there: with
    the penalty the pre-activations shrink, without it they barely move."""
    def pre_after(penalty: float) -> float:
        learner = filled(replace(SMALL, tanh_penalty=penalty, policy_delay=1, actor_lr=1e-2))
        learner.actor.nets[0].layers[-1][1][:] = 6.0  # the output layer's biases
        for _ in range(50):
            learner.update()
        obs = np.random.default_rng(0).random((64, 6), dtype=np.float32)
        return float(learner.actor.nets[0].forward(obs).mean())
    assert pre_after(0.1) < pre_after(0.0) - 1.0


def _actor_score_before_and_after(seed: int, updates: int = 4000) -> tuple[int, int]:
    """The checkpoints the noiseless actor reaches in 200 ticks on track 3, untrained and
    after training there (8 cars, one memory) until ``updates`` critic updates."""
    from racer.track import generate_track
    from racer.training import Session
    from racer.training.evaluate import evaluate

    track = generate_track(3)
    config = replace(TD3Config(), cars=8, batch_size=128, warmup=300, learning_starts=300,
                     updates=4, updates_per="tick", actor_lr=5e-4, critic_lr=5e-4)
    brain = TD3Brain(config, seed=seed)
    before = evaluate(brain.driver(), [track], max_ticks=200)["scores"][0]
    session = Session(brain, seed=seed, track=track, max_ticks=200)
    # 80 episodes: a cap only for a learner that never updates (4,000 updates take 8-20)
    session.run(80, should_stop=lambda: brain.learner.critic_updates >= updates)
    return before, evaluate(brain.driver(), [track], max_ticks=200)["scores"][0]


def test_a_short_seeded_run_on_a_fixed_track_raises_the_score():
    """A real learning signal, not a smoke test: 4,000 TD3 updates (about 6 s a seed on one
    core) teach the noiseless actor to drive track 3. Measured on seeds 0-23: untrained, it
    reaches 1-3 checkpoints in 200 ticks; by 3,000 updates every seed reaches 12-16, and at
    4,000 12-13, so 8 leaves margin both ways, and the median of three seeds survives one
    that a torch upgrade or another CPU makes unlucky. Broken learning stays at 0-3: no
    update, a frozen actor (or actor_lr 1e-7), a zero or reward-free target, gamma 0."""
    before, after = zip(*(_actor_score_before_and_after(seed) for seed in (0, 1, 2)),
                        strict=True)
    assert np.median(before) <= 4, f"the untrained actor already drives: {before}"
    assert np.median(after) >= 8, f"checkpoints before {before}, after training {after}"
