"""KVLCC2 (MMG standard method) against the open-source shipmmg package.

tests/data/kvlcc2/shipmmg_reference.json holds the turning circle and zig-zag shipmmg 0.0.11
integrates for KVLCC2 (scripts/kvlcc2_shipmmg.py writes it; CI does not need shipmmg).
shipmmg's equations differ from the paper's in two places (its wake model and the sway
speed it takes ``U`` and ``beta`` from); the kernel can take both, so the comparison is on
the same equations first, then the standard model's residual is bounded.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from seapilot.ships.kvlcc2 import (
    KVLCC2_PARAMETER_NAMES,
    KVLCC2_SERVICE_SPEED_M_S,
    kvlcc2_derivative,
    kvlcc2_parameters,
)
from seapilot.ships.library import ship
from seapilot.ships.plant import ShipPlant, kvlcc2_plant, kvlcc2_propeller_speed_for
from seapilot.studies.manoeuvres import turning_circle
from seapilot.studies.shiptrials import zigzag_trial

REF = json.loads((Path(__file__).parent / "data" / "kvlcc2" / "shipmmg_reference.json")
                 .read_text())
DT_S = 0.1


def _shipmmg_variant():
    std = kvlcc2_plant()
    p = kvlcc2_parameters(REF["propeller_rps"], wake_model=1, drift_point_m=11.2)
    return ShipPlant("kvlcc2", kvlcc2_derivative, p, std.state_names, std.equilibrium,
                     std.signals)


@pytest.fixture(scope="module")
def trials():
    steering = ship("kvlcc2").steering_machine()
    out = {}
    for name, plant in (("shipmmg", _shipmmg_variant()), ("standard", kvlcc2_plant())):
        # The reference's figures: from rudder execute, heading crossings interpolated (the
        # IMO definition at the model's origin; MSS's rounded headings come out ~1 % short).
        tc = turning_circle(plant, -35.0, duration_s=1310.0, dt_s=DT_S, steering=steering,
                            approach_s=10.0, definition="imo")
        zz = zigzag_trial(plant, steering, math.radians(10.0), math.radians(10.0), 560.0,
                          dt_s=DT_S, first_side=-1.0)
        out[name] = (tc, zz)
    return out


def test_reference_is_at_the_plant_condition():
    assert REF["speed_m_s"] == pytest.approx(KVLCC2_SERVICE_SPEED_M_S, rel=1e-12)
    assert REF["propeller_rps"] == pytest.approx(kvlcc2_propeller_speed_for(), rel=1e-9)


@pytest.mark.filterwarnings("ignore::seapilot.sim.engine.PurePythonWarning")
def test_same_equations_as_shipmmg_give_its_manoeuvres(trials):
    # shipmmg: solve_ivp at rtol 1e-8 with a pure rate-limited rudder; seapilot: RK4 0.1 s
    # with the 1 s servo and a reversal decided once per step.
    tc, zz = trials["shipmmg"]
    ref = REF["turning_35"]
    got = {"advance_90_m": tc.advance_m, "transfer_90_m": tc.transfer_m,
           "tactical_diameter_m": tc.tactical_diameter_m}
    for key in ("advance_90_m", "transfer_90_m", "tactical_diameter_m"):
        assert got[key] == pytest.approx(ref[key], rel=0.003), key
    ref = REF["zigzag_10_10"]
    assert math.degrees(zz.first_overshoot_rad) == pytest.approx(
        ref["first_overshoot_deg"], abs=0.08)
    assert math.degrees(zz.second_overshoot_rad) == pytest.approx(
        ref["second_overshoot_deg"], abs=0.08)
    np.testing.assert_allclose(zz.reversal_times_s[:3], ref["reversal_times_s"], atol=0.8)


@pytest.mark.filterwarnings("ignore::seapilot.sim.engine.PurePythonWarning")
def test_standard_model_residual_against_shipmmg_is_bounded(trials):
    # The standard's wake (C1, C2) and midship drift angle against shipmmg's: the turning
    # figures move by about 1.2 %, the second overshoot by about 0.5 deg (docs/ships.md).
    tc, zz = trials["standard"]
    ref = REF["turning_35"]
    assert tc.advance_m == pytest.approx(ref["advance_90_m"], rel=0.025)
    assert tc.tactical_diameter_m == pytest.approx(ref["tactical_diameter_m"], rel=0.025)
    assert tc.advance_m != pytest.approx(ref["advance_90_m"], rel=0.003)
    ref = REF["zigzag_10_10"]
    assert math.degrees(zz.first_overshoot_rad) == pytest.approx(
        ref["first_overshoot_deg"], abs=0.3)
    assert math.degrees(zz.second_overshoot_rad) == pytest.approx(
        ref["second_overshoot_deg"], abs=1.0)


def test_straight_ahead_is_an_equilibrium_and_the_rudder_turns_the_project_way():
    plant = kvlcc2_plant()
    x = plant.initial_state(2)
    f = plant.derivative(x, [0.0, math.radians(10.0)], 0.0)
    np.testing.assert_allclose(f[:, 0], 0.0, atol=1e-12)
    # Positive rudder: positive sway force and negative yaw moment, as the naval vessel.
    assert f[1, 1] > 0 and f[2, 1] < 0
    # Propeller revolutions scale with speed (Froude: K_T, J fixed): n ~ U.
    assert kvlcc2_propeller_speed_for(2 * KVLCC2_SERVICE_SPEED_M_S) == pytest.approx(
        2 * kvlcc2_propeller_speed_for(), rel=1e-9)


def test_kernel_forces_are_the_paper_polynomials_in_a_pure_sway():
    # A pure sway at delta = 0 with the rudder's inflow straightened to nothing
    # (gamma_R = 0): the sway force is the hull's Y'_v v' + Y'_vvv v'^3 alone.
    p = kvlcc2_parameters(1.75)
    names = list(KVLCC2_PARAMETER_NAMES)
    p[names.index("gammaR_minus")] = p[names.index("gammaR_plus")] = 0.0
    u, v = 7.0, -0.7
    out = [0.0] * 4
    kvlcc2_derivative([u, v, 0.0, 0.0], 0.0, (0.0, 0.0, 0.0, 0.0), p.tolist(), out)
    U = math.hypot(u, v)
    vp = v / U
    rho, L, d, m = 1025.0, 320.0, 20.8, p[4]
    q = 0.5 * rho * L * d * U * U
    Y = q * (-0.315 * vp - 1.607 * vp ** 3)
    N = q * L * (-0.137 * vp - 0.030 * vp ** 3)
    my, xG = 0.223 * q / (U * U) * L, 11.2
    Iz = m * (0.25 * L) ** 2 + xG ** 2 * m + 0.011 * q / (U * U) * L ** 3
    M = np.array([[m + my, xG * m], [xG * m, Iz]])
    np.testing.assert_allclose(out[1:3], np.linalg.solve(M, [Y, N]), rtol=1e-12)


def test_library_entry():
    e = ship("kvlcc2")
    assert (e.max_rudder_deg, e.max_rudder_rate_deg_s, e.length_m) == (35.0, 2.34, 320.0)
    assert "Yasukawa & Yoshimura (2015)" in e.source
    d = e.design()
    # KVLCC2 is slightly unstable on course: its Nomoto T is negative, a1 > 0.
    assert d.T_s < 0 and d.coefficients.a1 > 0 and d.K_per_s > 0
    assert e.default_gains()["smc"]["k"] == pytest.approx(d.coefficients.a1 + 0.02)
