"""The shape of the code: declared protocols, no import cycles, no private names shared."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from seapilot.conformance import ConformanceError, check_component
from seapilot.controllers import OpenLoop, ZigZag
from seapilot.fourdof import FourDofModel
from seapilot.protocols import Signal
from seapilot.results import Reference
from seapilot.scenario import load_scenario
from seapilot.sensors import SensorModel
from seapilot.vessel import YawModel
from seapilot.waves import ConstantMoment, NoDisturbance, SinusoidalMoment

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "seapilot"
SCENARIO = load_scenario("liu2019")


def _built_ins():
    s = SCENARIO
    fk = s.with_overrides(sea={"moment": "froude_krylov"}, particulars={"beam_m": 9.0})
    yield "plant", YawModel()
    yield "plant", FourDofModel()
    yield "steering", s.steering_machine()
    for name in ("smc", "asmc", "smc_ndo", "pid", "lqr"):
        yield "controller", s.controller(name)
    yield "controller", OpenLoop((0.0, 5.0), (0.1, -0.1))
    yield "controller", ZigZag()
    yield "estimator", s.with_overrides(sensors={"observer": "wave_filter"}).observer()
    yield "sensors", SensorModel(0.01, 0.0, 0.001, 0.0)
    for d in (NoDisturbance(), ConstantMoment(1e5), SinusoidalMoment(1e5, 0.5),
              s.disturbance(), load_scenario("liu2019_wave_shaped").disturbance(),
              fk.disturbance(), s.with_overrides(vessel={"plant": "fourdof"}).disturbance()):
        yield "disturbance", d
    yield "reference", Reference.constant(0.1, 10)


@pytest.mark.parametrize(("kind", "component"), list(_built_ins()),
                         ids=lambda v: v if isinstance(v, str) else type(v).__name__)
def test_every_built_in_conforms_to_its_protocol(kind, component):
    report = check_component(component, kind)
    assert report.ok, report.problems
    if kind in ("plant", "steering", "controller", "estimator"):
        assert report.compiled


class BrokenController:
    """Declares a signal it never records and returns a command of the wrong shape."""

    name = label = "broken"
    state_names = ()
    signals = (Signal("sliding_variable", "rad/s", "s"),)

    def parameters(self):
        return {}

    def check_step(self, dt_s):
        pass

    def initial_state(self, n_runs):
        return np.zeros((0, n_runs))

    def update(self, state, r, psi, psi_d):
        return state

    def command(self, r, psi, delta, state, psi_d, r_d, a_d):
        return np.zeros(1), {}

    def state_derivative(self, r, psi, delta, state, psi_d, r_d):
        return state

    def project(self, state):
        return state


def test_checker_lists_every_problem_of_a_broken_component():
    report = check_component(BrokenController(), "controller", raise_on_error=False)
    assert not report.ok and not report.compiled
    text = "; ".join(report.problems)
    assert "command(...)[0] has shape (1,), expected (3,)" in text
    assert "signals declares ['sliding_variable']" in text
    with pytest.raises(ConformanceError, match="BrokenController is not a controller"):
        check_component(BrokenController(), "controller")
    missing = check_component(object(), "plant", raise_on_error=False).problems[0]
    assert missing.startswith("missing ") and "derivative" in missing


def test_a_user_controller_that_conforms_runs_on_the_numpy_path():
    class Proportional(BrokenController):
        signals = ()

        def command(self, r, psi, delta, state, psi_d, r_d, a_d):
            return 2.0 * (psi - psi_d) + 10.0 * r, {}

    report = check_component(Proportional(), "controller")
    assert report.ok and not report.compiled
    s = SCENARIO.with_overrides(simulation={"duration_s": 20.0, "seeds": 1})
    from seapilot.engine import PurePythonWarning, simulate_batch

    with pytest.warns(PurePythonWarning):
        b = simulate_batch(s.plant(), s.steering_machine(), Proportional(),
                           np.full((1, 401), 2e5), 0.1, 200)
    assert math.isfinite(b.metrics["yaw_deg"][0]) and "sliding_variable" not in b.signals


def _imports(path: Path):
    """(module imported, names) for every import of a seapilot module, at any depth."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:
                module = node.module.split(".")[0] if node.module else None
                if module is None:
                    for alias in node.names:
                        yield alias.name, []
                    continue
            elif node.module and node.module.split(".")[0] == "seapilot":
                parts = node.module.split(".")
                module = parts[1] if len(parts) > 1 else "__init__"
            else:
                continue
            yield module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "seapilot" and len(parts) > 1:
                    yield parts[1], []


def test_no_import_cycles_even_through_imports_inside_functions():
    modules = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}
    graph = {m: {d for d, _ in _imports(PACKAGE / f"{m}.py") if d in modules and d != m}
             for m in modules}
    state: dict[str, int] = {}

    def visit(m, path):
        if state.get(m) == 1:
            cycle = path[path.index(m):] + [m]
            pytest.fail("import cycle: " + " -> ".join(cycle))
        if state.get(m) == 2:
            return
        state[m] = 1
        for d in sorted(graph[m]):
            visit(d, [*path, m])
        state[m] = 2

    for m in sorted(modules):
        visit(m, [])


def test_no_private_name_is_imported_across_modules():
    offenders = [f"{p.name}: {module}.{name}" for p in PACKAGE.glob("*.py")
                 for module, names in _imports(p) for name in names
                 if name.startswith("_") and not name.startswith("__")]
    assert not offenders, offenders


def test_every_module_declares_all():
    missing = [p.name for p in PACKAGE.glob("*.py")
               if "__all__" not in {t.id for n in ast.parse(p.read_text()).body
                                    if isinstance(n, ast.Assign) for t in n.targets
                                    if isinstance(t, ast.Name)}]
    assert not missing, missing
