"""A first run answers at once: what the command line imports, and what it says when it
compiles.  (The timings are in benchmarks/bench_startup.py, not here.)"""

from __future__ import annotations

import subprocess
import sys

import numba

from seapilot.cli.cache import compile_notices

HEAVY = ("numpy", "numba", "scipy", "dask", "distributed", "matplotlib", "xarray")

PROBE = """
import sys
from seapilot.cli import main
for argv in {argvs!r}:
    try:
        main(argv)
    except SystemExit:
        pass
print(sorted({{m.split(".")[0] for m in sys.modules}} & set({heavy!r})), file=sys.stderr)
"""


def _heavy_modules_after(*argvs: list[str]) -> str:
    proc = subprocess.run([sys.executable, "-c", PROBE.format(argvs=list(argvs), heavy=HEAVY)],
                          capture_output=True, text=True, timeout=120)
    return proc.stderr.strip().splitlines()[-1]


def test_import_of_the_cli_imports_no_numerics():
    assert _heavy_modules_after() == "[]"


def test_help_version_and_scenarios_import_no_numerics():
    assert _heavy_modules_after(["--help"], ["--version"], ["scenarios"],
                                ["scenarios", "--show", "template"], ["run", "--help"]) == "[]"


def test_a_compile_that_lasts_is_announced_and_a_cached_kernel_is_not():
    lines: list[str] = []

    def twice(x):
        return 2 * x

    kernel = numba.njit(twice)
    with compile_notices(lines.append, after_s=0.0):
        assert kernel(2) == 4
        assert kernel(3) == 6  # compiled once
    assert len(lines) == 2, lines
    assert lines[0].startswith("compiling the simulation kernels for ") and "twice" in lines[0]
    assert lines[1].startswith("compiled ") and lines[1].endswith(" s")
    with compile_notices(lines.append, after_s=0.0):
        kernel(4)
    assert len(lines) == 2  # nothing to compile: nothing said
    quick = numba.njit(lambda x: x + 1)
    with compile_notices(lines.append, after_s=60.0):
        assert quick(1) == 2
    assert len(lines) == 2  # a compile shorter than after_s is not reported


def test_cache_warm_runs_the_loop_of_reproduce(capsys):
    from seapilot.cli import main

    assert main(["cache", "--warm"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("lanes: the 1-DOF lane loop") and "cached in " in out
    assert main(["cache", "--all"]) == 2
    assert capsys.readouterr().err.strip() == "seapilot: error: --all: goes with --warm"


def test_cache_warm_all_covers_every_registered_ship_and_controller(capsys):
    from seapilot import registry
    from seapilot.cli.cache import combinations, warm_combinations

    pairs = combinations()
    assert len(pairs) == len(registry.names("ship")) * len(registry.names("controller"))
    assert ("kvlcc2", "asmc") in pairs and ("naval_vessel_4dof", "pid") in pairs
    lines = []
    assert warm_combinations([("mariner", "pid")], log=lines.append) == 1
    assert lines[0].startswith("mariner with pid: ready (")
    from seapilot.cli.cache import warm

    assert warm(("general",), log=lines.append) == ["general"]  # PID on the naval vessel


def test_the_console_script_freezes_the_collector_at_its_end_and_main_does_not(monkeypatch):
    import gc

    from seapilot.cli import console, main

    gc.unfreeze()
    try:
        assert main(["scenarios"]) == 0 and gc.get_freeze_count() == 0
        monkeypatch.setattr(sys, "argv", ["seapilot", "scenarios"])
        assert console() == 0 and gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()
    proc = subprocess.run([sys.executable, "-m", "seapilot.cli", "--version"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.startswith("seapilot ")


def test_cache_warm_all_reaches_the_guided_lane_loops(monkeypatch):
    # --warm --all fills the cache for a route too: each guidance law's guided lane loop,
    # on the 1-DOF and the 4-DOF plant.  The loop is not run here (a cold compile is half a
    # minute): what matters is that the entry reaches it.
    from seapilot.cli.cache import LOOPS, warm
    from seapilot.sim import fastengine

    assert {n for n in LOOPS if n.startswith("guided")} == {
        f"guided{dof}_{law}" for dof in ("", "4") for law in ("los", "ilos", "alos")}
    calls = []
    monkeypatch.setattr(fastengine, "_lane_guided_all", lambda *args: calls.append(
        args[0].size))
    lines = []
    assert warm(("guided_ilos",), log=lines.append) == ["guided_ilos"]
    # One run of each of the three controllers, each in the guided lane loop.
    assert calls == [1, 1, 1] and lines[0].startswith("guided_ilos: the 1-DOF guided lane loop")
