"""What each gain does: yaw and rudder RMSE with one gain changed at a time.

The table of ``docs/first-scenario.md``; the paper's sea (packaged ``liu2019``), each
controller alone with one gain changed from its default::

    python scripts/gain_effects.py --seeds 10 --duration 300

Prints one line per case; writes nothing.
"""

from __future__ import annotations

import argparse
import sys

from seapilot.io.scenario import scenario_from_dict
from seapilot.studies.reproduce import table2_from_results
from seapilot.studies.runner import simulate_scenario

CASES = (
    ("smc", "eta", (1.0, 2.0, 4.0)),
    ("smc", "phi", (0.5, 1.0, 2.0)),
    ("smc", "k", (0.05, 0.1, 0.4)),
    ("asmc", "alpha", (0.5, 2.17, 20.0)),
    ("smc_ndo", "ndo_gain", (5.0, 23.0, 27.0)),
    ("pid", "natural_frequency_rad_s", (0.1, 0.2, 0.4)),
    ("lqr", "rudder_weight", (0.3, 3.0, 30.0)),
)
"""(controller, gain, values): the default value is the middle one."""


def main(argv: list[str] | None = None) -> int:
    """Print the yaw, rudder and rudder-rate RMSE of every case.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (``--seeds``, ``--duration``).

    Returns
    -------
    int
        Exit status.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="wave seeds per case "
                                                              "(default 10)")
    parser.add_argument("--duration", type=float, default=300.0,
                        help="simulated time per run, s (default 300)")
    args = parser.parse_args(argv)
    print(f"liu2019 sea, mean over {args.seeds} seeds x {args.duration:g} s")
    for controller, gain, values in CASES:
        for value in values:
            scenario = scenario_from_dict({
                "simulation": {"seeds": args.seeds, "duration_s": args.duration},
                "controllers": {controller: {gain: value}}})
            table = table2_from_results(simulate_scenario(scenario)).to_pandas()
            col = table.columns[0]
            print(f"{controller:8s} {gain:24s} {value:6g}  "
                  f"yaw {table.loc['yaw_deg', col]:.3f} deg  "
                  f"rudder {table.loc['rudder_deg', col]:.2f} deg  "
                  f"rudder rate {table.loc['rudder_rate_deg_s', col]:.2f} deg/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
