"""`racer bench sim|env|per|td3`: how fast the simulation (sim.py), racer's vector env
beside gymnasium's (env.py), prioritized replay and TD3's updates (learner.py) run on this
machine, each on one core."""

from __future__ import annotations


def checked(*, cars: int, seconds: float, seed: int, tracks: int, envs: int) -> None:
    """RacerError, in one line naming the option, for a benchmark's option out of range."""
    from racer.config import MAX_NETWORKS
    from racer.errors import RacerError

    for name, value, top in (("cars", cars, MAX_NETWORKS), ("tracks", tracks, 1000),
                             ("envs", envs, 4096)):
        if not 1 <= value <= top:
            raise RacerError(f"--{name} {value}: must be a whole number of at least 1 and at "
                             f"most {top:,}")
    if cars * tracks > MAX_NETWORKS:
        raise RacerError(f"--cars {cars} --tracks {tracks}: {cars * tracks:,} cars; allowed: "
                         f"at most {MAX_NETWORKS:,} in all")
    if seed is not None and not 0 <= seed < 2**31:
        raise RacerError(f"--seed {seed}: must be a whole number in [0, 2**31)")
    if not 0 < seconds <= 3600:  # NaN and infinity fail too
        raise RacerError(f"--seconds {seconds:g}: must be a number above 0 and at most "
                         "3600 (an hour)")



def run(what: str, *, cars: int, seconds: float, seed: int, backend: str = "auto",
        tracks: int = 1, envs: int = 64, policy: str = "steady",
        breakdown: bool = False) -> dict:
    """The figures of one benchmark, ``what``: sim, env, per or td3."""
    if what == "sim":
        from racer.bench.sim import bench_sim

        return bench_sim(cars=cars, seconds=seconds, seed=seed, backend=backend, tracks=tracks,
                         breakdown=breakdown)
    if what == "env":
        from racer.bench.env import bench_env

        return bench_env(envs=envs, seconds=seconds, seed=seed, policy=policy)
    from racer.bench.learner import bench_per, bench_td3

    return bench_per(seed=seed) if what == "per" else bench_td3(seconds=seconds, seed=seed)
