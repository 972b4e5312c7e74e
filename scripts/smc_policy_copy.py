"""A policy that copies the SMC law from the observation, against the SMC itself.

The number behind docs/learning.md ("A policy that copies the SMC law ..."): the SMC law
(eq. 18) read back from the environment's observation, wrapped as a ``PolicyController``,
runs on the scenario's seeds beside the compiled SMC, and the largest relative difference
of each Table 2 RMSE over the seeds is printed (tests/test_envs.py asks for 1e-12 on 4
seeds).

Run from the repository root::

    PYTHONPATH=src python scripts/smc_policy_copy.py [--seeds 40]
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

import seapilot
from seapilot.control.policy import ObservationSpec, PolicyController
from seapilot.sim.engine import PurePythonWarning


def smc_policy(spec: ObservationSpec, smc):
    """The SMC law read back from a batch of observations (as in tests/test_envs.py)."""
    def policy(obs):
        obs = np.atleast_2d(obs)
        e = obs[:, 0] * spec.heading_limit_rad
        r = obs[:, 1] * spec.yaw_rate_scale_rad_s
        delta = obs[:, 2] * spec.max_rudder_rad
        r_d = obs[:, 3] * spec.yaw_rate_scale_rad_s
        a_d = obs[:, 4] * spec.acceleration_scale_rad_s2
        # heading_error(psi, psi_d) = e, so psi = e with psi_d = 0 gives the same s.
        dc, _ = smc.command(r, e, delta, None, 0.0, r_d, a_d)
        return np.clip(dc / spec.max_rudder_rad, -1.0, 1.0)[:, None]

    return policy


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=40, help="wave seeds (default 40)")
    args = p.parse_args(argv)
    s = seapilot.load_scenario("liu2019").with_overrides(simulation={"seeds": args.seeds})
    spec = ObservationSpec.for_steering(s.steering_machine())
    policy = PolicyController(smc_policy(spec, s.controller("smc")), spec, batched=True,
                              name="smc_copy")
    seeds = s.simulation.seed_list
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PurePythonWarning)
        copy = seapilot.simulate(s, policy, seeds=seeds, record="none")
    smc = seapilot.simulate(s, "smc", seeds=seeds, record="none")
    print(f"liu2019, {len(seeds)} seeds x {s.simulation.duration_s:g} s: policy copying the "
          "SMC law against the SMC, largest relative difference over the seeds")
    for key in ("yaw_deg", "yaw_rate_deg_s", "rudder_deg", "rudder_rate_deg_s"):
        a, b = np.asarray(copy.metrics[key]), np.asarray(smc.metrics[key])
        print(f"  {key:<18} {np.max(np.abs(a - b) / np.abs(b)):.2g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
