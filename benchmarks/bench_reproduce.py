"""Where ``seapilot reproduce`` spends its time outside the simulation.

Each run is a fresh process running ``seapilot reproduce --out DIR`` (after one warm-up
run, so that the kernels are compiled and cached), wrapped so that it times the CPU of its
own phases (``time.process_time``, which a machine shared with other jobs inflates far
less than wall time): the imports, the integration (the calls of ``simulate_batch``: the
compiled lanes, or the numpy loop), the rest of ``simulate_scenario`` (the wave
synthesis), the six figures (``save_paper_figures``), ``report.html`` (``write_report``)
and the rest (the tables, the time-series CSV, the scenario TOML, the staged folder); the
parent takes the wall and CPU time of the whole process, the interpreter's start and exit
included. The command runs as the console script does (``seapilot.cli.console``; ``main``
where there is none).
The figures of docs/performance.md ("Outside the simulation")::

    taskset -c 1 nice -n 10 python benchmarks/bench_reproduce.py --repeat 3
    taskset -c 1 nice -n 10 python benchmarks/bench_reproduce.py --repeat 3 --fresh-fonts
    git archive d17a5d0 src | tar -x -C /tmp/base     # another version's sources
    taskset -c 1 nice -n 10 python benchmarks/bench_reproduce.py --repeat 3 --against /tmp/base/src

``--fresh-fonts`` gives every run an empty ``MPLCONFIGDIR``, so that matplotlib builds its
font cache again, as on a fresh machine, and first times that alone (``import
matplotlib.font_manager`` with an empty and a warm ``MPLCONFIGDIR``). ``--against SRC``
runs the same from ``SRC`` and from this tree's ``src`` (each on ``PYTHONPATH``), in turn,
then says whether the two wrote the same files byte for byte (``report.html`` without its
date and folder lines). The last line is ``reproduce_non_sim_s=<the least of this tree's
CPU time minus its CPU time in simulate_batch>``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import json, sys, time
start = time.process_time()
out, record = sys.argv[1], sys.argv[2]
spent = {}

def wrap(module, name, key):
    original = getattr(module, name)

    def timed(*args, **kwargs):
        t0 = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            spent[key] = spent.get(key, 0.0) + time.process_time() - t0

    setattr(module, name, timed)
    return original, timed

import seapilot.cli as cli
import seapilot.io.plotting as plotting
import seapilot.studies.reproduce as reproduce
import seapilot.studies.runner as runner

wrap(runner, "simulate_batch", "simulate_batch")
wrap(reproduce, "simulate_scenario", "simulate_scenario")
original, timed = wrap(plotting, "save_paper_figures", "figures")
if getattr(reproduce, "save_paper_figures", None) is original:  # imported by name
    reproduce.save_paper_figures = timed
wrap(reproduce, "write_report", "report")
spent["imports"] = time.process_time() - start
sys.argv = ["seapilot", "reproduce", "--out", out]
status = getattr(cli, "console", cli.main)()  # as the console script (main before it)
spent["total"] = time.process_time() - start
with open(record, "w") as f:
    json.dump({"status": status, **spent}, f)
sys.exit(status)
"""

PHASES = ("imports", "simulate_batch", "waves", "figures", "report", "other")


def run_once(src: str | None, out: Path, fresh_fonts: bool) -> dict[str, float]:
    """One fresh process of ``seapilot reproduce --out out``: its phases and wall time."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for var in ("NUMBA_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                "MKL_NUM_THREADS"):
        env[var] = "1"
    if src is not None:
        env["PYTHONPATH"] = src
    with tempfile.TemporaryDirectory(prefix="seapilot-bench-") as scratch:
        if fresh_fonts:
            env["MPLCONFIGDIR"] = os.path.join(scratch, "mpl")
        record = os.path.join(scratch, "phases.json")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", CHILD, str(out), record], env=env, check=True,
                       stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
        with open(record) as f:
            spent = json.load(f)
    if spent["status"] != 0:
        raise SystemExit(f"seapilot reproduce exited {spent['status']}")
    phases = {"wall": wall, "cpu": cpu, "imports": spent["imports"],
              "simulate_batch": spent["simulate_batch"],
              "waves": spent["simulate_scenario"] - spent["simulate_batch"],
              "figures": spent["figures"], "report": spent["report"]}
    phases["other"] = spent["total"] - phases["imports"] - spent["simulate_scenario"] \
        - phases["figures"] - phases["report"]
    phases["start_exit"] = cpu - spent["total"]
    phases["non_sim"] = cpu - phases["simulate_batch"]
    return phases


def font_cache(repeat: int) -> None:
    """Wall and CPU time of importing ``matplotlib.font_manager`` with an empty
    ``MPLCONFIGDIR`` (matplotlib reads every font file and writes its font list) and with a
    warm one, in turn; the least of each, and how many fonts there were."""
    with tempfile.TemporaryDirectory(prefix="seapilot-fonts-") as scratch:
        warm = {**os.environ, "MPLCONFIGDIR": os.path.join(scratch, "warm")}
        code = ("import matplotlib.font_manager as fm; print(len(fm.fontManager.ttflist), "
                "len(fm.fontManager.afmlist), len(fm.findSystemFonts()))")
        fonts = subprocess.run([sys.executable, "-c", code], env=warm, check=True,
                               capture_output=True, text=True).stdout.split()
        times: dict[str, list[tuple[float, float]]] = {"empty": [], "warm": []}
        for i in range(repeat):
            for label in times:
                env = warm if label == "warm" else {
                    **os.environ, "MPLCONFIGDIR": os.path.join(scratch, f"empty{i}")}
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                start = time.perf_counter()
                subprocess.run([sys.executable, "-c", "import matplotlib.font_manager"],
                               env=env, check=True)
                wall = time.perf_counter() - start
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                times[label].append((wall, (after.ru_utime + after.ru_stime)
                                     - (before.ru_utime + before.ru_stime)))
    least = {label: (min(w for w, _ in t), min(c for _, c in t)) for label, t in times.items()}
    print(f"import matplotlib.font_manager, least of {repeat}: empty MPLCONFIGDIR wall "
          f"{least['empty'][0]:.3f} s, CPU {least['empty'][1]:.3f} s; warm wall "
          f"{least['warm'][0]:.3f} s, CPU {least['warm'][1]:.3f} s; the font list: "
          f"{fonts[0]} TrueType and {fonts[1]} AFM fonts, {fonts[2]} of them the system's")


def series(versions: dict[str, tuple[str | None, Path]], repeat: int,
           fresh_fonts: bool) -> dict[str, list[dict[str, float]]]:
    """``repeat`` timed runs of each version after a warm-up of each, taken in turn (so that
    a load that comes and goes weighs on both alike), each printed on one line; then the
    least of each."""
    for src, out in versions.values():
        run_once(src, out, fresh_fonts=False)  # compiles and caches the kernels if need be
    runs: dict[str, list[dict[str, float]]] = {label: [] for label in versions}
    for _ in range(repeat):
        for label, (src, out) in versions.items():
            phases = run_once(src, out, fresh_fonts)
            runs[label].append(phases)
            print(f"{label}: wall {phases['wall']:.2f} s, CPU {phases['cpu']:.2f} s = start and "
                  f"exit {phases['start_exit']:.2f} + "
                  + " + ".join(f"{name} {phases[name]:.2f}" for name in PHASES)
                  + f"; outside simulate_batch {phases['non_sim']:.2f} s", flush=True)
    for label, taken in runs.items():
        print(f"{label}: least of {repeat}: wall {min(p['wall'] for p in taken):.2f} s, CPU "
              f"{min(p['cpu'] for p in taken):.2f} s, outside simulate_batch "
              f"{min(p['non_sim'] for p in taken):.2f} s of CPU; "
              + ", ".join(f"{name} {min(p[name] for p in taken):.2f}"
                          for name in ("start_exit", *PHASES)))
    return runs


def _comparable(path: Path) -> bytes:
    data = path.read_bytes()
    if path.name != "report.html":
        return data
    return b"\n".join(line for line in data.split(b"\n")
                      if not line.startswith((b"<tr><td>date</td>", b"<tr><td>folder</td>")))


def same_files(a: Path, b: Path) -> str:
    """Which files of two results folders differ (``report.html``: but its date and folder)."""
    names = sorted({p.name for p in a.iterdir()} | {p.name for p in b.iterdir()})
    differ = [n for n in names if not ((a / n).is_file() and (b / n).is_file()
                                       and _comparable(a / n) == _comparable(b / n))]
    return (f"{len(names) - len(differ)} of {len(names)} files the same byte for byte"
            + (f"; differ: {', '.join(differ)}" if differ else ""))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--fresh-fonts", action="store_true",
                        help="an empty MPLCONFIGDIR for every timed run")
    parser.add_argument("--against", metavar="SRC", default=None,
                        help="another version's src folder, timed in turn with this one")
    args = parser.parse_args()
    here = str(Path(__file__).resolve().parents[1] / "src")
    with tempfile.TemporaryDirectory(prefix="seapilot-reproduce-") as scratch:
        ours, theirs = Path(scratch) / "this", Path(scratch) / "other"
        versions = {"this": (here if args.against else None, ours)}
        if args.against:
            versions = {"other": (args.against, theirs), **versions}
        if args.fresh_fonts:
            font_cache(max(args.repeat, 5))
        runs = series(versions, args.repeat, args.fresh_fonts)
        if args.against:
            print(same_files(theirs, ours))
    print(f"reproduce_non_sim_s={min(p['non_sim'] for p in runs['this']):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
