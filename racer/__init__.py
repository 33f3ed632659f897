"""racer: cars learn to race on random tile tracks, by evolution or by TD3.

``import racer`` registers the gymnasium environments (as ``import highway_env`` does), by
string entry points: gymnasium loads :mod:`racer.env` (numba, the World) only when one is
made, so importing racer stays fast. ``gymnasium.make("racer.env:racer/Race-v0")`` works
too.
"""

__version__ = "0.1.0"

ENV_ID = "racer/Race-v0"
"""One car, reward 1 a checkpoint: an episode's return is the paper's score."""
PROGRESS_ENV_ID = "racer/RaceProgress-v0"
"""One car, the dense reward: centre-line distance gained, in units of the top speed."""

REWARD_THRESHOLDS = {ENV_ID: 117.6, PROGRESS_ENV_ID: 1145.2}
"""Laps like the reference driver: the pursuit driver's mean return through the env on the
30 eval tracks (seeds 0..29; 117.6 checkpoints is ``racer eval --agent pursuit``'s mean, 2.58
laps, no crash; the spawn's checkpoint counts first). On 200 tracks of the training set it
averages 119.9 and 1155.7: a policy that meets a threshold drives as well as the reference.
docs/env_thresholds.py measures them."""


def _register_envs() -> None:
    import gymnasium

    for env_id, reward in ((ENV_ID, "checkpoints"), (PROGRESS_ENV_ID, "progress")):
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id, entry_point="racer.env:RaceEnv",
                vector_entry_point="racer.env:RaceVectorEnv", kwargs={"reward": reward},
                max_episode_steps=1200,  # racer.world.EPISODE_TICKS: 30 s (a test holds it)
                reward_threshold=REWARD_THRESHOLDS[env_id])


_register_envs()
