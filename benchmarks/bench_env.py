"""Throughput of the vector environment against Gymnasium's SyncVectorEnv, on one core.

(a) ``seapilot.envs.HeadingVectorEnv`` with ``--num-envs`` ships (default 1024) of the
    liu2019 scenario (irregular waves, 600 s at dt = 0.1 s): ``reset(seed=0)`` and then
    ``--episodes`` whole episodes of steps (default 2), so the count includes the
    autoreset step at which all episodes start again and their seas are synthesised.
    The actions come from a linear autopilot on the observations (:data:`GAINS`, a
    stand-in for a trained policy that keeps the course; its cost is included).  The
    headline ``env_steps_per_s`` is steps x envs over that whole wall time, the two
    resets' wave synthesis included.
(a') The same for one episode with actions uniform in [-1, 1] (drawn once beforehand,
    64 rows cycled), the worst case: the heading wanders past the 30 deg limit, episodes
    end early, and every autoreset synthesises a whole 600 s sea for a short episode.
(b) The same number of single environments (``HeadingEnv``) in Gymnasium's
    ``SyncVectorEnv`` (``gymnasium.make_vec(..., vectorization_mode="sync")``) and the
    vector environment again, each stepped ``--sync-steps`` steps (default 100) after
    its reset, with the same actions, in alternating slices of about 10 steps (so that a
    shared machine's changing load falls on both alike).  ``sync_ratio`` is the ratio of
    their step rates in wall time (resets excluded from both; their times are printed,
    and the ratio in CPU time).

The process is pinned to one CPU and every thread pool (numba, BLAS) is limited to one
thread.  The last line is ``env_steps_per_s=<X> sync_ratio=<Y>``.

    python benchmarks/bench_env.py [--num-envs 1024] [--episodes 2] [--sync-steps 100]
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import time  # noqa: E402

import gymnasium  # noqa: E402
import numpy as np  # noqa: E402

import seapilot.envs  # noqa: E402,F401  (registers the environments)
from seapilot.envs import HeadingVectorEnv  # noqa: E402

GAINS = np.array([3.0, 2.0, 0.0, 0.0, 0.0])
"""A linear autopilot on the observation: 3 x heading error / 30 deg + 2 x yaw rate / 5 deg/s
(rudder 2.5 deg per deg of error, 10 s of rate), a stand-in for a trained policy."""


def step_for(env, actions, n_steps: int, obs=None) -> tuple[float, int]:
    """Wall time of ``n_steps`` steps, and the episodes that ended early (terminated).

    ``actions`` cycled, or, with ``obs`` (the first observations), the linear autopilot
    :data:`GAINS` computed from each step's observations (its cost is in the time)."""
    start = time.perf_counter()
    ended = 0
    for i in range(n_steps):
        if obs is None:
            out = env.step(actions[i % actions.shape[0]])
        else:
            out = env.step(np.clip(obs @ GAINS, -1.0, 1.0)[:, None])
            obs = out[0]
        ended += int(out[2].sum())
    return time.perf_counter() - start, ended


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=1024)
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--sync-steps", type=int, default=100)
    parser.add_argument("--duration", type=float, default=None,
                        help="episode length, s (default: the scenario's 600 s)")
    args = parser.parse_args()
    if hasattr(os, "sched_getaffinity"):
        cpu = sorted(os.sched_getaffinity(0))[-1]
        os.sched_setaffinity(0, {cpu})
        print(f"pinned to CPU {cpu}; load average {os.getloadavg()[0]:.2f} "
              f"on {os.cpu_count()} CPUs")
    overrides = {"simulation": {"duration_s": args.duration}} if args.duration else None
    n = args.num_envs

    start = time.perf_counter()
    warm = HeadingVectorEnv(2, overrides={"simulation": {"duration_s": 1.0}})
    warm.reset(seed=0)
    warm.step(np.zeros((2, 1)))
    print(f"numba warm-up (compile or load from cache): {time.perf_counter() - start:.2f} s")

    env = HeadingVectorEnv(n, overrides=overrides)
    steps_per_episode = env.task.n_steps + 1  # the last one is the autoreset step
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (64, n, 1))
    print(f"scenario liu2019: {env.task.scenario.simulation.duration_s:g} s episodes at "
          f"dt = {env.task.dt_s:g} s ({env.task.n_steps} steps), irregular waves (rao), "
          f"{n} envs, NEXT_STEP autoreset")

    # (a) whole episodes, resets and their wave synthesis included; (a') random actions
    rate = 0.0
    for label in ("linear autopilot", "random actions"):
        start, cpu = time.perf_counter(), time.process_time()
        obs, _ = env.reset(seed=0)
        reset_s = time.perf_counter() - start
        autopilot = label == "linear autopilot"
        steps = (args.episodes if autopilot else 1) * steps_per_episode
        run_s, ended = step_for(env, actions, steps, obs if autopilot else None)
        wall = reset_s + run_s
        cpu = time.process_time() - cpu
        tag = "a" if autopilot else "a'"
        print(f"({tag}) vector env, {label}: reset {reset_s:.2f} s, "
              f"{steps} steps {run_s:.2f} s ({ended} episodes terminated early, each "
              f"autoreset with its own sea); {steps * n / wall:.3e} env-steps/s "
              f"(per second of this process's CPU time: {steps * n / cpu:.3e})")
        if autopilot:
            rate = steps * n / wall

    # (b) step rates after a reset: vector env and SyncVectorEnv of single envs, timed in
    # alternating slices so that a shared machine's changing load falls on both alike
    env.reset(seed=0)
    start = time.perf_counter()
    sync = gymnasium.make_vec("seapilot/CourseKeeping-v0", num_envs=n,
                              vectorization_mode="sync", overrides=overrides)
    build_s = time.perf_counter() - start
    start = time.perf_counter()
    sync.reset(seed=0)
    sync_reset_s = time.perf_counter() - start
    ours_s = sync_s = ours_cpu = sync_cpu = 0.0
    slices = max(1, args.sync_steps // 10)
    for i in range(slices):
        steps = args.sync_steps // slices + (i < args.sync_steps % slices)
        for which in ("ours", "sync"):
            cpu = time.process_time()
            wall, _ = step_for(env if which == "ours" else sync, actions, steps)
            cpu = time.process_time() - cpu
            if which == "ours":
                ours_s, ours_cpu = ours_s + wall, ours_cpu + cpu
            else:
                sync_s, sync_cpu = sync_s + wall, sync_cpu + cpu
    ours_rate = args.sync_steps * n / ours_s
    sync_rate = args.sync_steps * n / sync_s
    print(f"(b) {args.sync_steps} steps after reset, in {slices} alternating slices: vector "
          f"env {ours_rate:.3e} env-steps/s; SyncVectorEnv {sync_rate:.3e} env-steps/s; "
          f"ratio {ours_rate / sync_rate:.1f} in wall time, {sync_cpu / ours_cpu:.1f} in CPU "
          f"time (SyncVectorEnv built in {build_s:.2f} s, reset {sync_reset_s:.2f} s vs "
          f"vector env reset {reset_s:.2f} s)")
    sync.close()
    print(f"env_steps_per_s={rate:.4g} sync_ratio={ours_rate / sync_rate:.4g}")


if __name__ == "__main__":
    main()
