"""The command line end to end, and bad input: one line, exit 2, nothing written."""

import csv
import subprocess
import sys
from pathlib import Path

import pytest

from seapilot.cli import main
from seapilot.io.scenario import PACKAGED, load_scenario, scenario_to_toml

GOOD = load_scenario("liu2019").with_overrides(simulation={"duration_s": 20.0, "seeds": 2})


def run_cli(args, capsys):
    status = main(args)
    out, err = capsys.readouterr()
    return status, out, err


def test_reproduce_end_to_end(tmp_path, capsys):
    out_dir = tmp_path / "rep"
    status, out, err = run_cli(["reproduce", "--out", str(out_dir), "--seeds", "2",
                                "--duration", "30"], capsys)
    assert status == 0, err
    assert "MARE over the 14 Table 2 entries" in out
    with open(out_dir / "table2.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["metric", "smc_ndo", "asmc", "smc"]
    assert [r[0] for r in rows[1:]] == ["yaw_deg", "yaw_rate_deg_s", "rudder_deg",
                                        "rudder_rate_deg_s", "wave_moment_Nm",
                                        "ndo_estimate_Nm"]
    assert rows[-1][2] == "" and rows[-1][3] == "" and float(rows[-1][1]) > 0
    assert all(float(x) > 0 for r in rows[1:-1] for x in r[1:])
    for name in ("table2_spread.csv", "table2_vs_paper.csv", "timeseries_seed0.csv",
                 "scenario.toml", "fig3_wave_disturbance.png", "fig4_yaw.png",
                 "fig5_rudder.png", "fig6_rudder_spectrum.png", "fig7_rudder_moment.png",
                 "fig8_hydrodynamic_moment.png"):
        assert (out_dir / name).stat().st_size > 0, name
    # the scenario written is the scenario run, and reads back
    again = load_scenario(out_dir / "scenario.toml")
    assert again.simulation.seeds == 2 and again.simulation.duration_s == 30.0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_run_scenario_file(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text(scenario_to_toml(GOOD))
    status, out, err = run_cli(["run", str(path), "--out", str(tmp_path / "o"),
                                "--no-figures"], capsys)
    assert status == 0, err
    lines = (tmp_path / "o" / "metrics.csv").read_text().splitlines()
    assert lines[0].startswith("controller,seed,yaw_deg")
    assert len(lines) == 1 + 3 * 2


def test_scenarios_are_listed(capsys):
    status, out, _ = run_cli(["scenarios"], capsys)
    assert status == 0 and all(name in out for name in PACKAGED)


def test_console_script_runs_as_a_process(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "seapilot.cli", "reproduce", "--seeds", "1",
                           "--duration", "10", "--no-figures", "--out", str(tmp_path / "p")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "p" / "table2.csv").exists()


def scenario_with(tmp_path, edit):
    text = scenario_to_toml(GOOD)
    path = tmp_path / "bad.toml"
    path.write_text(edit(text))
    return path


BAD_SCENARIOS = {
    "negative Hs": (lambda t: t.replace("hs_m = 1.5", "hs_m = -1.5"), "sea.hs_m"),
    "zero Hs": (lambda t: t.replace("hs_m = 1.5", "hs_m = 0"), "sea.hs_m"),
    "zero period": (lambda t: t.replace("period_s = 7.5", "period_s = 0.0"), "sea.period_s"),
    "zero dt": (lambda t: t.replace("dt_s = 0.1", "dt_s = 0.0"), "simulation.dt_s"),
    "negative duration": (lambda t: t.replace("duration_s = 20.0", "duration_s = -5.0"),
                          "simulation.duration_s"),
    "unknown controller": (lambda t: t.replace("[controllers.smc]", "[controllers.fuzzy]"),
                           "controllers.fuzzy"),
    "unknown key": (lambda t: t.replace("hs_m = 1.5", "hs_m = 1.5\nhss_m = 2.0"), "sea.hss_m"),
    "unknown gain": (lambda t: t.replace("eta = 2.0", "etta = 2.0"), "controllers.smc.etta"),
    "unstable NDO": (lambda t: t.replace("ndo_gain = 23.0", "ndo_gain = 30.0"),
                     "controllers.smc_ndo.ndo_gain"),
    "zero rudder limit": (lambda t: t.replace("max_angle_deg = 25.0", "max_angle_deg = 0.0"),
                          "steering.max_angle_deg"),
    "negative rate limit": (lambda t: t.replace("max_rate_deg_s = 15.0",
                                                "max_rate_deg_s = -15.0"),
                            "steering.max_rate_deg_s"),
    "wrong type": (lambda t: t.replace("hs_m = 1.5", 'hs_m = "big"'), "sea.hs_m"),
    "bad choice": (lambda t: t.replace('spectrum = "ittc_t1"', 'spectrum = "pm"'),
                   "sea.spectrum"),
    "malformed TOML": (lambda t: t.replace("[sea]", "[sea"), "scenario"),
    "unknown section": (lambda t: t + "\n[wind]\nspeed = 3\n", "wind"),
    "speed beyond RAO table": (lambda t: t.replace("speed_kn = 15.0", "speed_kn = 25.0"),
                               "vessel.speed_kn"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_bad_scenario_one_line_exit_2_no_output(case, tmp_path, capsys):
    edit, field = BAD_SCENARIOS[case]
    path = scenario_with(tmp_path, edit)
    out_dir = tmp_path / "never"
    status, out, err = run_cli(["run", str(path), "--out", str(out_dir)], capsys)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("seapilot: error: ") and field in lines[0]
    assert "Traceback" not in err
    assert not out_dir.exists()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "does/not/exist.toml"], "no such file"),
        (["reproduce", "--seeds", "0"], "--seeds"),
        (["reproduce", "--seeds", "many"], "--seeds"),
        (["reproduce", "--duration", "-1"], "--duration"),
        (["reproduce", "--duration", "nan"], "--duration"),
        (["reproduce", "--reading", "spectral"], "--reading"),
        (["reproduce", "--frobnicate"], "unrecognized"),
        (["launch"], "invalid choice"),
    ],
)
def test_bad_options_one_line_exit_2(args, needle, capsys, tmp_path):
    status, out, err = run_cli([*args, "--out", str(tmp_path / "x")] if args[0] == "reproduce"
                               else args, capsys)
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and needle in err
    assert not (tmp_path / "x").exists()


def test_unwritable_output_folder(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    for target in (blocker, blocker / "sub", Path("/proc/seapilot-out")):
        status, _, err = run_cli(["reproduce", "--seeds", "1", "--duration", "5",
                                  "--out", str(target)], capsys)
        assert status == 2, target
        assert len(err.strip().splitlines()) == 1 and "--out" in err
    assert blocker.read_text() == "not a folder"


def test_failed_run_leaves_existing_output_untouched(tmp_path, capsys, monkeypatch):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    (out_dir / "table2.csv").write_text("old results\n")
    (out_dir / ".seapilot").write_text("")  # an earlier run's folder
    import seapilot.io.plotting as plotting  # reproduce imports it when it draws

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(plotting, "save_paper_figures", boom)
    status, _, err = run_cli(["reproduce", "--seeds", "1", "--duration", "5", "--out",
                              str(out_dir)], capsys)
    assert status == 130
    assert (out_dir / "table2.csv").read_text() == "old results\n"
    assert sorted(p.name for p in out_dir.iterdir()) == [".seapilot", "table2.csv"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_run_judges_a_policy_beside_the_scenario_controllers(tmp_path, monkeypatch, capsys):
    # seapilot run --policy MODULE:NAME: the policy's rows in metrics.csv are those of
    # simulate_scenario with the same PolicyController, on the same seeds.
    import csv

    import numpy as np

    from seapilot import load_scenario, simulate_scenario
    from seapilot.control.policy import ObservationSpec, PolicyController

    (tmp_path / "mypolicy.py").write_text(
        "import numpy as np\n\ndef hold(obs):\n"
        "    return np.clip(2.0 * obs[:1] + obs[1:2], -1.0, 1.0)\n", encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    args = ["run", "liu2019", "--seeds", "2", "--duration", "20", "--policy", "mypolicy:hold",
            "--out", "out", "--no-figures", "--no-report"]
    assert main(args) == 0
    assert "hold" in capsys.readouterr().out
    rows = [r for r in csv.DictReader(open(tmp_path / "out" / "metrics.csv"))
            if r["controller"] == "hold"]
    import mypolicy

    s = load_scenario("liu2019").with_overrides(simulation={"seeds": 2, "duration_s": 20.0})
    ctl = PolicyController(mypolicy.hold, ObservationSpec.for_steering(s.steering_machine()),
                           name="hold")
    with pytest.warns(Warning):
        expected = simulate_scenario(s, [ctl])["hold"].metrics["yaw_deg"]
    assert np.allclose([float(r["yaw_deg"]) for r in rows], expected, rtol=1e-7)
    assert main(["run", "liu2019", "--policy", "mypolicy"]) == 2
    assert "--policy: must be MODULE:NAME" in capsys.readouterr().err


def test_verdict_judges_a_policy_s_course_keeping(tmp_path, monkeypatch, capsys):
    import json

    (tmp_path / "pol.py").write_text(
        "import numpy as np\n\ndef hold(obs):\n"
        "    return np.clip(2.0 * obs[:1] + obs[1:2], -1.0, 1.0)\n", encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    base = ["verdict", "liu2019", "--seeds", "2", "--duration", "20", "--no-figures",
            "--no-report"]
    assert main([*base, "--policy", "pol:hold", "--out", "v"]) == 0
    capsys.readouterr()
    data = json.loads((tmp_path / "v" / "verdict.json").read_text())
    assert data["course_keeping"]["controller"] == "hold"
    assert main([*base, "--policy", "pol:hold", "--controller", "smc", "--out", "w"]) == 2
    assert "give --policy or --controller, not both" in capsys.readouterr().err
    assert not (tmp_path / "w").exists()


def test_a_closed_pipe_ends_the_command_quietly(monkeypatch):
    # `seapilot ships | head -1`: the reader went away; no traceback, status 141 as Unix
    # tools give.
    from seapilot.cli import commands

    def closed(argv):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(commands, "_main", closed)
    assert main(["ships"]) == 141
