"""Steady wind against gusty wind, on both plants: the numbers behind docs/environment.md.

For the packaged ``liu2019`` sea (ITTC, Hs 1.5 m, waves from 135 deg, 15 kn) with a wind on
the starboard beam (from 90 deg) it prints, for SMC and SMC+NDO, the yaw and rudder RMSE
(mean over seeds) with a steady wind and with NORSOK gusts at each wind speed, on the
1-DOF plant; and on the 4-DOF plant the mean heel over the second half of the runs and
the roll RMS.  Every run of one seed sees the same waves and (with gusts) the same gusts.

Run from the repository root::

    PYTHONPATH=src python scripts/wind_study.py [--seeds 20] [--duration 600]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from seapilot.errors import ConfigError
from seapilot.io.scenario import load_scenario
from seapilot.studies.runner import simulate_scenario

CONTROLLERS = ("smc", "smc_ndo")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--speeds", type=float, nargs="+", default=[10.0, 20.0])
    args = parser.parse_args(argv)
    try:
        base = load_scenario("liu2019").with_overrides(
            simulation={"seeds": args.seeds, "duration_s": args.duration},
            controllers={"smc": {}})
    except ConfigError as exc:
        print(f"wind_study: error: {exc}", file=sys.stderr)
        return 2
    print(f"wind from 90 deg (starboard beam), {args.seeds} seeds x {args.duration:g} s, "
          "mean over seeds")
    print("plant    wind_m_s gusts  controller  yaw_deg rudder_deg  heel_deg roll_deg")
    for plant in ("yaw1dof", "fourdof"):
        for speed in args.speeds:
            for gusts in ("none", "norsok"):
                s = base.with_overrides(vessel={"plant": plant}, wind={
                    "speed_m_s": speed, "direction_deg": 90.0, "gusts": gusts})
                results = simulate_scenario(s, list(CONTROLLERS), record="all")
                for name in CONTROLLERS:
                    b = results[name]
                    heel = roll = float("nan")
                    if plant == "fourdof":
                        half = b.signals["roll_rad"].shape[1] // 2
                        heel = float(np.degrees(b.signals["roll_rad"][:, half:].mean()))
                        roll = float(b.metrics["roll_deg"].mean())
                    print(f"{plant:8s} {speed:8.1f} {gusts:6s} {name:10s} "
                          f"{b.metrics['yaw_deg'].mean():8.4f} "
                          f"{b.metrics['rudder_deg'].mean():10.4f} {heel:9.3f} {roll:8.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
