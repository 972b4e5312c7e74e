"""A/B of the 4-DOF plant's compiled loops: the general loop against the lane loop.

The paper's scenario on the 4-DOF plant (sway, roll and yaw wave forces), the waves
realised once, then ``engine.simulate_batch(record="none")`` on them with
``fastengine.FOURDOF_LANES`` off (the general loop, one run at a time) and on (lanes of
``fastengine.LANES`` runs), in the same process, one core, CPU time; and how far the two
loops' metrics are apart (relative)::

    PYTHONPATH=src taskset -c 1 python benchmarks/bench_fourdof_lanes.py [--runs 60]

The last line is ``fourdof_lane_loop_run_steps_per_s=<SMC+NDO, lane loop>``.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import time  # noqa: E402
from functools import partial  # noqa: E402

import numpy as np  # noqa: E402

from seapilot.io.scenario import load_scenario  # noqa: E402
from seapilot.sim import engine, fastengine  # noqa: E402
from seapilot.studies.runner import realise_disturbance  # noqa: E402


def best_cpu(fn, repeats: int = 3):
    """Best CPU time of ``repeats`` calls, and the last call's result."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        out = fn()
        times.append(time.process_time() - start)
    return min(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=60)
    parser.add_argument("--sampling", choices=("step", "stage"), default="step")
    args = parser.parse_args()
    s = load_scenario("liu2019").with_overrides(vessel={"plant": "fourdof"})
    sim = s.simulation
    moments, _ = realise_disturbance(s, list(range(args.runs)), elevation=False)
    steps = args.runs * sim.n_steps
    headline = None
    for name in ("smc_ndo", "smc", "asmc"):
        con = s.controller(name)
        run = partial(engine.simulate_batch, s.plant(), s.steering_machine(), con, moments,
                      sim.dt_s, sim.n_steps, record="none", controller_sampling=args.sampling)
        figures = {}
        for lanes in (False, True):
            fastengine.FOURDOF_LANES = lanes
            run_short = partial(engine.simulate_batch, s.plant(), s.steering_machine(), con,
                                moments[:2], sim.dt_s, 10, record="none",
                                controller_sampling=args.sampling)
            run_short()  # compile or load first
            figures[lanes] = best_cpu(run)
        fastengine.FOURDOF_LANES = True
        (t_general, a), (t_lanes, b) = figures[False], figures[True]
        worst = max(float(np.nanmax(np.abs(b.metrics[k] - a.metrics[k])
                                    / np.maximum(np.abs(a.metrics[k]), 1e-300)))
                    for k in a.metrics if np.isfinite(a.metrics[k]).any())
        print(f"fourdof {name} ({args.sampling}): general loop {steps / t_general:.3g} "
              f"run-steps/s, lane loop {steps / t_lanes:.3g} ({t_general / t_lanes:.2f}x); "
              f"metrics apart by {worst:.2g} (relative)")
        if name == "smc_ndo":
            headline = steps / t_lanes
    print(f"fourdof_lane_loop_run_steps_per_s={headline:.0f}")


if __name__ == "__main__":
    main()
