"""Fast wave synthesis: exact to rounding, batch realisation bit-identical to single runs."""

import math

import numpy as np
import pytest

from seapilot.io.scenario import load_scenario
from seapilot.sea.waves import (
    ConstantMoment,
    naval_vessel_yaw_rao,
    realise_batch,
    synthesise,
)
from seapilot.seeding import generator


@pytest.mark.parametrize("n_samples, start", [(12001, 0.0), (5003, 3.0), (7, 1.0), (1, 0.0)])
def test_synthesis_equals_direct_sum_of_cosines(n_samples, start):
    rng = np.random.default_rng(n_samples)
    w = np.sort(rng.uniform(0.3, 6.0, 200))
    c = rng.normal(size=(2, 200)) + 1j * rng.normal(size=(2, 200))
    t = start + np.arange(n_samples) * 0.05
    # Direct: cos of the phase reduced exactly-ish, in extended steps to keep it accurate.
    direct = np.array([[np.sum(np.abs(ci) * np.cos(w * tk + np.angle(ci))) for tk in t[:400]]
                       for ci in c])
    got = synthesise(w, c, 0.05, n_samples, start_s=start)
    assert got.shape == (2, n_samples)
    scale = np.sum(np.abs(c), axis=1)[:, None]  # bound on |signal|
    assert np.max(np.abs(got[:, :400] - direct) / scale) < 1e-13


def test_long_series_stays_exact():
    w = np.array([0.5123, 1.7, 3.3])
    c = np.array([[1.0, 0.5j, -0.25]])
    n = 12001
    t = np.arange(n) * 0.05
    direct = sum(np.real(ci * np.exp(1j * wi * t)) for ci, wi in zip(c[0], w, strict=True))
    assert np.max(np.abs(synthesise(w, c, 0.05, n)[0] - direct)) < 1e-12 * 1.75


@pytest.mark.parametrize("scenario", ["liu2019", "liu2019_wave_shaped"])
def test_batch_realisation_is_bit_identical_to_single_runs(scenario):
    d = load_scenario(scenario).disturbance()
    seeds = [0, 5, 17]
    moments, elevations = realise_batch(d, 0.05, 3001, [generator(s) for s in seeds])
    only, none = realise_batch(d, 0.05, 3001, [generator(s) for s in seeds], elevation=False)
    assert none is None
    for i, s in enumerate(seeds):
        single = d.realise(0.05, 3001, generator(s))
        assert np.array_equal(moments[i], single.moment_Nm)
        assert np.array_equal(elevations[i], single.elevation_m)
        assert np.array_equal(only[i], single.moment_Nm)


def test_batch_realisation_of_other_disturbances():
    m, e = realise_batch(ConstantMoment(3.0), 0.1, 4, [None, None])
    assert m.tolist() == [[3.0] * 4] * 2 and np.isnan(e).all()


def test_rao_at_one_speed_and_heading_equals_full_interpolation():
    rao = naval_vessel_yaw_rao()
    w = np.linspace(0.0, 8.0, 2001)
    for speed in (0.0, 3.0, 7.7, rao.speeds_m_s[-1]):
        for heading_deg in (0.0, 20.0, 90.0, 135.0, 180.0, 215.0, 359.0, -40.0):
            h = math.radians(heading_deg)
            a, b = rao(w, speed, h), rao.at(speed, h)(w)
            assert np.max(np.abs(a - b)) <= 1e-13 * np.max(np.abs(a))


def test_batch_realisation_with_a_froude_krylov_moment():
    from seapilot.sea.froudekrylov import FroudeKrylovRao

    d = load_scenario("liu2019").with_overrides(sea={"moment": "froude_krylov"}).disturbance()
    assert isinstance(d.rao, FroudeKrylovRao)  # an RAO without RaoTable.at
    moments, _ = realise_batch(d, 0.05, 2001, [generator(s) for s in (3, 4)])
    for i, s in enumerate((3, 4)):
        assert np.array_equal(moments[i], d.realise(0.05, 2001, generator(s)).moment_Nm)
