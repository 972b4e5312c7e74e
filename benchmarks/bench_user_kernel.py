"""A user's own compiled controller against the built-in it copies, on one core.

The user's controller is written here as a user would write it in their own module: the
PID autopilot's law and anti-windup (``seapilot.control.baselines``) copied as plain
Python functions with a ``NamedTuple`` of gains, and a class that wraps the built-in PID's
design and declares ``kernel_spec()``.  Both run ``--runs`` runs (default 32) of 600 s in
the liu2019 sea on the general compiled loop (``engine.simulate_batch(record="none")``),
the best CPU time of ``--repeats`` calls each (the first call, which compiles or loads the
loop, apart).  The two must agree to the last bit: same equations, same loop.

The last line is ``user_kernel_ratio=<user run-steps/s over built-in run-steps/s>``
(issue 21 asks for at least 0.5).

    taskset -c 1 python benchmarks/bench_user_kernel.py [--runs 32] [--repeats 3]
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from functools import partial  # noqa: E402
from typing import NamedTuple  # noqa: E402

import numpy as np  # noqa: E402

from seapilot.angles import heading_error  # noqa: E402
from seapilot.io.scenario import load_scenario  # noqa: E402
from seapilot.kernels import ControllerKernel, no_update  # noqa: E402
from seapilot.sim import engine  # noqa: E402
from seapilot.studies.runner import realise_disturbance  # noqa: E402


class MyGains(NamedTuple):
    kp: float
    kd: float
    ki: float
    gain_k: float
    time_constant_s: float
    rudder_limit_rad: float


def my_command(q, r, psi, delta, c, psi_d, r_d, a_d):
    e = heading_error(psi, psi_d)
    feedforward = (q.time_constant_s * a_d + r_d) / q.gain_k
    return (feedforward - q.kp * e - q.kd * (r - r_d) - q.ki * c[0], math.nan, math.nan,
            math.nan)


def my_state_rate(q, r, psi, delta, c, psi_d, r_d, out):
    e = heading_error(psi, psi_d)
    at_stop = abs(delta) >= q.rudder_limit_rad * (1.0 - 1e-9)
    winding = at_stop and np.sign(-q.ki * e) == np.sign(delta)
    out[0] = e * (1.0 - winding)


def my_project(q, c):
    if q.ki != 0.0:
        bound = q.rudder_limit_rad / abs(q.ki)
        c[0] = min(max(c[0], -bound), bound)


class MyPID:
    """The built-in PID's gains and numpy equations, with the user's own kernels."""

    def __init__(self, pid) -> None:
        self._pid = pid
        self.name, self.label = "my_pid", "my PID"
        self.state_names, self.signals = pid.state_names, pid.signals

    def __getattr__(self, name):  # the numpy methods: the built-in's
        return getattr(self._pid, name)

    def kernel_spec(self) -> ControllerKernel:
        kp, kd, ki = self._pid.gains
        gain_k, t_s = self._pid.nomoto
        q = MyGains(kp, kd, ki, gain_k, t_s, self._pid.rudder_limit_rad)
        return ControllerKernel(my_command, my_state_rate, my_project, no_update, q, (0.0,))


def best_cpu(call, repeats: int) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.process_time()
        result = call()
        best = min(best, time.process_time() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=32)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    s = load_scenario("liu2019").with_overrides(simulation={"seeds": args.runs,
                                                            "duration_s": 600.0})
    sim = s.simulation
    moments, _ = realise_disturbance(s, tuple(range(args.runs)), elevation=False)
    steps = args.runs * sim.n_steps
    builtin = s.controller("pid")
    rates, results = {}, {}
    for name, controller in (("built-in PID", builtin), ("user's PID", MyPID(builtin))):
        call = partial(engine.simulate_batch, s.plant(), s.steering_machine(), controller,
                       moments, sim.dt_s, sim.n_steps, record="none")
        with warnings.catch_warnings():
            warnings.simplefilter("error", engine.PurePythonWarning)  # compiled, or fail
            first, _ = best_cpu(call, 1)
            loop, results[name] = best_cpu(call, args.repeats)
        rates[name] = steps / loop
        print(f"{name:14s} {rates[name]:10.4g} run-steps/s   (first call {first:.2f} s CPU)",
              flush=True)
    a, b = results.values()
    same = all(np.array_equal(a.metrics[k], b.metrics[k], equal_nan=True) for k in a.metrics)
    print(f"metrics bit for bit the same: {same}")
    user, built_in = rates["user's PID"], rates["built-in PID"]
    print(f"user_kernel_ratio={user / built_in:.3f}")


if __name__ == "__main__":
    main()
