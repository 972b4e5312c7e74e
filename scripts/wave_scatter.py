"""How much a 600 s realisation's RMS scatters between seeds, for each way of realising a sea.

The numbers of the "Realisation" paragraph of ``docs/model.md``: for the packaged
``liu2019`` sea (and ``liu2019_wave_shaped`` for the moment of that reading) it prints, over
the seeds, the coefficient of variation (std / mean) of each run's RMS wave elevation and
RMS wave moment, for

* ``fft_grid`` (the default): Gaussian complex amplitudes on the inverse-FFT grid;
* the same grid with fixed amplitudes ``|c_j| = sqrt(2 E_j)`` and uniform phases (the
  "common error" the default avoids; not a synthesis seapilot offers);
* ``random_in_bin`` (release 0.1): random frequencies in equal bins, fixed amplitudes;

and the number of components of each grid. With ``--blocks N`` it also takes the seed
means of the wave moment over N consecutive blocks of 40 seeds (0-39, 40-79, ...) in
both readings: how far seeds 0-39's mean lies from the others. Run from the repository
root::

    PYTHONPATH=src python scripts/wave_scatter.py [--seeds 200] [--duration 600] [--blocks 50]

Writes nothing.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from seapilot.io.scenario import load_scenario
from seapilot.sea.waves import encounter_grid
from seapilot.seeding import generator
from seapilot.studies.runner import realise_disturbance


def _cv(rms) -> float:
    rms = np.asarray(rms)
    return float(rms.std(ddof=1) / rms.mean())


def fixed_amplitude_rms(scenario, seeds) -> np.ndarray:
    """RMS elevation of each seed on the ``fft_grid`` grid with fixed amplitudes."""
    sim = scenario.simulation
    n_samples = 2 * sim.n_steps + 1
    sea = scenario.disturbance()
    grid = encounter_grid(sea.spectrum, sea.speed_m_s, sea.heading_rad, 0.5 * sim.dt_s,
                          n_samples, sea.n_components)
    out = []
    for seed in seeds:
        phase = generator(seed, "waves").uniform(0.0, 2.0 * np.pi, grid.n_components)
        c = np.sqrt(2.0 * grid.energy_m2) * np.exp(1j * phase)
        out.append(np.sqrt(np.mean(grid.transform(c, n_samples) ** 2)))
    return np.asarray(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=200)
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--blocks", type=int, default=0,
                        help="also the moment's means over this many blocks of 40 seeds")
    args = parser.parse_args(argv)
    seeds = list(range(args.seeds))
    print(f"between-seed scatter (std/mean) of a run's RMS, {args.seeds} seeds x "
          f"{args.duration:g} s")
    for name in ("liu2019", "liu2019_wave_shaped"):
        base = load_scenario(name).with_overrides(simulation={"duration_s": args.duration})
        sea = base.disturbance()
        sim = base.simulation
        grid = encounter_grid(sea.spectrum, 0.0 if name.endswith("shaped") else sea.speed_m_s,
                              sea.heading_rad, 0.5 * sim.dt_s, 2 * sim.n_steps + 1,
                              sea.n_components)
        print(f"{name}: fft_grid has {grid.n_components} components "
              f"(n_fft {grid.n_fft}) for the moment")
        for synthesis in ("fft_grid", "random_in_bin"):
            s = base.with_overrides(sea={"synthesis": synthesis})
            moments, elevations = realise_disturbance(s, seeds)
            m_rms = np.sqrt(np.mean(moments ** 2, axis=-1))
            e_rms = np.sqrt(np.mean(elevations ** 2, axis=-1))
            print(f"  {synthesis:14s} elevation {100 * _cv(e_rms):5.2f} %   "
                  f"moment {100 * _cv(m_rms):5.2f} %   "
                  f"mean moment RMS {m_rms.mean():9.0f} N m")
        if name == "liu2019":
            print(f"  fixed amplitudes on the grid: elevation "
                  f"{100 * _cv(fixed_amplitude_rms(base, seeds)):5.2f} %")
        if args.blocks:
            block_means(base, args.blocks)
    return 0


def block_means(scenario, n_blocks: int, size: int = 40) -> None:
    """Print seeds 0-39's moment mean against the means of ``n_blocks`` blocks of 40."""
    target = scenario.disturbance().theoretical_rms_Nm()
    means = []
    for b in range(n_blocks):
        moments, _ = realise_disturbance(scenario, range(b * size, (b + 1) * size),
                                         elevation=False)
        means.append(np.sqrt(np.mean(moments ** 2, axis=-1)).mean())
    dev = 100.0 * (np.asarray(means) / target - 1.0)
    rank = int(np.sum(dev < dev[0])) + 1
    print(f"  moment mean over {n_blocks} blocks of {size} seeds against the theory "
          f"{target:.0f} N m: seeds 0-{size - 1} {dev[0]:+.2f} % (rank {rank} from the "
          f"lowest), blocks {dev.min():+.2f} % to {dev.max():+.2f} %, their std "
          f"{dev.std(ddof=1):.2f} %, mean {dev.mean():+.2f} %")


if __name__ == "__main__":
    sys.exit(main())
