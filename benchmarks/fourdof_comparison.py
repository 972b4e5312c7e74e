"""The paper's comparison on the 1-DOF and the 4-DOF plant, side by side, with timings.

Runs ``seapilot.studies.reproduce.reproduce`` (the rao reading, all three controllers, the same
seeded waves) once per plant and prints one CSV row per metric and controller; with
``--out PATH`` it also writes them to PATH (an existing file only with ``--overwrite``).
Regenerate the table in the docs with::

    PYTHONPATH=src python benchmarks/fourdof_comparison.py \\
        --out docs/fourdof_comparison.csv --overwrite

The speed goal (README of the issue): the 4-DOF reproduction with the defaults within
about 20 s on 2 cores; the 1-DOF one takes 3-4 s.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
import time
from pathlib import Path

import numpy as np

from seapilot.io.outputs import write_text_atomic
from seapilot.studies.reproduce import NAMES, reproduce


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=40,
                        help="wave seeds per plant, >= 1 (default 40)")
    parser.add_argument("--duration", type=float, default=600.0,
                        help="simulated time per run, s, > 0 (default 600)")
    parser.add_argument("--out", metavar="PATH", default=None,
                        help="also write the CSV to PATH (default: print it only)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace PATH if it exists (default: refuse, exit 2)")
    args = parser.parse_args(argv)
    if args.out is not None and Path(args.out).exists() and not args.overwrite:
        parser.exit(2, f"{parser.prog}: error: --out: {args.out!r} exists; give --overwrite "
                       "to replace it\n")

    tables, seconds = {}, {}
    for plant in ("yaw1dof", "fourdof"):
        start = time.perf_counter()
        rep = reproduce("rao", None, args.seeds, args.duration, figures=False, plant=plant)
        seconds[plant] = time.perf_counter() - start
        tables[plant] = rep.table

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["metric", "controller", "yaw1dof", "fourdof", "fourdof_ci95_low",
                     "fourdof_ci95_high", "ratio"])
    one, four = tables["yaw1dof"], tables["fourdof"]
    for metric in four.rows():
        for column in four.stats:
            a = one.mean(column, metric) if metric in one.rows() else np.nan
            s = four.stats[column][metric]
            if not s["n"]:
                continue
            ratio = s["mean"] / a if np.isfinite(a) else np.nan
            writer.writerow([metric, NAMES.get(column, column), "" if np.isnan(a) else f"{a:.5g}",
                             f"{s['mean']:.5g}", f"{s['ci95_low']:.5g}", f"{s['ci95_high']:.5g}",
                             "" if np.isnan(ratio) else f"{ratio:.3f}"])
    if args.out is not None:
        write_text_atomic(args.out, buf.getvalue())
    print(buf.getvalue())
    wrote = f"; wrote {args.out}" if args.out is not None else ""
    print(f"{args.seeds} seeds x {args.duration:g} s: yaw1dof {seconds['yaw1dof']:.1f} s, "
          f"fourdof {seconds['fourdof']:.1f} s (compute, no figures){wrote}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
