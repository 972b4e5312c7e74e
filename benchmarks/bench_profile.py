"""Where the time goes: wave synthesis and compiled loop apart, one core, CPU time.

For the 1-DOF and the 4-DOF plant and three controllers, the run-steps per second of the
waves alone (the default ``fft_grid`` synthesis; release 0.1's ``random_in_bin`` is printed
first for comparison) (``runner.realise_disturbance`` without elevation), of the loop alone
(``engine.simulate_batch(record="none")`` on those waves) and of both, then a cProfile of
the 1-DOF SMC+NDO case.  The figures of ``docs/performance.md``::

    PYTHONPATH=src python benchmarks/bench_profile.py [--runs 500] [--runs-4dof 100]

The last line is ``run_steps_per_s=<1-DOF SMC+NDO, waves and loop, CPU>``.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import cProfile  # noqa: E402
import pstats  # noqa: E402
import time  # noqa: E402
from functools import partial  # noqa: E402

from seapilot.io.scenario import load_scenario  # noqa: E402
from seapilot.sim import engine  # noqa: E402
from seapilot.studies.runner import realise_disturbance  # noqa: E402


def best_cpu(fn, repeats: int = 3) -> float:
    """Best CPU time of ``repeats`` calls."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--runs-4dof", type=int, default=100)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[-1]})
    headline = None
    for plant, runs in (("yaw1dof", args.runs), ("fourdof", args.runs_4dof)):
        s = load_scenario("liu2019").with_overrides(vessel={"plant": plant})
        sim = s.simulation
        seeds = list(range(runs))
        old = s.with_overrides(sea={"synthesis": "random_in_bin"})
        before = best_cpu(partial(realise_disturbance, old, seeds, elevation=False))
        print(f"{plant}: waves of release 0.1 (random_in_bin, 200 components summed): "
              f"{runs * sim.n_steps / before:.3g} run-steps/s ({before / runs * 1e3:.3f} ms a "
              f"run)")
        warm, _ = realise_disturbance(s, [0], elevation=False)
        for name in ("smc_ndo", "smc", "pid"):  # compile or load every loop first
            engine.simulate_batch(s.plant(), s.steering_machine(), s.controller(name), warm,
                                  sim.dt_s, 10, record="none")
        waves = best_cpu(partial(realise_disturbance, s, seeds, elevation=False))
        moments, _ = realise_disturbance(s, seeds, elevation=False)
        steps = runs * sim.n_steps
        for name in ("smc_ndo", "smc", "pid"):
            con = s.controller(name)
            loop = best_cpu(partial(engine.simulate_batch, s.plant(), s.steering_machine(),
                                    con, moments, sim.dt_s, sim.n_steps, record="none"))
            print(f"{plant} {name}: waves {steps / waves:.3g} run-steps/s "
                  f"({waves / runs * 1e3:.3f} ms a run), loop {steps / loop:.3g}, "
                  f"together {steps / (waves + loop):.3g}")
            if plant == "yaw1dof" and name == "smc_ndo":
                headline = steps / (waves + loop)
    s = load_scenario("liu2019")
    sim = s.simulation
    profile = cProfile.Profile()
    profile.enable()
    moments, _ = realise_disturbance(s, list(range(args.runs)), elevation=False)
    engine.simulate_batch(s.plant(), s.steering_machine(), s.controller("smc_ndo"), moments,
                          sim.dt_s, sim.n_steps, record="none")
    profile.disable()
    pstats.Stats(profile).sort_stats("tottime").print_stats(8)
    print(f"run_steps_per_s={headline:.0f}")


if __name__ == "__main__":
    main()
