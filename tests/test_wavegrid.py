"""The ``fft_grid`` synthesis: components on the bins of one inverse FFT in encounter frequency.

Checked against a direct sum of cosines (folding of negative and aliased frequencies), the
spectrum's energy (total and bin by bin, branch by branch in following seas), the Gaussian
statistics of a run's variance, and the independence of a run's bits from its batch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seapilot.errors import ParameterError
from seapilot.sea.waves import (
    GRAVITY_M_S2,
    RaoWaveMoment,
    WaveSpectrum,
    encounter_frequency,
    encounter_grid,
    fast_fft_length,
    naval_vessel_yaw_rao,
    wave_loads,
)
from seapilot.seeding import generator

SEA = WaveSpectrum()


@pytest.mark.parametrize("heading_deg,speed,step", [
    (135.0, 7.7167, 0.05),   # bow quartering: one rising branch, one slice of bins
    (0.0, 7.7167, 0.05),     # following: two branches, negative frequencies, shared bins
    (30.0, 3.0, 0.05),
    (180.0, 12.0, 0.5),      # head seas sampled coarsely: aliased beyond Nyquist
])
def test_transform_equals_the_direct_sum(heading_deg, speed, step):
    grid = encounter_grid(SEA, speed, math.radians(heading_deg), step, 400)
    c = grid.amplitudes(np.random.default_rng(3))
    d = grid.resolution_rad_s
    signed = np.where(grid.conjugate, -1.0, 1.0) * grid.bin * d
    # each component's bin is an alias (a multiple of 2 x Nyquist away) of its own
    # encounter frequency, to within half a bin
    w_e = encounter_frequency(grid.omega_rad_s, speed, math.radians(heading_deg))
    turns = (w_e - signed) / (2.0 * math.pi / step)
    assert np.all(np.abs(turns - np.round(turns)) * 2.0 * math.pi / step <= 0.5 * d + 1e-9)
    t = step * np.arange(400)
    direct = (c[:, None] * np.exp(1j * signed[:, None] * t)).real.sum(0)
    scale = np.sqrt(np.sum(np.abs(c) ** 2))
    np.testing.assert_allclose(grid.transform(c, 400), direct, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("heading_deg,speed", [(135.0, 7.7167), (0.0, 7.7167), (45.0, 3.0),
                                               (90.0, 7.7167), (180.0, 12.0)])
def test_energy_of_every_bin_is_the_encounter_spectrum(heading_deg, speed):
    chi = math.radians(heading_deg)
    grid = encounter_grid(SEA, speed, chi, 0.05, 12001)
    lo, hi = SEA.frequency_range()
    # total: the band's energy (Hs^2/16 less the 0.1 % outside the band)
    w = np.linspace(lo, hi, 2_000_001)
    total = np.trapezoid(SEA.density(w), w)
    assert grid.energy_m2.sum() == pytest.approx(total, rel=1e-6)
    # bin by bin, independently: a fine midpoint sum of S dw over the wave frequencies
    # whose encounter frequency falls in each (signed) bin cell
    mid = 0.5 * (w[1:] + w[:-1])
    d = grid.resolution_rad_s
    cell = np.floor(encounter_frequency(mid, speed, chi) / d + 0.5).astype(int)
    fine = np.bincount(cell - cell.min(), SEA.density(mid) * np.diff(w))
    signed = np.round(encounter_frequency(grid.omega_rad_s, speed, chi) / d).astype(int)
    ours = np.bincount(signed - cell.min(), grid.energy_m2, minlength=fine.size)
    # the fine sum puts each fine cell wholly in one bin: at most a fine cell's energy
    # astray at each of a bin's (up to four) edges
    bound = 4.0 * SEA.density(mid).max() * (w[1] - w[0])
    assert np.max(np.abs(ours - fine)) < bound < 2e-3 * fine.max()


def test_record_is_long_enough_and_fine_enough():
    g = encounter_grid(SEA, 7.7167, math.radians(135), 0.05, 12001)
    assert g.n_fft >= 12001 and g.n_fft == fast_fft_length(12001)
    short = encounter_grid(SEA, 7.7167, math.radians(135), 0.05, 201, min_components=300)
    assert short.n_fft > 201 and short.n_components >= 300
    a = SEA.frequency_range()
    band = np.diff(encounter_frequency(np.array(a), 7.7167, math.radians(135)))[0]
    assert short.resolution_rad_s <= band / 300


@given(st.integers(1, 10**6))
@settings(max_examples=200, deadline=None)
def test_fast_fft_length_is_the_least_5_smooth_length(n):
    m = fast_fft_length(n)
    assert m >= n
    k = m
    for p in (2, 3, 5):
        while k % p == 0:
            k //= p
    assert k == 1
    assert all(_not_smooth(x) for x in range(n, m))


def _not_smooth(x):
    for p in (2, 3, 5):
        while x % p == 0:
            x //= p
    return x != 1


def test_amplitudes_are_gaussian_so_a_runs_variance_varies():
    # Gaussian amplitudes: over the FFT's period a run's variance is sum E_m |z_m|^2 / 2
    # with |z_m|^2 / 2 ~ Exp(1), so its coefficient of variation is
    # sqrt(sum E^2) / sum E; deterministic amplitudes would give almost none.
    g = encounter_grid(SEA, 7.7167, math.radians(135), 0.5, 1215)
    x = g.realise(np.ones((1, g.n_components)), [generator(s) for s in range(800)],
                  g.n_fft)[:, 0]
    v = np.mean(x**2, axis=1)
    cv = np.sqrt(np.sum(g.energy_m2**2)) / np.sum(g.energy_m2)
    assert np.mean(v) == pytest.approx(np.sum(g.energy_m2), rel=4 * cv / math.sqrt(800))
    assert np.std(v) / np.mean(v) == pytest.approx(cv, rel=0.15)


def test_a_runs_bits_do_not_depend_on_its_batch():
    m = RaoWaveMoment(SEA, math.radians(0.0), 7.7167, naval_vessel_yaw_rao())
    alone = m.realise(0.05, 3001, generator(5, "waves")).moment_Nm
    batch, _ = m.realise_many(0.05, 3001, [generator(s, "waves") for s in range(3, 40)])
    assert np.array_equal(batch[2], alone)
    g = encounter_grid(SEA, 7.7167, math.radians(135), 0.05, 301)
    gains = np.ones((2, g.n_components))
    a = g.realise(gains, [generator(s) for s in range(20)], 301, block=16)
    b = g.realise(gains, [generator(s) for s in range(20)], 301, block=3)
    assert np.array_equal(a, b)


def test_both_syntheses_give_the_spectrum_and_differ_in_draws():
    rao = naval_vessel_yaw_rao().at(7.7167, math.radians(135))
    rngs = [generator(s, "waves") for s in range(30)]
    grid, _ = wave_loads(SEA, 7.7167, math.radians(135), [rao], 200, "fft_grid", 0.05, 12001,
                         rngs, elevation=False)
    rngs = [generator(s, "waves") for s in range(30)]
    old, _ = wave_loads(SEA, 7.7167, math.radians(135), [rao], 200, "random_in_bin", 0.05,
                        12001, rngs, elevation=False)
    theory = RaoWaveMoment(SEA, math.radians(135), 7.7167,
                           naval_vessel_yaw_rao()).theoretical_rms_Nm()
    for x in (grid, old):
        assert math.sqrt(np.mean(x**2)) == pytest.approx(theory, rel=0.05)
    assert not np.allclose(grid, old)


def test_bad_synthesis_names_the_field():
    with pytest.raises(ParameterError, match="synthesis"):
        RaoWaveMoment(SEA, 0.0, 5.0, naval_vessel_yaw_rao(), 200, "fft")
    assert GRAVITY_M_S2 == 9.81


@pytest.mark.parametrize("synthesis", ["fft_grid", "random_in_bin"])
def test_wave_shaped_batch_equals_run_by_run(synthesis):
    from seapilot.sea.waves import WaveShapedMoment, realise_batch

    m = WaveShapedMoment(SEA, math.radians(135), 7.7167, synthesis=synthesis)
    one = [m.realise(0.05, 801, generator(s, "waves")) for s in (4, 9)]
    both, elevations = realise_batch(m, 0.05, 801, [generator(s, "waves") for s in (4, 9)])
    alone, none = realise_batch(m, 0.05, 801, [generator(s, "waves") for s in (4, 9)],
                                elevation=False)
    for i in range(2):
        assert np.array_equal(both[i], one[i].moment_Nm)
        assert np.array_equal(alone[i], one[i].moment_Nm)
        assert np.array_equal(elevations[i], one[i].elevation_m)
    assert none is None


@pytest.mark.parametrize("heading_deg", [135.0, 0.0])
def test_realise_is_transform_of_the_amplitudes(heading_deg):
    g = encounter_grid(SEA, 7.7167, math.radians(heading_deg), 0.05, 501)
    gains = np.vstack([np.exp(1j * g.omega_rad_s), np.ones(g.n_components)])
    c = np.empty((3, g.n_components), dtype=complex)
    fast = g.realise(gains, [generator(s) for s in range(3)], 501, amplitudes=c)
    for i, s in enumerate(range(3)):
        assert np.array_equal(c[i], g.amplitudes(generator(s)))
        slow = g.transform(gains * c[i], 501)
        np.testing.assert_allclose(fast[i], slow, rtol=0, atol=1e-14 * np.abs(slow).max())
