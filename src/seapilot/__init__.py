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
(['max_heading_deviation_deg', 'ndo_estimate_Nm', 'rate_limit_fraction'], (2,))
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.2.0"

_EXPORTS = {
    # scenarios
    "Scenario": "io.scenario",
    "load_scenario": "io.scenario",
    "scenario_from_dict": "io.scenario",
    "scenario_to_toml": "io.scenario",
    "scenario_reference": "io.scenariodoc",
    # simulation
    "simulate": "studies.runner",
    "simulate_scenario": "studies.runner",
    "simulate_batch": "sim.engine",
    "BatchResult": "sim.results",
    "SimulationResult": "sim.results",
    # metrics and figures
    "table2_metrics": "sim.metrics",
    "summarise": "sim.metrics",
    "rudder_psd": "sim.metrics",
    "save_paper_figures": "io.plotting",
    # reproduction and reports
    # named apart from the submodule seapilot.studies.reproduce, which `import` would shadow
    "reproduce_paper": "studies.reproduce",
    "Reproduction": "studies.reproduce",
    "build_report": "io.report",
    "write_report": "io.report",
    # components
    "check_component": "sim.conformance",
    "register": "registry",
    "ControllerEntry": "registry",
    "ShipEntry": "ships.library",
    "PlantKernel": "kernels",
    "ControllerKernel": "kernels",
    "StateLayout": "kernels",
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
    "check_component", "register", "ControllerEntry", "ShipEntry", "PlantKernel",
    "ControllerKernel", "StateLayout",
    "ConfigError", "SimulationError",
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .errors import ConfigError, SimulationError
    from .io.plotting import save_paper_figures
    from .io.report import build_report, write_report
    from .io.scenario import Scenario, load_scenario, scenario_from_dict, scenario_to_toml
    from .io.scenariodoc import scenario_reference
    from .kernels import ControllerKernel, PlantKernel, StateLayout
    from .registry import ControllerEntry, register
    from .ships.library import ShipEntry
    from .sim.conformance import check_component
    from .sim.engine import simulate_batch
    from .sim.metrics import rudder_psd, summarise, table2_metrics
    from .sim.results import BatchResult, SimulationResult
    from .studies.reproduce import Reproduction
    from .studies.reproduce import reproduce as reproduce_paper
    from .studies.runner import simulate, simulate_scenario


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'seapilot' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), _ALIASES.get(name, name))
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
