"""What sensor noise and the wave filter do to yaw RMSE and rudder rate (docs/beyond.md).

Runs a scenario (default ``liu2019``) for every controller named, with
(a) perfect sensors (the paper's Assumption 1), (b) noisy sensors, (c) noisy sensors and
the Kalman wave filter, (d) perfect sensors and the wave filter, over the same wave seeds
and sensor-noise seeds, and prints seed means of the true yaw RMSE, the rudder RMSE and the
rudder-rate RMSE, plus the RMS error of what the controller saw against the true heading.

    PYTHONPATH=src python scripts/sensor_study.py --seeds 10 --duration 600
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from seapilot.control.controllers import CONTROLLERS, heading_error
from seapilot.errors import ConfigError
from seapilot.io.scenario import load_scenario
from seapilot.sim.metrics import rudder_rate_rmse_deg_s, rudder_rmse_deg, yaw_rmse_deg
from seapilot.studies.runner import simulate_scenario


def cases(heading_noise_deg: float, rate_noise_deg_s: float) -> dict[str, dict]:
    noisy = {"heading_noise_deg": heading_noise_deg, "yaw_rate_noise_deg_s": rate_noise_deg_s}
    return {
        "perfect": {},
        "noisy": noisy,
        "noisy + wave filter": {**noisy, "observer": "wave_filter"},
        "perfect + wave filter": {"observer": "wave_filter"},
    }


def study(scenario, controllers, heading_noise_deg, rate_noise_deg_s):
    import pandas as pd

    rows = []
    for case, sensors in cases(heading_noise_deg, rate_noise_deg_s).items():
        sc = scenario.with_overrides(sensors=sensors)
        sc = type(sc)(**{**sc.__dict__, "controllers": {c: scenario.controllers.get(c, {})
                                                        for c in controllers}})
        for name, batch in simulate_scenario(sc).items():
            seen = batch.signals.get("controller_yaw_rad", batch.yaw_rad)
            seen_err = np.degrees(np.sqrt(np.mean(heading_error(seen, batch.yaw_rad) ** 2,
                                                  axis=1)))
            rows.append({"controller": name, "sensors": case,
                         "yaw_rmse_deg": float(np.mean(yaw_rmse_deg(batch))),
                         "rudder_rmse_deg": float(np.mean(rudder_rmse_deg(batch))),
                         "rudder_rate_rmse_deg_s": float(np.mean(rudder_rate_rmse_deg_s(batch))),
                         "seen_heading_error_deg": float(np.mean(seen_err))})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="liu2019")
    p.add_argument("--controllers", default="smc_ndo,asmc,smc,pid,lqr")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--duration", type=float, default=600.0)
    p.add_argument("--heading-noise-deg", type=float, default=0.2)
    p.add_argument("--rate-noise-deg-s", type=float, default=0.1)
    args = p.parse_args(argv)
    try:
        names = [c for c in args.controllers.split(",") if c]
        for c in names:
            if c not in CONTROLLERS:
                raise ConfigError("--controllers", f"must be among {', '.join(CONTROLLERS)}, "
                                                   f"got {c!r}")
        sc = load_scenario(args.scenario).with_overrides(
            simulation={"seeds": args.seeds, "duration_s": args.duration})
        table = study(sc, names, args.heading_noise_deg, args.rate_noise_deg_s)
    except ConfigError as exc:
        print(f"sensor_study: error: {exc}", file=sys.stderr)
        return 2
    print(f"{sc.name}: {args.seeds} seeds x {args.duration:g} s; noise: heading "
          f"{args.heading_noise_deg} deg, yaw rate {args.rate_noise_deg_s} deg/s (1 sigma)")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
