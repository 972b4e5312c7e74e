"""Why the 4-DOF ship rolls in the paper's sea: the numbers behind docs/fourdof.md.

For the packaged ``liu2019`` sea (ITTC, Hs 1.5 m, T1 7.5 s, waves from 135 deg, 15 kn) on
the 4-DOF plant it prints

* the encounter frequency of the spectrum's peak and the coupled roll mode (frequency and
  damping ratio of the eigenvalues of ``FourDofModel.jacobian()``), and which wave
  frequency meets the roll mode after the encounter shift;
* with the rudder held at zero (``controllers.OpenLoop``) on the same seeded seas: roll RMS
  and speed loss on the 4-DOF plant, and yaw-rate RMS on the 1-DOF plant;
* for each of the paper's controllers: roll RMS, the rudder variance in a band around the
  roll mode and the frequency of the roll spectrum's peak (Welch, averaged over seeds);
* the paired differences of the controllers' yaw RMSE on the 4-DOF plant (same seas, mean
  over seeds with a 95 % t interval);
* checks of the excitation: the mean square of the sway and roll rows over ``--check-seeds``
  seeds x 2000 s against the spectral integral ``int S |F|^2 dw`` (with the 95 % interval of
  that mean: the amplitudes are random, so it varies by seed), and the largest difference
  between the 4-DOF yaw row and the 1-DOF moment of the same seeds.

Run from the repository root::

    PYTHONPATH=src python scripts/fourdof_roll.py [--seeds 40] [--duration 600]
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from scipy.signal import welch

from seapilot.control.controllers import OpenLoop
from seapilot.errors import ConfigError
from seapilot.io.scenario import load_scenario
from seapilot.sea.waves import GRAVITY_M_S2, encounter_frequency
from seapilot.seeding import generator
from seapilot.sim.engine import simulate_batch
from seapilot.sim.metrics import (
    paired_difference,
    roll_rmse_deg,
    rudder_psd,
    speed_loss_kn,
    summarise,
    yaw_rate_rmse_deg_s,
    yaw_rmse_deg,
)
from seapilot.studies.reproduce import COLUMNS
from seapilot.studies.runner import realise_disturbance, simulate_scenario


def roll_mode(plant) -> tuple[float, float]:
    """Natural frequency (rad/s) and damping ratio of the coupled roll mode."""
    eig = np.linalg.eigvals(plant.jacobian())
    lam = eig[np.argmax(eig.imag)]  # the only oscillatory pair of the straight course
    return float(abs(lam)), float(-lam.real / abs(lam))


def wave_frequency_meeting(omega_e: float, speed_m_s: float, heading_rad: float) -> float:
    """Wave frequency whose encounter frequency is ``omega_e`` (the smaller root)."""
    c = -speed_m_s * math.cos(heading_rad) / GRAVITY_M_S2  # w_e = w + c w^2
    return omega_e if c == 0 else (-1.0 + math.sqrt(1.0 + 4.0 * c * omega_e)) / (2.0 * c)


def band_variance(omega, psd, lo, hi) -> float:
    """Integral of a one-sided PSD over ``[lo, hi]`` (trapezoid on the Welch grid)."""
    keep = (omega >= lo) & (omega <= hi)
    return float(np.trapezoid(psd[keep], omega[keep]))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=40, help="wave seeds (default 40)")
    p.add_argument("--duration", type=float, default=600.0, help="run length, s (default 600)")
    p.add_argument("--band", type=float, nargs=2, default=(1.0, 1.3), metavar=("LO", "HI"),
                   help="rudder-variance band, rad/s (default 1.0 1.3)")
    p.add_argument("--nperseg", type=int, default=2048, help="Welch segment, samples")
    p.add_argument("--check-seeds", type=int, default=8,
                   help="seeds of the 2000 s excitation check (default 8)")
    args = p.parse_args(argv)
    try:
        one = load_scenario("liu2019").with_overrides(
            simulation={"seeds": args.seeds, "duration_s": args.duration})
        four = one.with_overrides(vessel={"plant": "fourdof"})
    except ConfigError as exc:
        print(f"fourdof_roll: error: {exc}", file=sys.stderr)
        return 2
    sim, sea = four.simulation, four.sea
    speed, chi = four.vessel.speed_m_s, math.radians(sea.heading_deg)
    plant = four.plant()
    waves = four.disturbance()
    lo_w, hi_w = waves.spectrum.frequency_range()
    grid = np.linspace(lo_w, hi_w, 4001)
    for row, dof in ((0, "sway"), (1, "roll")):
        f = np.abs(getattr(waves, f"{dof}_rao")(grid, waves.speed_m_s, waves.heading_rad))
        expected = np.trapezoid(waves.spectrum.density(grid) * f**2, grid)
        ms = summarise(np.array([
            np.mean(waves.realise(0.25, 8001, generator(k, "waves")).excitation[row] ** 2)
            for k in range(args.check_seeds)]) / expected - 1.0)
        print(f"{dof} excitation: mean square / spectral integral - 1 = {ms['mean']:+.2%} "
              f"(95 % interval {ms['ci95_low']:+.2%} to {ms['ci95_high']:+.2%}; "
              f"{args.check_seeds} seeds x 2000 s)")
    w_peak = waves.spectrum.peak_frequency_rad_s
    w_n, zeta = roll_mode(plant)
    w_meet = wave_frequency_meeting(w_n, speed, chi)
    print(f"{four.name}, 4-DOF plant: {sim.seeds} seeds x {sim.duration_s:g} s")
    print(f"spectral peak {w_peak:.3f} rad/s, at encounter "
          f"{float(encounter_frequency(w_peak, speed, chi)):.3f} rad/s")
    ratio = float(waves.spectrum.density(w_meet) / waves.spectrum.density(w_peak))
    print(f"coupled roll mode {w_n:.4f} rad/s, damping ratio {zeta:.4f}; met by waves of "
          f"{w_meet:.3f} rad/s (spectral density {ratio:.2f} of the peak's)")
    lag = np.angle(waves.roll_rao(np.array([w_meet]), speed, chi)[0]
                   / waves.yaw_rao(np.array([w_meet]), speed, chi)[0], deg=True)
    print(f"at {w_meet:.3f} rad/s the wave roll moment's phase minus the yaw moment's: "
          f"{lag:+.1f} deg")

    held = OpenLoop()
    moments, elevations = realise_disturbance(four, sim.seed_list)
    free4 = simulate_batch(plant, four.steering_machine(), held, moments, sim.dt_s,
                           sim.n_steps, elevations_m=elevations)
    m1, e1 = realise_disturbance(one, sim.seed_list)
    print(f"4-DOF yaw row against the 1-DOF moment: max |difference| "
          f"{np.max(np.abs(moments[:, 2] - m1)):.2g} N m on {m1.std():.3g} N m RMS")
    free1 = simulate_batch(one.plant(), one.steering_machine(), held, m1, sim.dt_s,
                           sim.n_steps, elevations_m=e1)
    print(f"rudder held at zero: 4-DOF roll RMS {np.mean(roll_rmse_deg(free4)):.2f} deg, "
          f"speed loss {np.mean(speed_loss_kn(free4)):+.3f} kn, yaw rate RMS "
          f"{np.mean(yaw_rate_rmse_deg_s(free4)):.3f} deg/s; 1-DOF yaw rate RMS "
          f"{np.mean(yaw_rate_rmse_deg_s(free1)):.3f} deg/s")

    lo, hi = args.band
    fs = 1.0 / sim.dt_s
    band = f"rudder var {lo:g}-{hi:g} rad/s (deg^2)"
    print(f"{'controller':<10} {'roll RMS (deg)':>15} {band:>34} {'roll PSD peak (rad/s)':>22}")
    batches = simulate_scenario(four)
    for name, batch in batches.items():
        w, psd = rudder_psd(batch, nperseg=args.nperseg)
        f, roll = welch(np.degrees(batch.roll_rad), fs=fs,
                        nperseg=min(args.nperseg, batch.roll_rad.shape[-1]), axis=-1)
        roll = roll.mean(axis=0)
        print(f"{COLUMNS.get(name, name):<10} {np.mean(roll_rmse_deg(batch)):>15.2f} "
              f"{band_variance(w, psd, lo, hi):>34.1f} "
              f"{2.0 * math.pi * f[np.argmax(roll)]:>22.3f}")
    names = list(batches)
    print("4-DOF yaw RMSE, paired differences over the same seas (deg):")
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            d = paired_difference(yaw_rmse_deg(batches[a]), yaw_rmse_deg(batches[b]))
            print(f"  {COLUMNS.get(a, a)} - {COLUMNS.get(b, b)}: {d['mean']:+.4f} "
                  f"[{d['ci95_low']:+.4f}, {d['ci95_high']:+.4f}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
