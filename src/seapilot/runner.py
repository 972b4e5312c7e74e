"""Running scenarios: realise the seeded disturbance, build the components, integrate.

This is the glue between a :class:`~seapilot.scenario.Scenario` and the engine; it is what
``seapilot run`` and ``seapilot reproduce`` call, and what the Python API exposes as
:func:`simulate` (one run) and :func:`simulate_scenario` (all controllers, all seeds).
All controllers of a scenario see the same wave realisations (common random numbers), so
their differences are the controllers', not the seas'.
"""

from __future__ import annotations

import numpy as np

from .engine import BatchResult, SimulationResult, simulate_batch
from .errors import ConfigError
from .scenario import Scenario, load_scenario
from .seeding import generator


def realise_disturbance(scenario: Scenario, seeds) -> tuple[np.ndarray, np.ndarray]:
    """Wave excitation and elevation of each seed, sampled every ``dt/2``.

    Returns
    -------
    moments_Nm : ndarray, shape (n_seeds, 2 n_steps + 1) or (n_seeds, 3, 2 n_steps + 1)
        Wave yaw moment; for a disturbance with several degrees of freedom (the 4-DOF
        plant's :class:`~seapilot.fourdof.FourDofWaveForces`) the sway force, roll moment
        and yaw moment stacked, as :func:`~seapilot.engine.simulate_batch` takes them.
    elevations_m : ndarray, shape (n_seeds, 2 n_steps + 1)
        Elevation is NaN for disturbances without waves.

    Examples
    --------
    >>> s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 1.0},
    ...                                             vessel={"plant": "fourdof"})
    >>> realise_disturbance(s, [0, 1])[0].shape
    (2, 3, 21)
    """
    sim = scenario.simulation
    n_samples = 2 * sim.n_steps + 1
    disturbance = scenario.disturbance()
    moments = None
    elevations = np.full((len(seeds), n_samples), np.nan)
    for i, seed in enumerate(seeds):
        series = disturbance.realise(0.5 * sim.dt_s, n_samples, generator(seed, "waves"))
        excitation = getattr(series, "excitation", series.moment_Nm)
        if moments is None:
            moments = np.empty((len(seeds), *np.shape(excitation)))
        moments[i] = excitation
        if series.elevation_m is not None:
            elevations[i] = series.elevation_m
    if moments is None:
        moments = np.empty((0, n_samples))
    return moments, elevations


def simulate_scenario(
    scenario: Scenario | str,
    controllers: list[str] | None = None,
    seeds: list[int] | None = None,
) -> dict[str, BatchResult]:
    """Simulate every controller of a scenario over its seeds.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario, a packaged scenario name or a TOML path.
    controllers : list of str, optional
        Subset of the scenario's controllers (default: all, in the scenario's order).
    seeds : list of int, optional
        Seeds (default: the scenario's).

    Returns
    -------
    dict of str to BatchResult
        One batch per controller, in order.

    Examples
    --------
    >>> s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 20, "seeds": 2})
    >>> results = simulate_scenario(s)
    >>> list(results), results["smc"].n_runs
    (['smc_ndo', 'asmc', 'smc'], 2)
    """
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    names = list(controllers) if controllers is not None else list(scenario.controllers)
    for name in names:
        if name not in scenario.controllers:
            raise ConfigError("controller", f"must be one of the scenario's controllers "
                                            f"({', '.join(scenario.controllers)}), got {name!r}")
    seeds = tuple(seeds) if seeds is not None else scenario.simulation.seed_list
    moments, elevations = realise_disturbance(scenario, seeds)
    plant, steering, sim = scenario.plant(), scenario.steering_machine(), scenario.simulation
    reference, observer = scenario.reference_signal(), scenario.observer()
    sensor_model = scenario.sensor_model()
    sensors = sensor_model.realise(seeds, sim.n_steps) if sensor_model is not None else None
    out = {}
    for name in names:
        batch = simulate_batch(plant, steering, scenario.controller(name), moments, sim.dt_s,
                               sim.n_steps, elevations_m=elevations, seeds=seeds,
                               controller_sampling=sim.controller_sampling,
                               reference=reference, sensors=sensors, observer=observer)
        batch.meta["scenario"] = scenario.name
        out[name] = batch
    return out


def simulate(scenario: Scenario | str = "liu2019", controller: str = "smc_ndo",
             seed: int = 0) -> SimulationResult:
    """Simulate one controller for one wave seed.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario, a packaged scenario name or a TOML path.
    controller : str
        ``"smc_ndo"``, ``"asmc"`` or ``"smc"`` (gains from the scenario, or defaults).
    seed : int
        Wave seed.

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 30})
    >>> r = simulate(s, "smc", seed=1)
    >>> float(r.time_s[-1]), r.to_pandas().shape[0]
    (30.0, 301)
    """
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    if controller not in scenario.controllers:
        from dataclasses import replace

        from .controllers import CONTROLLERS
        if controller not in CONTROLLERS:
            raise ConfigError("controller", f"must be one of {', '.join(CONTROLLERS)}, "
                                            f"got {controller!r}")
        scenario = replace(scenario, controllers={**scenario.controllers, controller: {}})
    return simulate_scenario(scenario, [controller], [seed])[controller].run(0)


def metrics_csv(results) -> str:
    """Per-run metrics, tidy: one row per controller and seed."""
    import pandas as pd

    from .metrics import table2_metrics

    frames = []
    for name, batch in results.items():
        frame = pd.DataFrame(table2_metrics(batch))
        frame.insert(0, "seed", batch.seeds)
        frame.insert(0, "controller", name)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True).to_csv(index=False, float_format="%.8g")


def run_scenario_files(scenario: Scenario, out_dir, figures: bool = True,
                       report: bool = True) -> tuple[str, list[str]]:
    """Run a scenario and write its results into ``out_dir`` atomically.

    Files: ``metrics.csv`` (per run), ``summary.csv`` (mean, std, 95 % interval over
    seeds), ``timeseries_seed<N>.csv`` (first seed), ``scenario.toml`` (as run) and, with
    ``figures``, the PNG figures of :func:`seapilot.plotting.save_paper_figures`; with
    ``report``, ``report.html`` (:func:`seapilot.report.write_report`) over all of them.

    Returns
    -------
    summary : str
        A printable summary table.
    files : list of str
        Names of the files written.
    """
    from .outputs import staged_output
    from .plotting import save_paper_figures, scenario_caption
    from .reproduce import spread_csv, table2_csv, table2_from_results, timeseries_csv
    from .scenario import scenario_to_toml

    with staged_output(out_dir) as stage:
        results = simulate_scenario(scenario)
        table = table2_from_results(results)
        sim = scenario.simulation
        outputs = {
            "metrics.csv": metrics_csv(results),
            "summary.csv": spread_csv(table),
            "table.csv": table2_csv(table),
            f"timeseries_seed{sim.first_seed}.csv": timeseries_csv(results),
            "scenario.toml": scenario_to_toml(scenario),
        }
        if not scenario.reference.is_course_keeping and scenario.reference.heading_changes_deg:
            from .coursechange import course_change_table

            changes = course_change_table(results, scenario.reference)
            outputs["course_change.csv"] = changes.to_csv(index=False, float_format="%.6g")
        for name, text in outputs.items():
            (stage / name).write_text(text, encoding="utf-8")
        files = list(outputs)
        if figures:
            paths = save_paper_figures(results, stage, scenario.particulars.vessel(),
                                       scenario.vessel.speed_m_s,
                                       caption=scenario_caption(scenario))
            files += [p.name for p in paths]
            if "course_change.csv" in outputs:
                from .plotting import figure_course_change

                figure_course_change(results, caption=scenario_caption(scenario)).savefig(
                    stage / "fig_course_change.png", dpi=110)
                files.append("fig_course_change.png")
        if report:
            from .report import write_report

            files.append(write_report(stage, scenario.name, label=str(out_dir)).name)
    frame = table.to_pandas()
    summary = (f"{scenario.name}: RMSE, mean over {sim.seeds} seeds x {sim.duration_s:g} s\n"
               + frame.to_string(float_format=lambda v: f"{v:.4g}"))
    return summary, files
