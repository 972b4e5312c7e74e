"""The general loop integrates the runs of one plant and controller in blocks
(``fastengine.GENERAL_BLOCK``): each run's bits are those it has alone, with sensors, the
wave filter, wind and current, a route, stage sampling, and when a run of its block
fails."""

import math
import platform

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seapilot.errors import SimulationError
from seapilot.io.scenario import load_scenario
from seapilot.sim import engine, fastengine, loop
from seapilot.studies.runner import realise_disturbance, realise_environment

SEEDS = tuple(range(fastengine.GENERAL_BLOCK + 2))
"""A full block and one of two runs."""
BLOCKS = [fastengine.GENERAL_BLOCK, 2]

BASE = load_scenario("liu2019").with_overrides(simulation={"duration_s": 30.0,
                                                           "seeds": len(SEEDS)})
WIND = {"wind": {"speed_m_s": 15.0, "direction_deg": 60.0, "gusts": "norsok"},
        "current": {"speed_m_s": 1.0, "direction_deg": 120.0}}
ROUTE = {"route": {"waypoints_m": [[0, 0], [150, 30], [150, 400]],
                   "acceptance_radius_m": 50.0, "start_m": [10.0, -20.0]},
         "guidance": {"law": "ilos"}}
SENSORS = {"sensors": {"heading_noise_deg": 0.2, "yaw_rate_noise_deg_s": 0.05,
                       "observer": "wave_filter"}}
CASES = {
    "mariner pid": (BASE.with_overrides(vessel={"model": "mariner"},
                                        sea={"moment": "wave_shaped"}), "pid", {}),
    "4-DOF lqr, stage sampling": (BASE.with_overrides(vessel={"plant": "fourdof"}), "lqr",
                                  {"controller_sampling": "stage"}),
    "sensors and the wave filter": (BASE.with_overrides(**SENSORS), "smc_ndo", {}),
    "wind and current": (BASE.with_overrides(**WIND), "pid", {"track": True}),
    "route in wind": (BASE.with_overrides(**WIND, **ROUTE), "smc_ndo", {}),
}


def _batch(s, controller, moments=None, **kwargs):
    sim = s.simulation
    if moments is None:
        moments, _ = realise_disturbance(s, SEEDS, elevation=False)
    extra = {}
    sensors = s.sensor_model()
    if sensors is not None:
        extra = {"sensors": sensors.realise(SEEDS, sim.n_steps), "observer": s.observer()}
    return engine.simulate_batch(
        s.plant(), s.steering_machine(), s.controller(controller), moments, sim.dt_s,
        sim.n_steps, seeds=SEEDS, path="compiled", record=[0, 3, 5],
        environment=realise_environment(s, SEEDS), guidance=s.guidance_law(), **extra,
        **kwargs)


def _same(a, b, runs=slice(None)):
    """Bit-for-bit equal metrics of ``runs`` and series (NaN where NaN)."""
    assert a.metrics.keys() == b.metrics.keys() and a.signals.keys() == b.signals.keys()
    for key in b.metrics:
        assert np.array_equal(a.metrics[key][runs], b.metrics[key][runs], equal_nan=True), key
    for key in b.signals:
        assert np.array_equal(a.signals[key], b.signals[key], equal_nan=True), key


@pytest.fixture
def blocks(monkeypatch):
    """The sizes of the blocks the general loop was called with."""
    sizes = []
    run = fastengine.lp.run

    def counted(*args):
        sizes.append(args[10].excitation.shape[0])
        return run(*args)

    monkeypatch.setattr(fastengine.lp, "run", counted)
    return sizes


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_run_in_a_block_has_its_bits_alone(case, blocks, monkeypatch):
    s, controller, kwargs = CASES[case]
    together = _batch(s, controller, **kwargs)
    assert blocks == BLOCKS
    monkeypatch.setattr(fastengine, "GENERAL_BLOCK", 1)
    alone = _batch(s, controller, **kwargs)
    assert blocks[2:] == [1] * len(SEEDS)
    _same(together, alone)


def test_a_failing_run_leaves_its_block_alone(blocks, monkeypatch):
    s, controller, _ = CASES["mariner pid"]
    moments, _ = realise_disturbance(s, SEEDS, elevation=False)
    moments[2, 101] = math.inf
    with pytest.raises(SimulationError, match=r"diverged at t = 5.10 s \(seed 2\)"):
        _batch(s, controller, moments)
    together = _batch(s, controller, moments, on_divergence="nan")
    monkeypatch.setattr(fastengine, "GENERAL_BLOCK", 1)
    alone = _batch(s, controller, moments, on_divergence="nan")
    assert np.isnan(together.metrics["yaw_deg"][2])
    assert np.isfinite(np.delete(together.metrics["yaw_deg"], 2)).all()
    _same(together, alone)
    assert blocks[:2] == BLOCKS


def test_runs_of_different_controllers_take_their_own_blocks(blocks):
    s = BASE.with_overrides(vessel={"model": "tanker"}, sea={"moment": "wave_shaped"})
    sim = s.simulation
    moments, _ = realise_disturbance(s, SEEDS[:6], elevation=False)
    names = ("pid", "lqr", "pid", "lqr", "pid", "pid")
    controllers = [s.controller(name) for name in names]
    mixed = engine.simulate_batch(s.plant(), s.steering_machine(), controllers, moments,
                                  sim.dt_s, sim.n_steps, path="compiled")
    assert sorted(blocks) == [2, 4]  # equal specs share a block, not equal objects
    for name in ("pid", "lqr"):
        idx = [i for i, n in enumerate(names) if n == name]
        one = engine.simulate_batch(s.plant(), s.steering_machine(), s.controller(name),
                                    moments[idx], sim.dt_s, sim.n_steps, path="compiled")
        for key, value in one.metrics.items():
            assert np.array_equal(mixed.metrics[key][idx], value, equal_nan=True), key


@numba.njit
def _rows_through_scalar(out, y, k, h):
    for i in range(y.shape[0]):
        out[i] = y[i] + h * loop._scalar(k[i])


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_scalar_is_its_argument_to_the_bit(x):
    # The rates pass through _scalar in the Euler rows: it must change no bit, NaN and the
    # sign of zero included.
    out = np.empty(1)
    _rows_through_scalar(out, np.zeros(1), np.array([x]), 1.0)
    assert out[0].tobytes() == (0.0 + 1.0 * np.float64(x)).tobytes() or (
        math.isnan(x) and math.isnan(out[0]))


@pytest.mark.skipif(loop._FLOAT_REGISTER is None,
                    reason=f"no float register class known for {platform.machine()}")
def test_a_loop_through_scalar_stays_scalar():
    # What _scalar is for: the loop reads its rates one by one (packed multiplies or adds
    # would be the wide loads that stores cannot forward to).
    _rows_through_scalar(np.empty(9), np.zeros(9), np.ones(9), 0.1)
    asm = _rows_through_scalar.inspect_asm(_rows_through_scalar.signatures[0])
    assert "mulsd" in asm
    assert "mulpd" not in asm and "addpd" not in asm and "fmul\tv" not in asm


@pytest.mark.parametrize(("machine", "triple"), [("x86_64", "x86_64-unknown-linux-gnu"),
                                                 ("aarch64", "aarch64-unknown-linux-gnu"),
                                                 ("arm64", "aarch64-apple-darwin")])
def test_scalar_s_assembly_statement_compiles_for_each_listed_processor(machine, triple):
    # The register class of each processor _scalar lists is one its LLVM back end accepts
    # (a wrong one fails to compile the general loop there): emitted here for that target.
    from llvmlite import binding, ir

    binding.initialize_all_targets()  # the other processors' back ends too
    binding.initialize_all_asmprinters()
    try:
        target = binding.Target.from_triple(triple)
    except RuntimeError as exc:
        pytest.skip(f"llvmlite has no {triple} back end: {exc}")
    module = ir.Module(name="scalar")
    module.triple = triple
    f = ir.Function(module, ir.FunctionType(ir.DoubleType(), [ir.DoubleType()]), name="f")
    builder = ir.IRBuilder(f.append_basic_block())
    builder.ret(builder.fadd(loop._empty_asm(builder, f.args[0],
                                             loop._FLOAT_REGISTERS[machine]), f.args[0]))
    asm = target.create_target_machine().emit_assembly(binding.parse_assembly(str(module)))
    assert "add" in asm
