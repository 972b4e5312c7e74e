"""seapilot: design and judge ship heading autopilots in waves.

The public API mirrors the command line: load or build a scenario, simulate it, compute
the metrics, plot, reproduce the paper, write a report.  Submodules are imported on first
use, so ``import seapilot`` stays fast.

Examples
--------
>>> import seapilot
>>> s = seapilot.load_scenario("liu2019").with_overrides(
...     simulation={"duration_s": 20.0, "seeds": 2})
>>> results = seapilot.simulate_scenario(s)
>>> metrics = seapilot.table2_metrics(results["smc_ndo"])
>>> sorted(metrics)[:3], metrics["yaw_deg"].shape
(['ndo_estimate_Nm', 'rudder_deg', 'rudder_rate_deg_s'], (2,))
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

_EXPORTS = {
    # scenarios
    "Scenario": "scenario",
    "load_scenario": "scenario",
    "scenario_from_dict": "scenario",
    "scenario_to_toml": "scenario",
    "scenario_reference": "scenariodoc",
    # simulation
    "simulate": "runner",
    "simulate_scenario": "runner",
    "simulate_batch": "engine",
    "BatchResult": "results",
    "SimulationResult": "results",
    # metrics and figures
    "table2_metrics": "metrics",
    "summarise": "metrics",
    "rudder_psd": "metrics",
    "save_paper_figures": "plotting",
    # reproduction and reports
    # named apart from the submodule seapilot.reproduce, which `import` would shadow
    "reproduce_paper": "reproduce",
    "Reproduction": "reproduce",
    "build_report": "report",
    "write_report": "report",
    # components
    "check_component": "conformance",
    # errors
    "ConfigError": "errors",
    "SimulationError": "errors",
}

_ALIASES = {"reproduce_paper": "reproduce"}

__all__ = [  # noqa: RUF022 - grouped as _EXPORTS, not sorted
    "__version__",
    "Scenario", "load_scenario", "scenario_from_dict", "scenario_to_toml", "scenario_reference",
    "simulate", "simulate_scenario", "simulate_batch", "BatchResult", "SimulationResult",
    "table2_metrics", "summarise", "rudder_psd", "save_paper_figures",
    "reproduce_paper", "Reproduction", "build_report", "write_report",
    "check_component", "ConfigError", "SimulationError",
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .conformance import check_component
    from .engine import simulate_batch
    from .errors import ConfigError, SimulationError
    from .metrics import rudder_psd, summarise, table2_metrics
    from .plotting import save_paper_figures
    from .report import build_report, write_report
    from .reproduce import Reproduction
    from .reproduce import reproduce as reproduce_paper
    from .results import BatchResult, SimulationResult
    from .runner import simulate, simulate_scenario
    from .scenario import Scenario, load_scenario, scenario_from_dict, scenario_to_toml
    from .scenariodoc import scenario_reference


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'seapilot' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), _ALIASES.get(name, name))
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
