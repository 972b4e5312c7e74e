"""The general compiled loop (sim.loop.run) for every built-in combination it serves.

Each case is a batch of ``--runs`` runs (default 32) of 600 s at dt = 0.1 s, the waves
realised once (``runner.realise_disturbance``, no elevation), then
``engine.simulate_batch(record="none")`` timed, the best CPU time of ``--repeats`` calls
on one core (the first call compiles the case's loop or loads it from the disk cache, and
is reported apart).  The cases: the naval vessel (1-DOF) with PID and LQR, with sensors
and the wave filter (SMC+NDO), in wind and current (SMC+NDO and PID), on its track; the
4-DOF plant with PID; every library ship with PID and LQR.  The issue's goal is 5e6
run-steps per second for each.

The last line is ``general_loop_min_run_steps_per_s=<the slowest case>``.

    taskset -c 1 python benchmarks/bench_general_loop.py [--runs 32] [--repeats 3] \
        [--cases WORD ...] [--blocks N ...]

``--cases`` keeps the cases whose name contains one of the words (``--cases mariner kvlcc2``:
those ships with PID and LQR); the last line is then the slowest of those.  ``--blocks 1 2
4 8`` times each case with each size of the general loop's blocks of runs
(``fastengine.GENERAL_BLOCK``; 1: one run at a time), the figures on one line per case, and
the last line is the slowest case at the first size given.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import warnings  # noqa: E402

from loopbatch import batch_call, best_cpu  # noqa: E402

from seapilot.io.scenario import load_scenario  # noqa: E402
from seapilot.sim import engine, fastengine  # noqa: E402

SHIPS = ("mariner", "container", "tanker", "kvlcc2")
WIND_CURRENT = {"wind": {"speed_m_s": 15.0, "direction_deg": 60.0, "gusts": "norsok"},
                "current": {"speed_m_s": 1.0, "direction_deg": 120.0}}


def cases():
    """(name, scenario changes, controller, simulate_batch options) of each case."""
    yield "naval_vessel pid", {}, "pid", {}
    yield "naval_vessel lqr", {}, "lqr", {}
    yield "naval_vessel smc_ndo sensors+wave_filter", {
        "sensors": {"heading_noise_deg": 0.2, "yaw_rate_noise_deg_s": 0.05,
                    "observer": "wave_filter"}}, "smc_ndo", {}
    yield "naval_vessel smc_ndo wind+current", WIND_CURRENT, "smc_ndo", {}
    yield "naval_vessel pid wind+current", WIND_CURRENT, "pid", {}
    yield "naval_vessel smc_ndo track", {}, "smc_ndo", {"track": True}
    yield "naval_vessel_4dof pid", {"vessel": {"plant": "fourdof"}}, "pid", {}
    for ship in SHIPS:
        for controller in ("pid", "lqr"):
            yield f"{ship} {controller}", {"vessel": {"model": ship},
                                           "sea": {"moment": "wave_shaped"}}, controller, {}


def first_block(case: str, runs: int, duration_s: float) -> tuple[str, tuple]:
    """The name of the first case whose name contains ``case``, and the arguments of the
    general loop's call (``fastengine.lp.run``) for its first block of ``runs`` runs of
    ``duration_s``, captured from one ``simulate_batch`` (which compiles or loads the
    loop): ``lp.run(*args)`` integrates that block again (``loop_instructions.py``,
    ``loop_profile.py``, ``ab_kernel.py``)."""
    name, change, controller, options = next(c for c in cases() if case in c[0])
    base = load_scenario("liu2019").with_overrides(simulation={"seeds": runs,
                                                               "duration_s": duration_s})
    call = batch_call(base.with_overrides(**change), controller, runs, **options)
    captured = []
    run = fastengine.lp.run

    def capture(*args):
        captured.append(args)
        return run(*args)

    fastengine.lp.run = capture
    try:
        call()
    finally:
        fastengine.lp.run = run
    return name, captured[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=32)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cases", nargs="+", metavar="WORD",
                        help="only the cases whose name contains one of these words")
    parser.add_argument("--blocks", nargs="+", type=int, metavar="N",
                        default=[fastengine.GENERAL_BLOCK],
                        help="sizes of the general loop's blocks of runs to time "
                             f"(default {fastengine.GENERAL_BLOCK})")
    args = parser.parse_args()
    chosen = [c for c in cases() if not args.cases or any(w in c[0] for w in args.cases)]
    if not chosen:
        parser.error(f"--cases: no case name contains {' or '.join(args.cases)}; the cases "
                     f"are: {', '.join(c[0] for c in cases())}")
    base = load_scenario("liu2019").with_overrides(simulation={"seeds": args.runs,
                                                               "duration_s": 600.0})
    if any(n < 1 for n in args.blocks):
        parser.error(f"--blocks: sizes must be >= 1, got {args.blocks}")
    slowest = float("inf")
    for name, change, controller, options in chosen:
        s = base.with_overrides(**change)
        call = batch_call(s, controller, args.runs, **options)
        rates, first = [], 0.0
        for size in args.blocks:
            fastengine.GENERAL_BLOCK = size
            with warnings.catch_warnings():
                warnings.simplefilter("error", engine.PurePythonWarning)  # compiled, or fail
                first = max(first, best_cpu(call, 1))
                rates.append(args.runs * s.simulation.n_steps / best_cpu(call, args.repeats))
        slowest = min(slowest, rates[0])
        if len(args.blocks) == 1:
            print(f"{name:45s} {rates[0]:10.4g} run-steps/s   (first call {first:.2f} s CPU)",
                  flush=True)
        else:
            sizes = "  ".join(f"block {n}: {r:.3g}"
                              for n, r in zip(args.blocks, rates, strict=True))
            print(f"{name:45s} {sizes}", flush=True)
    print(f"general_loop_min_run_steps_per_s={slowest:.4g}")


if __name__ == "__main__":
    main()
