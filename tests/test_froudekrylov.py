"""The closed-form Froude-Krylov box moment against numerical pressure integration."""

import math

import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss

from seapilot.errors import ConfigError, ParameterError
from seapilot.models.vessel import NAVAL_VESSEL
from seapilot.sea.froudekrylov import FroudeKrylovRao, box_yaw_moment_rao
from seapilot.sea.waves import naval_vessel_yaw_rao

RHO, G = 1025.0, 9.81
L, B, T = 51.5, 8.6, 2.3


def gauss(a, b, n=60):
    x, w = leggauss(n)
    return 0.5 * (b - a) * x + 0.5 * (a + b), 0.5 * (b - a) * w


def pressure(x, y, z, omega, chi, t):
    k = omega**2 / G
    return RHO * G * np.exp(k * z) * np.cos(omega * t - k * x * math.cos(chi)
                                            - k * y * math.sin(chi))


def numerical_yaw_moment(omega, chi, t):
    """N = sum over wetted walls of (x f_y - y f_x), f = -p n dA, by Gauss quadrature."""
    xs, wx = gauss(-L / 2, L / 2)
    ys, wy = gauss(-B / 2, B / 2)
    zs, wz = gauss(-T, 0.0)
    total = 0.0
    for y_wall, ny in ((B / 2, 1.0), (-B / 2, -1.0)):  # side walls: f_y = -p ny
        X, Z = np.meshgrid(xs, zs, indexing="ij")
        p = pressure(X, y_wall, Z, omega, chi, t)
        total += np.sum(np.outer(wx, wz) * X * (-p * ny))
    for x_wall, nx in ((L / 2, 1.0), (-L / 2, -1.0)):  # end walls: f_x = -p nx
        Y, Z = np.meshgrid(ys, zs, indexing="ij")
        p = pressure(x_wall, Y, Z, omega, chi, t)
        total -= np.sum(np.outer(wy, wz) * Y * (-p * nx))
    return total


@pytest.mark.parametrize("omega", [0.3, 0.7, 1.1, 1.6, 2.4])
@pytest.mark.parametrize("heading_deg", [20.0, 60.0, 135.0, 165.0, 250.0])
def test_closed_form_equals_pressure_integration(omega, heading_deg):
    chi = math.radians(heading_deg)
    closed = float(box_yaw_moment_rao(omega, L, B, T, chi, RHO, G))
    in_phase = numerical_yaw_moment(omega, chi, 0.0)
    quadrature = numerical_yaw_moment(omega, chi, 0.5 * math.pi / omega)
    scale = RHO * G * L**2 * B * T
    assert in_phase == pytest.approx(closed, abs=1e-9 * scale)
    assert abs(quadrature) < 1e-9 * scale  # the box's RAO is real


def test_symmetric_headings_give_no_moment():
    w = np.linspace(0.2, 3.0, 50)
    for chi in (0.0, math.pi / 2, math.pi):
        np.testing.assert_allclose(box_yaw_moment_rao(w, L, B, T, chi), 0.0, atol=1e-6)


def test_scaled_box_is_the_order_of_the_strip_theory_rao():
    fk = FroudeKrylovRao.for_vessel(NAVAL_VESSEL)
    assert fk.block_coefficient == pytest.approx(357.0 / (L * B * T))
    w = np.linspace(0.6, 1.6, 11)
    chi = math.radians(135.0)
    ratio = np.abs(fk(w, 7.72, chi)) / np.abs(naval_vessel_yaw_rao()(w, 7.72, chi))
    assert 0.2 < np.median(ratio) < 2.0


def test_bad_box_is_rejected():
    with pytest.raises(ParameterError, match=r"^FroudeKrylovRao\.beam_m: must be > 0 m"):
        FroudeKrylovRao(51.5, 0.0, 2.3)
    with pytest.raises(ParameterError, match=r"^FroudeKrylovRao\.block_coefficient"):
        FroudeKrylovRao(51.5, 8.6, 2.3, 1.5)


# -- a vessel of the user's own, through the scenario ---------------------------------

from seapilot.io.scenario import load_scenario, scenario_from_dict, scenario_to_toml  # noqa: E402
from seapilot.studies.runner import realise_disturbance  # noqa: E402

OWN = {"particulars": {"lpp_m": 80.0, "beam_m": 12.0, "draft_m": 4.0,
                       "displacement_m3": 2000.0, "izz_kg_m2": 5e8, "n_rdot_kg_m2": -4e8,
                       "n_ur_kg_m2_s": -3e7, "n_rr_kg_m2": -1e9, "rudder_count": 1},
       "sea": {"moment": "froude_krylov"}, "simulation": {"duration_s": 300.0, "seeds": 30}}


def test_own_particulars_drive_the_coefficients_and_round_trip():
    s = scenario_from_dict(OWN)
    paper = load_scenario("liu2019")
    inertia = (5e8 + 4e8) / (NAVAL_VESSEL.izz_kg_m2 - NAVAL_VESSEL.n_rdot_kg_m2)
    assert s.plant().coefficients.a3 == pytest.approx(0.5 * paper.plant().coefficients.a3
                                                       / inertia)
    assert s.plant().coefficients.a1 < 0
    again = scenario_from_dict(__import__("tomllib").loads(scenario_to_toml(s)))
    assert again.particulars == s.particulars
    assert "[particulars]" not in scenario_to_toml(paper)  # the paper's file stays as it was


def test_froude_krylov_realisation_matches_its_spectral_integral():
    s = scenario_from_dict(OWN)
    moments, _ = realise_disturbance(s, s.simulation.seed_list)
    theory = s.disturbance().theoretical_rms_Nm()
    assert np.mean(np.var(moments, axis=1)) == pytest.approx(theory**2, rel=0.06)


def test_other_hull_with_the_naval_vessel_rao_is_refused():
    with pytest.raises(ConfigError, match="sea.moment"):
        scenario_from_dict({**OWN, "sea": {"moment": "rao"}})
    with pytest.raises(ConfigError, match="particulars"):
        scenario_from_dict({**OWN, "vessel": {"plant": "fourdof"}})
    with pytest.raises(ConfigError, match="particulars.beam_m"):
        scenario_from_dict({"particulars": {"beam_m": -1.0}})
