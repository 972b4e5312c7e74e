"""The compiled-code cache follows every kernel source: an edit is never served stale."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import seapilot
from seapilot import jitcache
from seapilot.cli import cache as cache_cli
from seapilot.sea import waves
from seapilot.sim import fastengine

PACKAGE = Path(seapilot.__file__).resolve().parent

# Rudder effectiveness halved in the plant's equation, which the compiled engine inlines.
KERNEL_LINE = "return a1 * r + a2 * r * np.abs(r) + a3 * delta + a4 * d"
EDITED_LINE = "return a1 * r + a2 * r * np.abs(r) + 0.5 * a3 * delta + a4 * d"

# One closed loop through the compiled engine and through the numpy reference engine,
# which runs the Python source as it is on disk.
SCRIPT = """
import json
import numpy as np
from seapilot import jitcache
from seapilot.sim import engine, fastengine
from seapilot.sim.metrics import table2_metrics
from seapilot.io.scenario import load_scenario

s = load_scenario("liu2019")
n = 300
t = np.arange(2 * n + 1) * 0.05
moments = 3e5 * np.sin(0.6 * t)[None, :]
plant, steering, con = s.plant(), s.steering_machine(), s.controller("smc")
fast = engine.simulate_batch(plant, steering, con, moments, 0.1, n, path="compiled",
                             record="none").metrics
ref = table2_metrics(engine.simulate_batch(plant, steering, con, moments, 0.1, n,
                                           path="reference"))
print(json.dumps({"cache": str(jitcache.cache_dir()),
                  "fast": {k: float(fast[k][0]) for k in ("yaw_deg", "rudder_deg")},
                  "ref": {k: float(ref[k][0]) for k in ("yaw_deg", "rudder_deg")}}))
"""


def _run(src: Path, cache_root: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), SEAPILOT_CACHE_DIR=str(cache_root))
    proc = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                          text=True, timeout=300, cwd=src)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_compiled_engine_follows_an_edit_to_an_inlined_kernel(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(PACKAGE, src / "seapilot", ignore=shutil.ignore_patterns("__pycache__"))
    # The suite's own cache root: the unedited kernels are usually compiled there already
    # (test_fastengine), so only the edited ones are compiled here.
    root = jitcache.cache_root() or tmp_path / "cache"
    before = _run(src, root)
    vessel = src / "seapilot" / "models" / "vessel.py"
    text = vessel.read_text()
    assert text.count(KERNEL_LINE) == 1, "the yaw_acceleration kernel changed; update the test"
    vessel.write_text(text.replace(KERNEL_LINE, EDITED_LINE))
    existing = set(root.glob("kernels-*"))
    after = _run(src, root)
    edited = Path(after["cache"])
    if edited not in existing and edited.parent == root:  # kernels of a scratch edit only
        shutil.rmtree(edited, ignore_errors=True)
    assert after["cache"] != before["cache"]
    for key in ("yaw_deg", "rudder_deg"):
        # Compiled = interpreted source, before and after the edit (rtol 1e-9: rounding).
        assert before["fast"][key] == pytest.approx(before["ref"][key], rel=1e-9)
        assert after["fast"][key] == pytest.approx(after["ref"][key], rel=1e-9)
    # The edit matters: half the rudder effectiveness needs a visibly larger rudder.
    assert after["ref"]["rudder_deg"] > 1.2 * before["ref"]["rudder_deg"]


def test_every_compiled_function_of_the_engines_is_cached_by_source_hash():
    from numba.core.dispatcher import Dispatcher

    compiled = [v for v in vars(fastengine).values() if isinstance(v, Dispatcher)]
    compiled.append(waves._phasor_kernel())
    assert len(compiled) > 5
    for dispatcher in compiled:
        name = dispatcher.py_func.__qualname__
        assert dispatcher.py_func.__module__.partition(".")[2] in jitcache.KERNEL_MODULES, name
        if jitcache.cache_root() is not None:
            assert type(dispatcher._cache).__name__ == "KernelCache", name


def test_kernels_only_from_hashed_modules():
    def not_a_kernel(x):
        return x

    with pytest.raises(ValueError, match="KERNEL_MODULES"):
        jitcache.kernel_jit()(not_a_kernel)


def test_cache_location_clear_and_off(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SEAPILOT_CACHE_DIR", str(tmp_path))
    assert jitcache.cache_dir() == tmp_path / f"kernels-{jitcache.source_hash()}"
    (tmp_path / "kernels-0123456789abcdef").mkdir()
    (tmp_path / "kernels-0123456789abcdef" / "x.nbi").write_bytes(b"12345")
    assert cache_cli.main([]) == 0
    assert str(tmp_path) in capsys.readouterr().out
    assert cache_cli.main(["--clear"]) == 0
    assert not (tmp_path / "kernels-0123456789abcdef").exists()
    monkeypatch.setenv("SEAPILOT_CACHE_DIR", "off")
    assert jitcache.cache_root() is None and jitcache.cache_dir() is None
    assert cache_cli.main(["--bogus"]) == 2
