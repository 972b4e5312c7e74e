"""The compiled 1-DOF lane loop alone (SMC, ASMC, SMC+NDO): run-steps per second, CPU time.

The waves are realised once (``runner.realise_disturbance`` without elevation); then
``engine.simulate_batch(record="none")`` is timed on them, the best CPU time of
``--repeats`` calls, one core.  For an A/B of two source trees in one session, alternate
them (the kernels are loaded from the disk cache, compiled on the first call otherwise)::

    for i in 1 2 3; do for src in /tmp/base/src src; do
        PYTHONPATH=$src taskset -c 1 python benchmarks/bench_lane_loop.py --tag $src
    done; done

Each line: ``<tag> <controller> loop <run-steps/s>``; the first line gives the time of the
first calls, which compile the lane loop (or load it from the disk cache): with
``SEAPILOT_CACHE_DIR=$(mktemp -d)`` that is the cold compile time.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import time  # noqa: E402
from functools import partial  # noqa: E402

from seapilot.io.scenario import load_scenario  # noqa: E402
from seapilot.sim import engine  # noqa: E402
from seapilot.studies.runner import realise_disturbance  # noqa: E402


def best_cpu(fn, repeats: int) -> float:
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
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--tag", default="")
    parser.add_argument("--controllers", default="smc_ndo,smc,asmc")
    args = parser.parse_args()
    s = load_scenario("liu2019").with_overrides(vessel={"plant": "yaw1dof"})
    sim = s.simulation
    moments, _ = realise_disturbance(s, list(range(args.runs)), elevation=False)
    names = args.controllers.split(",")
    start, wall = time.process_time(), time.perf_counter()
    for name in names:  # compile or load every loop first
        engine.simulate_batch(s.plant(), s.steering_machine(), s.controller(name), moments[:1],
                              sim.dt_s, 10, record="none")
    print(f"{args.tag} first calls (compile or cache load) {time.process_time() - start:.2f} s "
          f"CPU, {time.perf_counter() - wall:.2f} s wall", flush=True)
    steps = args.runs * sim.n_steps
    for name in names:
        loop = best_cpu(partial(engine.simulate_batch, s.plant(), s.steering_machine(),
                                s.controller(name), moments, sim.dt_s, sim.n_steps,
                                record="none"), args.repeats)
        print(f"{args.tag} {name} loop {steps / loop:.4g}", flush=True)


if __name__ == "__main__":
    main()
