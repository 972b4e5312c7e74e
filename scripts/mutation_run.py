"""Mutation testing with a tool: mutmut over the modules that are not compiled.

``scripts/mutate.py`` keeps a hand-written list of mutants, now only for the numba-compiled
kernel modules (:func:`kernel_modules`): mutmut wraps every function of a
mutated module in a Python trampoline, which numba cannot compile.  Every other module is
mutated here by mutmut (https://github.com/boxed/mutmut, version :data:`MUTMUT_VERSION`),
which generates the mutants itself (operators, numbers, strings, arguments, ``None``
returns...) instead of a list kept by hand.

Each module is mutated on its own, in a copy of ``src/``, ``tests/`` and
``pyproject.toml`` in a temporary folder (the working tree is never touched), with the test
files of :data:`MODULES` as its selection; mutmut then runs, for each mutant, only the
tests of that selection that call the mutated function (it records which do in a first,
clean run).  ``CI=true`` (hypothesis replays its fixed examples, so a kill is repeatable),
one worker, and the shared compiled-kernel cache (the kernel sources are not mutated, so
the cached kernels are loaded, never recompiled).

Usage (from the repository root)::

    pip install mutmut==3.8.1                       # not in the test extra
    nice -n 15 python scripts/mutation_run.py       # every module of MODULES
    nice -n 15 python scripts/mutation_run.py units.py sim/metrics.py   # some
    python scripts/mutation_run.py --list           # the modules and their tests
    python scripts/mutation_run.py units.py --json out.json --keep /tmp/mm
    python scripts/mutation_run.py units.py --recheck /tmp/mm   # survivors, current tests

A survivor is either killed by a new test or, when no test can tell it from the original,
listed in :data:`EQUIVALENT` with the reason (then it does not count in the score).
``docs/testing.md`` has the modules, the score and every survivor.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MUTMUT_VERSION = "3.8.1"
SURVIVORS = "tests/test_survivors.py"

# Module (under src/seapilot) -> the test files and node ids that watch it: fast, aimed at
# what the module does.  The doctests of every module run too (mutmut keeps the docstrings).
DOCTESTS = "tests/test_api.py::test_doctests"
MODULES: dict[str, tuple[str, ...]] = {
    "units.py": ("tests/test_verdict.py", "tests/test_metrics.py", DOCTESTS),
    "seeding.py": ("tests/test_waves.py", "tests/test_wind.py", DOCTESTS),
    "bounds.py": ("tests/test_scenario_bounds.py", "tests/test_wind.py", DOCTESTS),
    "names.py": ("tests/test_hardening.py",
                 "tests/test_security_paths.py::test_a_derived_name_keeps_what_is_safe_and_drops_the_rest",
                 "tests/test_security_paths.py::test_a_safe_name_is_one_plain_path_part",
                 DOCTESTS),
    "sim/metrics.py": ("tests/test_metrics.py", DOCTESTS),
    # Not the headless-browser test: it needs chromium (.ci/run installs it).
    "io/report.py": ("tests/test_report.py", DOCTESTS, "-k", "not chromium"),
    "live/nmea.py": tuple(f"tests/test_live.py::test_{name}" for name in (
        "checksum_and_sentence_agree_with_the_standard_example", "rejections_are_classified",
        "commands_decode_with_nmea_signs", "any_text_is_a_command_or_a_classified_rejection",
        "every_emitted_sentence_parses_with_pynmea2_and_says_the_state",
        "mwv_gives_the_apparent_wind_and_rmc_the_current_s_set")) + (DOCTESTS,),
    # The criteria's own tests (the runs of every ship take minutes a mutant).
    "studies/criteria.py": ("tests/test_verdict.py", "-k", "overshoot or binomial or clopper or "
                            "steering_gear or stopping or course_keeping or l_over_v or worse"),
    "studies/verdict.py": ("tests/test_verdict.py", "-k", "overshoot or binomial or clopper or "
                           "steering_gear or stopping or course_keeping or l_over_v or worse"),
    # Not run yet (the hand list's E, K and SC mutants stand for them until they are).
    "sim/engine.py": ("tests/test_core.py", "tests/test_engine.py", "tests/test_steering.py",
                      "tests/test_controllers.py", "tests/test_hardening.py"),
    "studies/campaign.py": ("tests/test_campaign.py",),
    "studies/sweep.py": ("tests/test_campaign.py",),
    "io/campaignfiles.py": ("tests/test_campaign.py",),
    "io/scenario.py": ("tests/test_scenario_bounds.py",
                       "tests/test_cli.py::test_bad_scenario_one_line_exit_2_no_output",
                       "tests/test_beyond.py::test_bad_new_sections_one_line_exit_2", DOCTESTS),
}

# Where only part of a module is mutated: module -> the top-level functions and classes
# that are (the others are fenced off with mutmut's "# pragma: no mutate" in the copy).
# criteria.py and verdict.py: the criteria (the overshoot limits, the intervals, the
# steering gear's closed form, the course-keeping thresholds; the stop and the worse side of
# the driver), not the records, the runs, files and figures: the 2000 mutants of all of them
# would take many hours on two shared cores.
FUNCTIONS: dict[str, tuple[str, ...]] = {
    "studies/criteria.py": ("overshoot_limits_deg", "binomial_interval",
                            "steering_gear_time_analytic", "CourseKeepingThresholds"),
    "studies/verdict.py": ("stopping_track_reach", "_worse"),
    # report.py: the Table 2 comparison (cells, grades, the MARE), not the page's markup.
    "io/report.py": ("_number", "format_cell", "_grade", "_comparison_section"),
}

# Mutants no test can tell from the original: name -> (a line of the mutant's diff, why).
# The diff line guards against a stale entry (mutmut numbers the mutants of a function in
# order, so an edit of the function renumbers them): a mismatch is reported, not trusted.
_FLOAT_STATES = ("the engine's states are float64 arrays, so asarray(dtype=float) and "
                 "asarray() return the same array")
_OTHER_FLOAT = ("one operand stays float64, so a - b is float64 for any numeric a, b "
                "(and summarise converts to float again)")
_NUMBERS = ("for numbers (the runs' metrics), the mean and ddof-1 standard deviation of an "
            "int or bool array equal those of its float64 copy")
EQUIVALENT: dict[str, tuple[str, str]] = {
    "seapilot.studies.criteria.x_overshoot_limits_deg__mutmut_5": (
        "+    if l_over_v_s <= 10.0:", "the bands meet at 10 s: 5 + 0.5 * 10 = 10 and "
        "17.5 + 0.75 * 10 = 25, either side gives the same limits"),
    "seapilot.studies.criteria.x_overshoot_limits_deg__mutmut_9": (
        "+    if l_over_v_s <= 30.0:", "the bands meet at 30 s: 5 + 15 = 20 and 17.5 + 22.5 = 40"),
    "seapilot.studies.criteria.x_steering_gear_time_analytic__mutmut_9": (
        "+    if knee < e1:", "at R t_c = e1 both branches give (2 from - e1) / R + t_c ln 1 = "
        "(from + to) / R"),
    "seapilot.studies.verdict.x_stopping_track_reach__mutmut_18": (
        "+    u = np.asarray(u, dtype=None)", _FLOAT_STATES),
    "seapilot.studies.verdict.x_stopping_track_reach__mutmut_20": (
        "+    u = np.asarray(u, )", _FLOAT_STATES),
    "seapilot.studies.verdict.x_stopping_track_reach__mutmut_45": (
        "dtype=None),", _FLOAT_STATES),
    "seapilot.studies.verdict.x_stopping_track_reach__mutmut_47": (
        "np.asarray(plant.heading(run.states), ),", _FLOAT_STATES),
    "seapilot.sim.metrics.x_speed_loss_kn__mutmut_3": (
        "+    u = np.asarray(result.surge_speed_m_s, dtype=None)", _FLOAT_STATES),
    "seapilot.sim.metrics.x_speed_loss_kn__mutmut_5": (
        "+    u = np.asarray(result.surge_speed_m_s, )", _FLOAT_STATES),
    **{f"seapilot.sim.metrics.x_paired_difference__mutmut_{n}": (line, _OTHER_FLOAT)
       for n, line in ((3, "np.asarray(a, dtype=None)"), (5, "np.asarray(a, ),"),
                       (7, "np.asarray(b, dtype=None)"), (9, "np.asarray(b, )"))},
    "seapilot.sim.metrics.x_summarise__mutmut_3": (
        "+    v = np.asarray(values, dtype=None)", _NUMBERS),
    "seapilot.sim.metrics.x_summarise__mutmut_5": ("+    v = np.asarray(values, )", _NUMBERS),
    "seapilot.io.report.x_format_cell__mutmut_6": (
        '"XXXX":', "float() of an empty or blank string raises, so value is None (and the "
        "text returned) whenever text.strip() is empty"),
    "seapilot.live.nmea.x_parse__mutmut_47": (
        "+    if star <= 0 or", "line[0] is '$' or '!' by then, so a star is never at 0"),
    "seapilot.live.nmea.x_parse__mutmut_48": (
        "+    if star < 1 or", "line[0] is '$' or '!' by then, so a star is never at 0"),
    "seapilot.sim.metrics.x_rudder_rate__mutmut_5": (
        "+    return np.diff(result.rudder_rad, ) / result.dt_s", "np.diff's default axis is -1"),
    "seapilot.sim.metrics.x_rudder_psd__mutmut_13": (
        "x.shape[+1]", "x is 2-D (atleast_2d of one run or runs x samples): axis 1 is -1"),
    "seapilot.sim.metrics.x_rudder_psd__mutmut_23": (
        "nperseg=nperseg, )", "welch's default axis is -1"),
    "seapilot.sim.metrics.x_rudder_psd__mutmut_24": (
        "axis=+1)", "x is 2-D (atleast_2d of one run or runs x samples): axis 1 is -1"),
}

STATUS_KILLED = ("killed", "timeout")


def kernel_modules() -> set[str]:
    """Paths under src/seapilot of the compiled modules (which mutmut must not wrap): the
    modules that the engine's compiled functions and every registered ship's and
    controller's kernel spec depend on (seapilot.jitcache.dependency_modules)."""
    sys.path.insert(0, str(ROOT / "src"))
    import importlib

    from numba.core.dispatcher import Dispatcher

    from seapilot import kernels, registry
    from seapilot.errors import ConfigError
    from seapilot.io.scenario import load_scenario
    from seapilot.jitcache import dependency_modules
    from seapilot.sea import waves

    functions = [waves._phasor_kernel()]
    for name in ("sim.fastengine", "sim.loop", "sim.stepper", "envs.outcome"):
        module = importlib.import_module(f"seapilot.{name}")
        functions += [v for v in vars(module).values() if isinstance(v, Dispatcher)]
    base = load_scenario("liu2019")
    for ship in registry.names("ship"):
        try:
            scenario = base.with_overrides(vessel={"model": ship})
        except ConfigError:  # a library ship: not the naval vessel's RAO
            scenario = base.with_overrides(vessel={"model": ship}, sea={"moment": "wave_shaped"})
        functions.append(kernels.plant_kernel(scenario.plant()).derivative)
        for controller in registry.names("controller"):
            spec = kernels.controller_kernel(scenario.controller(controller))
            functions += [spec.command, spec.state_rate, spec.project, spec.update]
    modules = {m for f in functions for m in dependency_modules(f)}
    return {m.partition(".")[2].replace(".", "/") + ".py" for m in modules}


def _work_copy(work: Path, module: str) -> None:
    for name in ("src", "tests"):
        shutil.copytree(ROOT / name, work / name,
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    _write_config(work, module)
    if module in FUNCTIONS:
        path = work / "src" / "seapilot" / module
        path.write_text(fence(path.read_text(encoding="utf-8"), FUNCTIONS[module]),
                        encoding="utf-8")


def _write_config(work: Path, module: str) -> None:
    """The repository's pyproject.toml with mutmut's section for ``module``."""
    config = "\n".join([
        "", "[tool.mutmut]",
        'source_paths = ["src/"]',
        f'only_mutate = ["src/seapilot/{module}"]',
        "pytest_add_cli_args_test_selection = " + json.dumps([*MODULES[module], SURVIVORS]),
        'pytest_add_cli_args = ["-p", "no:cacheprovider"]',
        "use_git_change_detection = false", ""])
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    (work / "pyproject.toml").write_text(text + config, encoding="utf-8")


def fence(source: str, keep: tuple[str, ...]) -> str:
    """``source`` with every top-level function and class not in ``keep`` between
    ``# pragma: no mutate start`` and ``end`` lines (mutmut then leaves it alone)."""
    lines = source.splitlines(keepends=True)
    tree = ast.parse(source)
    missing = set(keep) - {n.name for n in tree.body if hasattr(n, "name")}
    if missing:
        raise ValueError(f"FUNCTIONS names what the module does not define: {sorted(missing)}")
    inserts = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef) and node.name not in keep:
            first = min([node.lineno] + [d.lineno for d in node.decorator_list])
            inserts += [(first - 1, "# pragma: no mutate start\n"),
                        (node.end_lineno, "# pragma: no mutate end\n")]
    for index, text in sorted(inserts, reverse=True):
        lines.insert(index, text)
    return "".join(lines)


def _env() -> dict[str, str]:
    env = dict(os.environ, CI="true", MPLBACKEND="Agg")
    env.pop("PYTHONPATH", None)
    return env


def _mutmut(work: Path, *args: str, log=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=work, env=_env(),
                          stdout=log or subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def run_module(module: str, keep: Path | None = None, log=print) -> dict:
    """mutmut over one module; its mutants' names, statuses and (survivors) diffs."""
    tests = MODULES[module]
    if keep is None:
        work = Path(tempfile.mkdtemp(prefix="seapilot-mutmut-"))
    else:
        work = keep / module.replace("/", "_")
        shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True, exist_ok=True)
    try:
        _work_copy(work, module)
        start = time.monotonic()
        with open(work / "mutmut-run.log", "w") as fh:
            proc = _mutmut(work, "run", "--max-children", "1", log=fh)
        took = time.monotonic() - start
        statuses = _statuses(work)
        if proc.returncode != 0 and not any(v in STATUS_KILLED for v in statuses.values()):
            tail = (work / "mutmut-run.log").read_text(errors="replace")[-3000:]
            raise RuntimeError(f"mutmut failed on {module}:\n{tail}")
        mutants = []
        for name, status in sorted(statuses.items(), key=lambda kv: _order(kv[0])):
            entry = {"name": name, "status": status}
            if entry["status"] not in STATUS_KILLED:
                entry["diff"] = _diff(work, name)
                eq = EQUIVALENT.get(name)
                if eq is not None:
                    if eq[0] in entry["diff"]:
                        entry["status"] = "equivalent"
                        entry["reason"] = eq[1]
                    else:
                        entry["stale_equivalence"] = eq[1]
            mutants.append(entry)
        summary = _count(mutants)
        log(f"{module}: {summary['mutants']} mutants, {summary['killed']} killed, "
            f"{summary['survived']} survived, {summary['equivalent']} equivalent "
            f"({took:.0f} s)")
        return {"module": module, "tests": list(tests), "seconds": round(took),
                "summary": summary, "mutants": mutants}
    finally:
        if keep is None:
            shutil.rmtree(work, ignore_errors=True)


def _order(name: str):
    head, _, n = name.rpartition("__mutmut_")
    return head, int(n)


def _diff(work: Path, name: str) -> str:
    shown = _mutmut(work, "show", name).stdout
    return "\n".join(line for line in shown.splitlines()
                     if line.startswith(("+", "-")) and not line.startswith(("+++", "---")))


def _count(mutants: list[dict]) -> dict:
    killed = sum(m["status"] in STATUS_KILLED for m in mutants)
    equivalent = sum(m["status"] == "equivalent" for m in mutants)
    survived = len(mutants) - killed - equivalent
    judged = killed + survived
    return {"mutants": len(mutants), "killed": killed, "survived": survived,
            "equivalent": equivalent,
            "score_percent": round(100.0 * killed / judged, 1) if judged else None}


def recheck(module: str, work: Path, log=print) -> list[dict]:
    """The survivors of a kept run, run again by mutmut with the repository's current
    tests (after tests were written for them): mutmut records which tests call which
    function anew, then runs only the named mutants."""
    for dest in (work / "tests", work / "mutants" / "tests"):
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(ROOT / "tests", dest, ignore=shutil.ignore_patterns("__pycache__"))
    (work / "mutants" / "mutmut-stats.json").unlink(missing_ok=True)
    _write_config(work, module)
    before = _statuses(work)
    names = sorted((n for n, status in before.items() if status not in STATUS_KILLED),
                   key=_order)
    if not names:
        return []
    with open(work / "mutmut-recheck.log", "w") as fh:
        _mutmut(work, "run", "--max-children", "1", *names, log=fh)
    after = _statuses(work)
    found = []
    for name in names:
        entry = {"name": name, "status": after.get(name, "not checked")}
        if entry["status"] not in STATUS_KILLED:
            entry["diff"] = _diff(work, name)
            eq = EQUIVALENT.get(name)
            if eq is not None and eq[0] in entry["diff"]:
                entry["status"], entry["reason"] = "equivalent", eq[1]
        found.append(entry)
        log(f"{name}: {entry['status']}")
    return found


def _statuses(work: Path) -> dict[str, str]:
    shown = _mutmut(work, "results", "--all", "true").stdout
    return {n: s.strip() for n, s in re.findall(r"^\s*(\S+__mutmut_\d+): (.+)$", shown, re.M)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", metavar="MODULE",
                        help="modules under src/seapilot (default: all of MODULES)")
    parser.add_argument("--list", action="store_true", help="list the modules and their tests")
    parser.add_argument("--json", type=Path, help="write the results to this file")
    parser.add_argument("--keep", type=Path, help="keep the work folders under this folder")
    parser.add_argument("--recheck", type=Path, metavar="KEEP",
                        help="apply each survivor of the runs kept under KEEP and run its "
                             "module's tests again (the repository's current tests)")
    args = parser.parse_args(argv)
    kernels = kernel_modules()
    clash = sorted(kernels & set(MODULES))
    if clash:
        parser.error(f"compiled modules cannot be mutated by mutmut: {', '.join(clash)}")
    modules = args.modules or list(MODULES)
    unknown = [m for m in modules if m not in MODULES]
    if unknown:
        parser.error(f"unknown module {unknown[0]!r}; one of: {', '.join(MODULES)}")
    if args.list:
        for m in modules:
            print(f"{m}: {' '.join(MODULES[m])}")
        return 0
    try:
        import mutmut
    except ImportError:
        parser.error(f"mutmut is not installed: pip install mutmut=={MUTMUT_VERSION}")
    if mutmut.__version__ != MUTMUT_VERSION:
        print(f"note: mutmut {mutmut.__version__}, the documented run used {MUTMUT_VERSION}")
    if args.recheck:
        rechecked = {m: recheck(m, args.recheck / m.replace("/", "_")) for m in modules
                     if (args.recheck / m.replace("/", "_") / "mutants").is_dir()}
        if args.json:
            args.json.write_text(json.dumps(rechecked, indent=1) + "\n", encoding="utf-8")
        left = [x for r in rechecked.values() for x in r if x["status"] == "survived"]
        print(f"rechecked {sum(map(len, rechecked.values()))} survivors: {len(left)} survive")
        return 0 if not left else 1
    results = []
    for m in modules:
        results.append(run_module(m, keep=args.keep))
        if args.json:  # after each module: a long run that is stopped keeps what it did
            args.json.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    total = _count([x for r in results for x in r["mutants"]])
    print(f"total: {total['killed']} of {total['killed'] + total['survived']} non-equivalent "
          f"mutants killed ({total['score_percent']} %), {total['equivalent']} equivalent")
    for r in results:
        for x in r["mutants"]:
            if x["status"] not in (*STATUS_KILLED, "equivalent"):
                print(f"  {x['status']}: {x['name']}")
                for line in x.get("diff", "").splitlines():
                    print(f"      {line}")
    return 0 if total["survived"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
