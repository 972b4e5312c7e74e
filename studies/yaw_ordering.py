"""The paper's yaw ordering SMCNDO < ASMC < SMC, with paired per-seed 95 % intervals.

All three controllers of a reproduction meet the same seeded seas, so the difference of
two controllers' yaw RMSE is taken seed by seed and its mean gets a Student-t interval over
the seeds (``metrics.paired_difference``).  A difference is significant when its interval
excludes zero.  Run from the repository root (a few seconds per reading)::

    python studies/yaw_ordering.py                       # both readings, 40 seeds x 600 s
    python studies/yaw_ordering.py --reading rao --seeds 100 --duration 1200
    python studies/yaw_ordering.py --synthesis random_in_bin   # release 0.1's seas

Every paired interval in docs/reproduction.md comes from this script.
"""

from __future__ import annotations

import argparse
import sys

from seapilot.errors import ConfigError
from seapilot.io.scenario import READINGS, load_scenario
from seapilot.sea.waves import SYNTHESES
from seapilot.sim.metrics import paired_difference
from seapilot.studies.reproduce import reproduce, table2_from_results
from seapilot.studies.runner import simulate_scenario

PAIRS = (("ASMC", "SMCNDO"), ("SMC", "ASMC"), ("SMC", "SMCNDO"))
"""(a, b) pairs reported as a - b: the three steps of the paper's ordering."""


def ordering(reading: str = "rao", seeds: int | None = None,
             duration_s: float | None = None, metric: str = "yaw_deg",
             synthesis: str | None = None) -> list[dict]:
    """Paired differences of one metric for the three pairs of the paper's ordering.

    Parameters
    ----------
    reading : {"rao", "wave-shaped"}
        Reading of the wave moment.
    seeds, duration_s : optional
        As for :func:`seapilot.studies.reproduce.reproduce` (default the scenario's, 40 x 600 s).
    metric : str
        A Table 2 metric key.
    synthesis : {"fft_grid", "random_in_bin"}, optional
        ``sea.synthesis`` of the runs (default: the scenario's, ``fft_grid``).

    Returns
    -------
    list of dict
        One per pair: ``pair``, the two seed means and :func:`paired_difference`'s keys.
    """
    if synthesis is None:
        table = reproduce(reading, None, seeds, duration_s, figures=False, report=False).table
    else:
        simulation = {k: v for k, v in (("seeds", seeds), ("duration_s", duration_s))
                      if v is not None}
        scenario = load_scenario(READINGS[reading]).with_overrides(
            simulation=simulation, sea={"synthesis": synthesis})
        table = table2_from_results(simulate_scenario(scenario))
    rows = []
    for a, b in PAIRS:
        d = paired_difference(table.per_run[a][metric], table.per_run[b][metric])
        rows.append({"pair": f"{a} - {b}", "mean_a": table.mean(a, metric),
                     "mean_b": table.mean(b, metric), **d})
    return rows


def markdown(rows: list[dict], unit: str = "deg") -> str:
    """The rows as a markdown table (difference, interval, half-width, significance)."""
    out = [f"| pair | mean difference ({unit}) | 95 % interval ({unit}) | significant |",
           "|---|---|---|---|"]
    for r in rows:
        half = 0.5 * (r["ci95_high"] - r["ci95_low"])
        out.append(f"| {r['pair']} | {r['mean']:+.4f} +- {half:.4f} | "
                   f"[{r['ci95_low']:+.4f}, {r['ci95_high']:+.4f}] | "
                   f"{'yes' if r['significant'] else 'no'} |")
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reading", choices=[*READINGS, "both"], default="both",
                        help="reading of the wave moment (default: both)")
    parser.add_argument("--seeds", type=int, default=None,
                        help="wave seeds (default: the scenario's, 40)")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated time per run, s (default: the scenario's, 600)")
    parser.add_argument("--synthesis", choices=SYNTHESES, default=None,
                        help="how the seas are realised (default: the scenario's, fft_grid)")
    args = parser.parse_args(argv)
    readings = list(READINGS) if args.reading == "both" else [args.reading]
    try:
        for reading in readings:
            rows = ordering(reading, args.seeds, args.duration, synthesis=args.synthesis)
            n = rows[0]["n"]
            means = ", ".join(f"{c} {v:.4f}" for c, v in
                              (("SMCNDO", rows[0]["mean_b"]), ("ASMC", rows[0]["mean_a"]),
                               ("SMC", rows[1]["mean_a"])))
            seas = f", {args.synthesis}" if args.synthesis else ""
            print(f"## `{reading}` reading{seas}: yaw RMSE, paired over {n} seeds "
                  f"({means} deg)\n")
            print(markdown(rows))
            print()
    except ConfigError as exc:
        print(f"yaw_ordering: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
