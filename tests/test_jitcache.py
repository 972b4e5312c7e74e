"""The compiled-code cache follows every kernel source: an edit is never served stale."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import seapilot
from seapilot import jitcache
from seapilot.cli import cache as cache_cli
from seapilot.sea import waves
from seapilot.sim import fastengine, loop

PACKAGE = Path(seapilot.__file__).resolve().parent

# Rudder effectiveness halved in the plant's equation, which the compiled engine inlines.
KERNEL_LINE = "return a1 * r + a2 * r * np.abs(r) + a3 * delta + a4 * d"
EDITED_LINE = "return a1 * r + a2 * r * np.abs(r) + 0.5 * a3 * delta + a4 * d"

# A package of five modules: seapilot's own jitcache, a kernel, a compiled function in
# another module that inlines it -- the shape of fastengine inlining
# vessel.yaw_acceleration --, a loop that takes a kernel as its argument (the shape of
# sim.loop.run, specialised on each component's kernels) and an unrelated kernel module,
# at a compile cost of about a second instead of the whole engine's.
GAIN = """from .jitcache import inline_jit


@inline_jit()
def gain(x):
    return 2.0 * x
"""
LOOP = """from .jitcache import kernel_jit
from .gain import gain


@kernel_jit()
def loop(x):
    return gain(x) + 1.0
"""
APPLY = """from .jitcache import kernel_jit


@kernel_jit()
def apply(f, x):
    return f(x) - 1.0
"""
OTHER = """from .jitcache import kernel_jit


@kernel_jit()
def other(x):
    return x * x
"""
# The same two modules with numba's own decorators (the cache keyed on loop.py alone).
GAIN_NUMBA = GAIN.replace("from .jitcache import inline_jit", "import numba").replace(
    "@inline_jit()", '@numba.njit(inline="always")')
LOOP_NUMBA = LOOP.replace("from .jitcache import kernel_jit", "import numba").replace(
    "@kernel_jit()", "@numba.njit(cache=True)")

SCRIPT = """
import json
from seapilot import jitcache
from seapilot.loop import loop

value = loop(1.0)
out = {"cache": str(jitcache.cache_dir(loop)), "value": value,
       "hits": sum(loop.stats.cache_hits.values()),
       "misses": sum(loop.stats.cache_misses.values())}
try:
    from seapilot.apply import apply
    from seapilot.gain import gain
    from seapilot.other import other
except ImportError:  # the numba-only variant has neither
    pass
else:
    out.update(applied=apply(gain, 1.0), other=apply(other, 3.0),
               apply_hits=sum(apply.stats.cache_hits.values()),
               apply_misses=sum(apply.stats.cache_misses.values()))
print(json.dumps(out))
"""


def _tiny_package(root: Path, gain: str, loop: str, extra: bool = True) -> Path:
    pkg = root / "src" / "seapilot"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text('"""Modules of seapilot, for the cache test."""\n')
    shutil.copy(PACKAGE / "jitcache.py", pkg / "jitcache.py")
    (pkg / "gain.py").write_text(gain)
    (pkg / "loop.py").write_text(loop)
    if extra:
        (pkg / "apply.py").write_text(APPLY)
        (pkg / "other.py").write_text(OTHER)
    return pkg.parent


def _run(src: Path, cache_root: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), SEAPILOT_CACHE_DIR=str(cache_root))
    env.pop("NUMBA_CACHE_DIR", None)  # numba's own cache beside the copied sources
    proc = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                          text=True, timeout=300, cwd=src)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _edit(src: Path, old: str, new: str, module: str = "gain") -> None:
    path = src / "seapilot" / f"{module}.py"
    text = path.read_text()
    assert text.count(old) == 1
    path.write_text(text.replace(old, new))


def test_compiled_code_follows_an_edit_to_an_inlined_kernel(tmp_path):
    """Each run is a new process on one cache root: unchanged sources load the machine
    code from disk, an edit to the inlined kernel's module (not the caller's) compiles
    anew and gives the new result, and the reverted source finds its folder again."""
    src = _tiny_package(tmp_path, GAIN, LOOP)
    root = tmp_path / "cache"
    first = _run(src, root)
    assert (first["value"], first["hits"]) == (3.0, 0) and first["misses"] >= 1
    again = _run(src, root)
    assert (again["value"], again["cache"], again["misses"]) == (3.0, first["cache"], 0)
    assert again["hits"] >= 1  # from disk
    _edit(src, "2.0 * x", "3.0 * x")
    edited = _run(src, root)
    assert edited["value"] == 4.0 and edited["cache"] != first["cache"]
    assert edited["hits"] == 0
    _edit(src, "3.0 * x", "2.0 * x")
    back = _run(src, root)
    assert (back["value"], back["cache"], back["misses"]) == (3.0, first["cache"], 0)


def test_a_loop_taking_kernels_recompiles_only_the_specialisation_of_the_edited_one(tmp_path):
    """``apply(f, x)`` is specialised on each kernel ``f`` it is given (as sim.loop.run is
    on a component's kernels): an edit to ``other.py`` recompiles ``apply(other, .)`` and
    loads ``apply(gain, .)`` and ``loop`` from disk."""
    src = _tiny_package(tmp_path, GAIN, LOOP)
    root = tmp_path / "cache"
    first = _run(src, root)
    assert (first["applied"], first["other"], first["apply_misses"]) == (1.0, 8.0, 2)
    _edit(src, "x * x", "x * x * x", module="other")
    edited = _run(src, root)
    assert (edited["applied"], edited["other"]) == (1.0, 26.0)
    assert (edited["apply_hits"], edited["apply_misses"]) == (1, 1)
    assert (edited["hits"], edited["misses"]) == (1, 0)  # loop does not use other.py


def test_numba_own_cache_serves_the_edit_stale(tmp_path):
    """The failure the cache exists for, in the same setup: with ``cache=True`` numba keys
    ``loop`` on loop.py alone and, after the edit to gain.py, runs the old kernel."""
    src = _tiny_package(tmp_path, GAIN_NUMBA, LOOP_NUMBA, extra=False)
    assert _run(src, tmp_path / "cache")["value"] == 3.0
    _edit(src, "2.0 * x", "3.0 * x")
    assert _run(src, tmp_path / "cache")["value"] == 3.0  # stale: the edit gives 4.0


def test_the_real_engine_is_keyed_on_the_modules_its_loops_use(monkeypatch):
    """The lane loop's key covers the plant equation and the sliding-mode kernels, not a
    library ship's module; an edit to vessel.py changes it and leaves the KVLCC2 kernel's
    key alone."""
    from seapilot.ships import kvlcc2

    lane = set(jitcache.dependency_modules(fastengine._lane_all))
    assert {"seapilot.models.vessel", "seapilot.control.controllers", "seapilot.angles",
            "seapilot.fastmath", "seapilot.models.steering", "seapilot.sim.fastengine"} <= lane
    assert "seapilot.ships.kvlcc2" not in lane
    general = set(jitcache.dependency_modules(loop.run))
    assert {"seapilot.control.sensors", "seapilot.sea.wind", "seapilot.sea.current"} <= general
    assert "seapilot.ships.kvlcc2" not in general  # it comes in as the loop's argument
    ship = set(jitcache.dependency_modules(kvlcc2.kvlcc2_derivative))
    assert "seapilot.ships.kvlcc2" in ship and "seapilot.models.vessel" not in ship
    lane_key = jitcache._kernel_hash.__wrapped__(fastengine._lane_all.py_func)
    ship_key = jitcache._kernel_hash.__wrapped__(kvlcc2.kvlcc2_derivative)
    assert lane_key == jitcache.kernel_hash(fastengine._lane_all)
    source = jitcache._source
    vessel = (PACKAGE / "models" / "vessel.py").read_bytes()
    assert vessel.count(KERNEL_LINE.encode()) == 1, "yaw_acceleration changed; update the test"
    edited = vessel.replace(KERNEL_LINE.encode(), EDITED_LINE.encode())
    monkeypatch.setattr(jitcache, "_source", lambda name: edited if name.endswith(
        "models.vessel") else source(name))
    assert jitcache._kernel_hash.__wrapped__(fastengine._lane_all.py_func) != lane_key
    assert jitcache._kernel_hash.__wrapped__(kvlcc2.kvlcc2_derivative) == ship_key


def test_every_compiled_function_of_the_engines_is_cached_on_disk():
    from numba.core.dispatcher import Dispatcher

    compiled = [v for m in (fastengine, loop) for v in vars(m).values()
                if isinstance(v, Dispatcher)]
    compiled.append(waves._phasor_kernel())
    assert len(compiled) > 5
    # The general loop's stages are inlined into run() and cached with it, never apart
    # (sim/loop.py says why): the RK4 stage and a run's stage of a block, the guidance
    # stage and the stepper's body (inlined into step_all and step_all_track); so is the
    # guided lane loops' law stage.
    inlined_only = {loop._rates, loop._run_stage, loop._guide, loop.guidance_step,
                    loop._step_ships, fastengine.guidance_order}
    for dispatcher in compiled:
        name = dispatcher.py_func.__qualname__
        assert jitcache.kernel_hash(dispatcher) is not None, name
        if jitcache.cache_root() is not None:
            expected = "NullCache" if dispatcher in inlined_only else "KernelCache"
            assert type(dispatcher._cache).__name__ == expected, name


def test_a_kernel_without_a_source_file_compiles_in_memory():
    namespace: dict = {}
    exec("def typed_at_a_prompt(x):\n    return x + 1.0\n", namespace)
    func = namespace["typed_at_a_prompt"]
    func.__module__ = "seapilot_prompt"
    assert jitcache.kernel_hash(func) is None and jitcache.cache_dir(func) is None
    assert jitcache.kernel_jit()(func)(1.0) == 2.0


def test_cache_location_clear_and_off(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SEAPILOT_CACHE_DIR", str(tmp_path))
    assert jitcache.cache_dir(loop.run) == tmp_path / f"kernels-{jitcache.kernel_hash(loop.run)}"
    (tmp_path / "kernels-0123456789abcdef").mkdir()
    (tmp_path / "kernels-0123456789abcdef" / "x.nbi").write_bytes(b"12345")
    assert cache_cli.main([]) == 0
    assert str(tmp_path) in capsys.readouterr().out
    assert cache_cli.main(["--clear"]) == 0
    assert not (tmp_path / "kernels-0123456789abcdef").exists()
    monkeypatch.setenv("SEAPILOT_CACHE_DIR", "off")
    assert jitcache.cache_root() is None and jitcache.cache_dir(loop.run) is None
    assert cache_cli.main(["--bogus"]) == 2


MAIN_SCRIPT = """
from typing import NamedTuple

from seapilot.jitcache import kernel_jit, kernel_hash


class Gains(NamedTuple):
    k: float


def law(q, x):
    return q.k * x


compiled = kernel_jit()(law)
print(compiled(Gains(2.0), 3.0), kernel_hash(law))
"""


def test_a_scripts_own_kernels_compile_in_memory_and_run_again(tmp_path):
    """A kernel of ``__main__`` (a script) is not kept on disk: in the next process its
    classes are other objects, which a cached signature would not match."""
    script = tmp_path / "script.py"
    script.write_text(MAIN_SCRIPT)
    env = dict(os.environ, SEAPILOT_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=str(PACKAGE.parent))
    for _ in range(2):
        proc = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                              text=True, timeout=300, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.split() == ["6.0", "None"] and not proc.stderr, proc.stderr
    assert not list((tmp_path / "cache").glob("kernels-*/*.nbi"))


MAIN_TYPES_SCRIPT = """
from typing import NamedTuple

import numpy as np

from seapilot.kernels import compiled, no_state_rate


class Gains(NamedTuple):
    k: float


out = np.ones(1)
compiled(no_state_rate)(Gains(2.0), 0.0, 0.0, 0.0, np.zeros(1), 0.0, 0.0, out)
print(out[0])
"""


def test_a_cached_kernel_specialised_on_a_scripts_class_stays_in_memory(tmp_path):
    """seapilot's own cached kernels (``no_state_rate`` here) specialised on a class of
    ``__main__`` keep that specialisation in memory: another script's ``__main__.Gains``
    of the same fields has the same name and is another class (a loop compiled for one
    and loaded for the other failed to lower: 'No definition for lowering
    no_state_rate')."""
    script = tmp_path / "script.py"
    script.write_text(MAIN_TYPES_SCRIPT)
    cache = tmp_path / "cache"
    env = dict(os.environ, SEAPILOT_CACHE_DIR=str(cache), PYTHONPATH=str(PACKAGE.parent))
    for _ in range(2):
        proc = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                              text=True, timeout=300, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.split() == ["1.0"] and not proc.stderr, proc.stderr
    assert not list(cache.glob("kernels-*/*no_state_rate*.nbc"))
