"""Where the general loop's time goes, instruction by instruction: ``perf`` samples mapped
onto the loop's own machine code.

numba's compiled code is anonymous memory to ``perf``, so ``perf report`` cannot name or
annotate it.  This script runs a child under ``perf record`` that integrates the first
block of runs of one case of ``bench_general_loop.py`` (``--case``, a word of its name)
``--reps`` times, then writes the loop's machine code (from its entry point, ``--bytes``
of it) and the entry's address.  The parent disassembles that code (``objdump``), counts
the samples that fell on each instruction and writes the annotated listing
(``--out``, default ``loop_profile.txt``: samples, offset, instruction), then prints the
hottest instructions and the share of the samples that fell in the loop, in numba's
reference counting (``NRT_incref``/``NRT_decref``) and elsewhere (Python, compiling).

A timer-based sample lands on the instruction the processor was about to retire, so a
long wait (a square root, a load that waits on stores) shows on the instruction after it.
Needs ``perf`` and ``objdump`` (Debian: ``apt-get install linux-perf binutils``).

    python benchmarks/loop_profile.py --case "kvlcc2 pid" [--reps 2000] [--top 30]

The last line is ``loop_share=<share of all samples that fell in the loop's code>``.
``--time`` runs the same block without ``perf`` and prints its speed instead, the last
line ``block_run_steps_per_s=<run-steps per CPU second of the --reps calls>``: one block
of warm data integrated again and again, a figure for A/B comparisons of the loop itself
(``bench_general_loop.py`` integrates 32 runs of 600 s, whose seas do not stay in the
processor's caches).
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core: set before numpy and numba start their pools

import argparse  # noqa: E402
import collections  # noqa: E402
import ctypes  # noqa: E402
import json  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

DURATION_S = 100.0


def child(case: str, runs: int, reps: int, code_bytes: int, out: Path | None) -> None:
    """Integrate the case's first block ``reps`` times, then dump the loop's code into
    ``out`` (without ``out``: print the speed of those calls)."""
    from bench_general_loop import first_block
    from numba.core.runtime import nrt

    from seapilot.sim import fastengine

    name, args = first_block(case, runs, DURATION_S)
    run = fastengine.lp.run
    start = time.process_time()
    for _ in range(reps):
        run(*args)
    elapsed = time.process_time() - start
    if out is None:
        run_steps = reps * runs * round(DURATION_S / 0.1)
        print(f"{name}: {reps} calls of a block of {runs} runs of {DURATION_S:g} s in "
              f"{elapsed:.2f} s of CPU")
        print(f"block_run_steps_per_s={run_steps / elapsed:.4g}")
        return
    (sig,) = [s for s in run.signatures if run.overloads[s].entry_point is not None][-1:]
    overload = run.overloads[sig]
    entry = overload.library.get_pointer_to_function(overload.fndesc.mangled_name)
    (out / "code.bin").write_bytes(ctypes.string_at(entry, code_bytes))
    counted = {name: nrt.rtsys.library.get_pointer_to_function(name)
               for name in ("NRT_incref", "NRT_decref")}
    (out / "where.json").write_text(json.dumps({"entry": entry, "nrt": counted,
                                                "case": name}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", required=True, help="a word of a bench_general_loop case")
    parser.add_argument("--runs", type=int, default=8, help="runs in the block (default 8)")
    parser.add_argument("--reps", type=int, default=2000)
    parser.add_argument("--bytes", type=int, default=400_000, dest="code_bytes",
                        help="bytes of machine code to dump from the loop's entry")
    parser.add_argument("--top", type=int, default=30, help="hottest instructions to print")
    parser.add_argument("--out", type=Path, default=Path("loop_profile.txt"))
    parser.add_argument("--time", action="store_true",
                        help="time the block's calls without perf (see above)")
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child or args.time:
        child(args.case, args.runs, args.reps, args.code_bytes, args.child)
        return
    for tool in ("perf", "objdump"):
        if shutil.which(tool) is None:
            parser.error(f"{tool} is not installed (Debian: apt-get install linux-perf "
                         "binutils)")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        # The loop compiled in the child (no disk cache): its code is then in the child's
        # memory where the dump reads it.
        env = dict(os.environ, SEAPILOT_CACHE_DIR="off")
        subprocess.run(["perf", "record", "-q", "-o", str(work / "perf.data"), "--",
                        sys.executable, __file__, "--child", str(work), "--case", args.case,
                        "--runs", str(args.runs), "--reps", str(args.reps),
                        "--bytes", str(args.code_bytes)], check=True, env=env)
        script = subprocess.run(["perf", "script", "-i", str(work / "perf.data"), "-F", "ip"],
                                check=True, capture_output=True, text=True).stdout
        where = json.loads((work / "where.json").read_text())
        listing = subprocess.run(["objdump", "-D", "-b", "binary", "-mi386:x86-64",
                                  "--no-show-raw-insn", str(work / "code.bin")],
                                 check=True, capture_output=True, text=True).stdout
    ips = [int(line, 16) for line in script.split()]
    entry = where["entry"]
    offsets = collections.Counter(ip - entry for ip in ips
                                  if 0 <= ip - entry < args.code_bytes)
    in_nrt = sum(1 for ip in ips for addr in where["nrt"].values() if 0 <= ip - addr < 32)
    instructions = [(int(m.group(1), 16), m.group(2).strip())
                    for m in re.finditer(r"^\s*([0-9a-f]+):\s+(.*)$", listing, re.MULTILINE)]
    last = max(offsets) if offsets else 0
    with args.out.open("w") as f:
        for offset, text in instructions:
            if offset > last:
                break
            f.write(f"{offsets.get(offset, 0):7d} {offset:7x} {text}\n")
    text_of = dict(instructions)
    in_loop = sum(offsets.values())
    print(f"{where['case']}: {len(ips)} samples, {in_loop} in the loop's code, {in_nrt} in "
          f"NRT_incref/NRT_decref; listing in {args.out}")
    for offset, count in offsets.most_common(args.top):
        print(f"{count:7d} {100 * count / max(in_loop, 1):5.1f} % {offset:7x} "
              f"{text_of.get(offset, '?')}")
    print(f"loop_share={in_loop / max(len(ips), 1):.3f}")


if __name__ == "__main__":
    main()
