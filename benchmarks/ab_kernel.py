"""A/B of two versions of a plant's kernel in one process, inside the same compiled loop.

Alternating processes does not compare two trees on this project's machines: their speed
drifts by tens of per cent from one minute to the next, and five alternations have put
one tree ahead at every rank where, measured as here, the two run at the same speed.  So
this script integrates the first block of runs of one case of ``bench_general_loop.py``
(``--case``, a word of its name) with the plant's kernel of this tree and with another
version of it, taken from a file (``--other-kernel``: the kernel's module, for instance
``git show REV:src/seapilot/ships/kvlcc2.py``), optionally with another ``fastmath``
(``--other-fastmath``: a version of ``seapilot/fastmath.py`` that module then uses).  The
loop is the same compiled function in both: the kernel is its argument.  ``--rounds``
rounds of ``--reps`` calls each, alternated; the figures are run-steps per CPU second.
Both loops are compiled in memory (about ten seconds).

    git show HEAD~1:src/seapilot/ships/kvlcc2.py > /tmp/kvlcc2_before.py
    taskset -c 1 python benchmarks/ab_kernel.py --case "kvlcc2 pid" \\
        --other-kernel /tmp/kvlcc2_before.py [--rounds 8] [--reps 200]

The last line is ``ab_kernel_speedup=<this tree's best over the other's best>``.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools
# Both loops compiled in memory: the other kernel's module is made from a file here, and
# cannot be imported again by a later process loading the loop from the disk cache.
os.environ["SEAPILOT_CACHE_DIR"] = "off"

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import types  # noqa: E402
from pathlib import Path  # noqa: E402

DURATION_S = 100.0
RUNS = 8


def _module_from(path: Path, name: str, package: str,
                 fastmath: types.ModuleType | None = None) -> types.ModuleType:
    """The module of the source file ``path``, its relative imports resolved in
    ``package``; with ``fastmath``, that module in place of the package's (a kernel's
    module imports it as ``from .. import fastmath``)."""
    module = types.ModuleType(name)
    module.__package__ = package
    module.__file__ = str(path)
    source = path.read_text()
    if fastmath is not None:
        source = source.replace("from .. import fastmath", "")
        module.fastmath = fastmath
    exec(compile(source, str(path), "exec"), module.__dict__)
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", required=True, help="a word of a bench_general_loop case")
    parser.add_argument("--other-kernel", type=Path,
                        help="the other version of the kernel's module (default: this one's)")
    parser.add_argument("--other-fastmath", type=Path,
                        help="a version of seapilot/fastmath.py for the other kernel")
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--reps", type=int, default=200)
    args = parser.parse_args()
    if args.other_kernel is None and args.other_fastmath is None:
        parser.error("give --other-kernel, --other-fastmath or both")
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_general_loop import first_block

    from seapilot import kernels
    from seapilot.sim import fastengine

    name, this = first_block(args.case, RUNS, DURATION_S)
    run = fastengine.lp.run
    kernel = this[0].py_func
    own = sys.modules[kernel.__module__]
    fastmath = (None if args.other_fastmath is None else
                _module_from(args.other_fastmath, "seapilot._other_fastmath", "seapilot"))
    other_module = _module_from(args.other_kernel or Path(own.__file__),
                                own.__name__ + "_other", own.__package__, fastmath)
    other = (kernels.compiled(getattr(other_module, kernel.__name__)),) + tuple(this[1:])
    run(*other)  # compile the loop with the other kernel
    rates = {"this": [], "other": []}
    for _ in range(args.rounds):
        for key, loop_args in (("this", this), ("other", other)):
            start = time.process_time()
            for _ in range(args.reps):
                run(*loop_args)
            elapsed = time.process_time() - start
            rates[key].append(args.reps * RUNS * round(DURATION_S / 0.1) / elapsed)
    for key, values in rates.items():
        print(f"{name}, {key:5s} kernel: best {max(values):.4g}, median "
              f"{statistics.median(values):.4g} run-steps/s")
    print(f"ab_kernel_speedup={max(rates['this']) / max(rates['other']):.3f}")


if __name__ == "__main__":
    main()
