"""Plant choice in scenarios: the 4-DOF plant in the paper's comparison, and its commands."""

import csv
import math

import numpy as np
import pytest

from seapilot.cli import main
from seapilot.errors import ConfigError
from seapilot.io.scenario import load_scenario, scenario_to_toml
from seapilot.models.fourdof import FourDofModel, FourDofWaveForces
from seapilot.models.vessel import YawModel
from seapilot.seeding import generator
from seapilot.sim.metrics import TABLE2_ROWS, table2_metrics
from seapilot.studies.runner import realise_disturbance, simulate_scenario

SHORT = load_scenario("liu2019").with_overrides(simulation={"duration_s": 30.0, "seeds": 2})
FOUR = SHORT.with_overrides(vessel={"plant": "fourdof"})


def run_cli(args, capsys):
    status = main(args)
    out, err = capsys.readouterr()
    return status, out, err


def test_scenario_builds_the_chosen_plant_and_designs_on_1dof_coefficients():
    assert isinstance(SHORT.plant(), YawModel)
    plant = FOUR.plant()
    assert isinstance(plant, FourDofModel)
    assert plant.speed_m_s == SHORT.vessel.speed_m_s
    assert isinstance(FOUR.disturbance(), FourDofWaveForces)
    for name in FOUR.controllers:
        assert FOUR.controller(name).design == SHORT.controller(name).design
    # the plant is an ordinary field: it round-trips through TOML like any other
    text = scenario_to_toml(FOUR)
    assert 'plant = "fourdof"' in text


def test_fourdof_excitation_is_the_same_seeded_sea_as_the_1dof_moment():
    seeds = [0, 1, 2]
    m1, e1 = realise_disturbance(SHORT, seeds)
    m4, e4 = realise_disturbance(FOUR, seeds)
    assert m1.shape == (3, 601) and m4.shape == (3, 3, 601)
    # yaw row: the same waves through the same RAO, up to the rounding of a matrix product
    assert np.max(np.abs(m4[:, 2] - m1)) < 1e-12 * m1.std()
    assert np.array_equal(e4, e1)
    assert (m4[:, :2].std(axis=-1) > 0).all()  # sway and roll are excited too


@pytest.mark.parametrize("row, dof", [(0, "sway"), (1, "roll")])
def test_sway_and_roll_excitation_variance_matches_the_spectral_integral(row, dof):
    """Mean square over long records = int S(w) |F(w)|^2 dw within 5 % (8 seeds x 2000 s)."""
    waves = FOUR.disturbance()
    rao = getattr(waves, f"{dof}_rao")
    lo, hi = waves.spectrum.frequency_range()
    w = np.linspace(lo, hi, 4001)
    f = np.abs(rao(w, waves.speed_m_s, waves.heading_rad))
    expected = np.trapezoid(waves.spectrum.density(w) * f**2, w)
    ms = [np.mean(waves.realise(0.25, 8001, generator(s, "waves")).excitation[row] ** 2)
          for s in range(8)]
    assert np.mean(ms) == pytest.approx(expected, rel=0.05)


def test_fourdof_runs_every_controller_and_adds_roll_and_speed_loss():
    results = simulate_scenario(FOUR)
    assert list(results) == ["smc_ndo", "asmc", "smc"]
    for batch in results.values():
        metrics = table2_metrics(batch)
        assert list(metrics) == [m for m, _, _ in TABLE2_ROWS] + [
            "roll_deg", "speed_loss_kn", "max_heading_deviation_deg", "rate_limit_fraction"]
        assert (metrics["roll_deg"] > 0.1).all() and np.isfinite(metrics["roll_deg"]).all()
        # waves and steering cost speed: a positive loss, small against 15 kn
        assert (metrics["speed_loss_kn"] > 0).all() and (metrics["speed_loss_kn"] < 1.5).all()
        assert np.allclose(metrics["roll_deg"], np.degrees(np.sqrt(np.mean(
            batch.roll_rad**2, axis=1))))
    one = simulate_scenario(SHORT, ["smc"])["smc"]
    assert list(table2_metrics(one)) == [m for m, _, _ in TABLE2_ROWS] + [
        "max_heading_deviation_deg", "rate_limit_fraction"]


def test_calm_water_on_the_fourdof_plant_has_no_roll_and_no_speed_loss():
    calm = FOUR.with_overrides(sea={"disturbance": "none"})
    metrics = table2_metrics(simulate_scenario(calm, ["smc_ndo"])["smc_ndo"])
    assert metrics["roll_deg"].max() < 1e-9 and np.abs(metrics["speed_loss_kn"]).max() < 1e-9
    assert metrics["yaw_deg"].max() < 1e-9


def test_ndo_removes_a_constant_yaw_moment_on_the_fourdof_plant_too():
    """The NDO's integral action does not need the plant to be the design model."""
    s = FOUR.with_overrides(simulation={"duration_s": 200.0, "seeds": 1},
                            sea={"disturbance": "constant", "moment_Nm": 3e5},
                            steering={"dead_band_deg": 0.0})
    results = simulate_scenario(s, ["smc_ndo", "smc"])
    tail = {n: abs(np.degrees(b.yaw_rad[0, -300:]).mean()) for n, b in results.items()}
    assert tail["smc_ndo"] < 0.02
    assert tail["smc"] > 5 * tail["smc_ndo"]


def test_wave_shaped_moment_is_refused_on_the_fourdof_plant():
    shaped = load_scenario("liu2019_wave_shaped")
    with pytest.raises(ConfigError, match=r"^sea\.moment: must be rao with vessel\.plant"):
        shaped.with_overrides(vessel={"plant": "fourdof"})
    # constant and sinusoidal moments act in yaw on either plant
    FOUR.with_overrides(sea={"disturbance": "sinusoidal", "moment_Nm": 1e5})


def test_reproduce_on_the_fourdof_plant_end_to_end(tmp_path, capsys):
    out_dir = tmp_path / "four"
    status, out, err = run_cli(["reproduce", "--plant", "fourdof", "--seeds", "2",
                                "--duration", "20", "--out", str(out_dir)], capsys)
    assert status == 0, err
    assert "fourdof plant" in out and "roll_deg" in out
    with open(out_dir / "table2.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["metric", "smc_ndo", "asmc", "smc"]
    assert [r[0] for r in rows[1:]] == [m for m, _, _ in TABLE2_ROWS] + ["roll_deg",
                                                                       "speed_loss_kn"]
    assert all(float(x) > 0 for x in rows[-2][1:] + rows[-1][1:])
    assert (out_dir / "fig_roll.png").stat().st_size > 0
    assert load_scenario(out_dir / "scenario.toml").vessel.plant == "fourdof"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["reproduce", "--plant", "sixdof"], "--plant: must be one of yaw1dof, fourdof"),
        (["reproduce", "--plant", "fourdof", "--reading", "wave_shaped"], "sea.moment"),
        (["manoeuvres", "--rudder", "0"], "--rudder"),
        (["manoeuvres", "--rudder", "wide"], "--rudder"),
        (["manoeuvres", "--zigzag", "10"], "--zigzag"),
        (["manoeuvres", "--zigzag", "10/100"], "--zigzag"),
        (["manoeuvres", "--duration", "20"], "--duration"),
    ],
)
def test_bad_options_one_line_exit_2_nothing_written(args, needle, tmp_path, capsys):
    status, out, err = run_cli([*args, "--out", str(tmp_path / "x")], capsys)
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and needle in err, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_unknown_plant_in_a_scenario_file_names_the_field(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(scenario_to_toml(SHORT).replace('plant = "yaw1dof"', 'plant = "sixdof"'))
    status, _, err = run_cli(["run", str(path), "--out", str(tmp_path / "never")], capsys)
    assert status == 2
    assert err.strip() == ("seapilot: error: vessel.plant: must be one of yaw1dof, fourdof, "
                           f"got 'sixdof' (in {path})")
    assert not (tmp_path / "never").exists()


def test_manoeuvres_command_end_to_end(tmp_path, capsys):
    out_dir = tmp_path / "man"
    status, out, err = run_cli(["manoeuvres", "--out", str(out_dir), "--rudder", "20",
                                "--zigzag", "10/10"], capsys)
    assert status == 0, err
    assert "tactical diameter" in out and "zig-zag 10/10: second overshoot" in out
    assert (out_dir / "fourdof_manoeuvres.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(out_dir / "fourdof_manoeuvres.csv", encoding="utf-8") as fh:
        rows = {(r["quantity"], r["unit"]): float(r["value"]) for r in csv.DictReader(fh)}
    assert 3.0 < rows[("turning circle 20 deg rudder: tactical diameter", "Lpp")] < 8.0
    assert math.isfinite(rows[("zig-zag 10/10: first overshoot", "deg")])
    assert "fourdof_manoeuvres.csv" in (out_dir / "report.html").read_text()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_failed_manoeuvres_leave_existing_output_untouched(tmp_path, capsys):
    out_dir = tmp_path / "man"
    out_dir.mkdir()
    (out_dir / "fourdof_manoeuvres.csv").write_text("old\n")
    status, _, err = run_cli(["manoeuvres", "--out", str(out_dir), "--duration", "30"], capsys)
    assert status == 2 and "--duration" in err
    assert [p.name for p in out_dir.iterdir()] == ["fourdof_manoeuvres.csv"]
    assert (out_dir / "fourdof_manoeuvres.csv").read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["man"]
