"""The lane loops give the same bits as release 0.2.0 (before kernel specs)."""

import importlib.util
from pathlib import Path

from seapilot.sim import fastengine

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "lane_digest.py"

RELEASE_0_2_0 = "e22d4de3db7779556004ab784e6109bf6b919af13ba124554cf9f7966e8ec719"
"""``PYTHONPATH=<commit d17a5d0>/src python scripts/lane_digest.py`` (release 0.2.0)."""


def test_lane_loops_are_bit_identical_to_release_0_2_0(monkeypatch):
    spec = importlib.util.spec_from_file_location("lane_digest", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    calls = []
    for name in ("_lane_all", "_lane4_all"):
        inner = getattr(fastengine, name)
        monkeypatch.setattr(fastengine, name,
                            lambda *a, _inner=inner, _name=name: calls.append(_name) or _inner(*a))
    assert module.digest() == RELEASE_0_2_0
    assert calls.count("_lane_all") == 6 and calls.count("_lane4_all") == 6
