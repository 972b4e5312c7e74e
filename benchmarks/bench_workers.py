"""Where two workers lose against one: processes and threads, and each chunk's own time.

For ``--runs`` runs of SMC+NDO in the liu2019 sea (600 s, record="none"):

1. ``runner.simulate_scenario`` with one and with two worker processes (the documented
   option), and the same chunks on one and two threads, best of ``--repeats``;
2. the time of each chunk measured inside the workers, with two workers busy and with
   one worker alone, against the same chunks in this process, and each worker's share:
   what the other core's work costs each core, and whether the two cores run alike.

    PYTHONPATH=src python benchmarks/bench_workers.py [--runs 4000] [--repeats 3]
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # every pool at one thread: the workers are the parallelism

import argparse  # noqa: E402
import multiprocessing  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from seapilot.io.scenario import load_scenario  # noqa: E402
from seapilot.studies import runner  # noqa: E402


def timed_chunk(job):
    """One chunk, with the process that ran it and its own start and end times."""
    start = time.perf_counter()
    runner._run_chunk(job)
    return os.getpid(), time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--chunk", type=int, default=runner.CHUNK_SEEDS)
    args = parser.parse_args()
    base = replace(load_scenario("liu2019"), controllers={"smc_ndo": {}})
    scenario = base.with_overrides(simulation={"seeds": args.runs})
    runner.simulate_scenario(base.with_overrides(simulation={"seeds": 2, "duration_s": 1.0}))
    seeds = scenario.simulation.seed_list
    jobs = [(scenario, ["smc_ndo"], seeds[i:i + args.chunk], np.array([], int), False)
            for i in range(0, len(seeds), args.chunk)]
    print(f"{args.runs} runs in {len(jobs)} chunks of {args.chunk}; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")

    def best(fn):
        times = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            fn()
            times.append(time.perf_counter() - start)
        return min(times)

    def threads(n):
        with ThreadPoolExecutor(n) as pool:
            list(pool.map(runner._run_chunk, jobs))

    one = best(lambda: runner.simulate_scenario(scenario, record="none"))
    two = best(lambda: runner.simulate_scenario(scenario, record="none", workers=2))
    t1, t2 = best(lambda: threads(1)), best(lambda: threads(2))
    print(f"processes: 1 worker {one:.3f} s, 2 workers {two:.3f} s: {one / two:.2f}x")
    print(f"threads (the same chunks): 1 thread {t1:.3f} s, 2 threads {t2:.3f} s: "
          f"{t1 / t2:.2f}x")
    context = multiprocessing.get_context("fork" if "fork" in
                                          multiprocessing.get_all_start_methods() else "spawn")
    for workers in (2, 1):
        with ProcessPoolExecutor(workers, mp_context=context) as pool:
            done = list(pool.map(timed_chunk, jobs))
        print(f"a chunk inside {workers} busy worker{'s' if workers > 1 else ''}: "
              f"{np.mean([d[1] for d in done]):.4f} s on average")
        for pid in sorted({d[0] for d in done}):
            mine = [d[1] for d in done if d[0] == pid]
            print(f"    worker {pid}: {len(mine)} chunks, {np.mean(mine):.4f} s each, "
                  f"{np.sum(mine):.3f} s busy")
    here = [timed_chunk(job)[1] for job in jobs[: max(1, len(jobs) // 2)]]
    print(f"a chunk in this process: {np.mean(here):.4f} s on average")


if __name__ == "__main__":
    main()
