"""Instructions per run-step of the general loop, counted by valgrind: a figure that does
not move with the machine's load (its timings here vary up to twofold from one minute to
the next).

For one case of ``bench_general_loop.py`` (``--case``, a word of its name), this runs
itself twice under ``valgrind --tool=cachegrind --cache-sim=no``: each child integrates the
case's first block of runs (``--runs``, 100 s) once to compile or load it, then calls the
loop ``--reps`` times, the second child twice as often; the difference of the two
instruction counts over the difference of run-steps is what one run-step of the compiled
loop costs (Python and the imports cancel out).  A first child compiles the loop into the
kernel cache for valgrind's processor, so that both counted children load it from there.
Needs ``valgrind`` (Debian: ``apt-get install valgrind``); about three minutes of CPU per
child.

    python benchmarks/loop_instructions.py --case "kvlcc2 pid" [--runs 4] [--reps 20]

The last line is ``loop_instructions_per_run_step=<count>``.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

DURATION_S = 100.0


def child(case: str, runs: int, reps: int) -> None:
    """Integrate the case's first block ``reps`` times after one call (under valgrind)."""
    from bench_general_loop import first_block

    from seapilot.sim import fastengine

    _, args = first_block(case, runs, DURATION_S)
    run = fastengine.lp.run
    for _ in range(reps):
        run(*args)


def count(case: str, runs: int, reps: int, out: Path) -> int:
    """The instructions valgrind counts in a child of ``reps`` loop calls."""
    env = dict(os.environ, PYTHONHASHSEED="0")
    subprocess.run(["valgrind", "--tool=cachegrind", "--cache-sim=no",
                    f"--cachegrind-out-file={out}", sys.executable, __file__, "--child",
                    "--case", case, "--runs", str(runs), "--reps", str(reps)],
                   check=True, env=env, capture_output=True)
    summary = re.search(r"^summary: (\d+)", out.read_text(), re.MULTILINE)
    return int(summary.group(1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", required=True, help="a word of a bench_general_loop case")
    parser.add_argument("--runs", type=int, default=4, help="runs in the block (default 4)")
    parser.add_argument("--reps", type=int, default=20)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.case, args.runs, args.reps)
        return
    if shutil.which("valgrind") is None:
        parser.error("valgrind is not installed (Debian: apt-get install valgrind)")
    with tempfile.TemporaryDirectory() as tmp:
        count(args.case, args.runs, 0, Path(tmp) / "warm")
        low = count(args.case, args.runs, args.reps, Path(tmp) / "low")
        high = count(args.case, args.runs, 2 * args.reps, Path(tmp) / "high")
    run_steps = args.reps * args.runs * round(DURATION_S / 0.1)
    print(f"{args.case}: {low} and {high} instructions for {args.reps} and {2 * args.reps} "
          f"calls of {args.runs} runs of {DURATION_S:g} s")
    print(f"loop_instructions_per_run_step={(high - low) / run_steps:.0f}")


if __name__ == "__main__":
    main()
