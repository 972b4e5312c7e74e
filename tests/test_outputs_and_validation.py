"""A newcomer's first hour: output folders, help, spellings, validation, written TOML.

The command-line checks run ``python -m seapilot.cli`` as a process (or ``cli.main`` in
this process, where a process adds only start-up time) with tiny runs, in a temporary
working folder, and check the exit status, the one-line stderr (no traceback) and which
files appear where.
"""

import argparse
import dataclasses
import math
import os
import re
import socket
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from seapilot.bounds import Range
from seapilot.cli import build_parser, main, scenariodoc
from seapilot.control.controllers import CONTROLLERS, GAIN_RANGES, SMC
from seapilot.control.reference import ReferenceModel
from seapilot.control.sensors import SensorModel, WaveFilter
from seapilot.errors import ConfigError, ParameterError
from seapilot.io.scenario import (
    ParticularsConfig,
    Scenario,
    SensorsConfig,
    SteeringConfig,
    controller_fields,
    load_scenario,
    scenario_from_dict,
    scenario_to_toml,
)
from seapilot.models.steering import SteeringMachine
from seapilot.models.vessel import VesselParticulars, YawModel
from seapilot.studies.runner import simulate_scenario

SRC = str(Path(__file__).resolve().parents[1] / "src")
TINY = ["--seeds", "1", "--duration", "2"]


def cli(args, cwd, module="seapilot.cli"):
    env = {**os.environ, "PYTHONPATH": SRC, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


class Done:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


@pytest.fixture
def inproc(tmp_path, monkeypatch, capsys):
    """``cli.main`` run in ``tmp_path`` as the working folder; returns status and output."""
    monkeypatch.chdir(tmp_path)

    def run(args):
        status = main(args)
        out, err = capsys.readouterr()
        return Done(status, out, err)
    return run


def one_error_line(proc, needle):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seapilot: error: "), proc.stderr
    assert needle in lines[0], lines[0]
    assert "Traceback" not in proc.stderr


# -- output folders ---------------------------------------------------------------------------

def test_reproduce_variants_have_their_own_default_folders(tmp_path, inproc):
    base = cli(["reproduce", *TINY, "--no-figures", "--no-report"], tmp_path)
    # Nothing on stderr but, with an empty kernel cache, the compile notices.
    noise = [line for line in base.stderr.splitlines()
             if not line.startswith(("seapilot: compiling ", "seapilot: compiled "))]
    assert base.returncode == 0 and noise == [], base.stderr
    first = (tmp_path / "results/liu2019/table2.csv").read_text()
    wave = inproc(["reproduce", *TINY, "--no-figures", "--no-report", "--reading",
                   "wave-shaped", "--plant", "fourdof"])
    # the other spelling is accepted, with one note line; the fourdof plant refuses the
    # wave-shaped moment (sway and roll need the RAOs) in one error line
    lines = wave.stderr.strip().splitlines()
    assert wave.returncode == 2 and len(lines) == 2, wave.stderr
    assert lines[0] == ("seapilot: note: --reading: 'wave-shaped' is spelled 'wave_shaped'; "
                        "accepted")
    four = inproc(["reproduce", *TINY, "--no-figures", "--no-report", "--plant", "fourdof"])
    assert four.returncode == 0, four.stderr
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["liu2019",
                                                                        "liu2019_fourdof"]
    assert (tmp_path / "results/liu2019/table2.csv").read_text() == first
    assert load_scenario(tmp_path / "results/liu2019_fourdof/scenario.toml").vessel.plant \
        == "fourdof"


def test_run_and_reproduce_do_not_share_a_default_folder(tmp_path, inproc):
    proc = inproc(["run", "liu2019_wave_shaped", *TINY, "--no-figures", "--no-report"])
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "results/run_liu2019_wave_shaped/metrics.csv").is_file()
    assert not (tmp_path / "results/liu2019_wave_shaped").exists()


def test_report_refuses_a_folder_without_results(tmp_path, inproc):
    (tmp_path / "empty").mkdir()
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "sub").mkdir()
    (tmp_path / "notes" / "sub" / "other.csv").write_text("a,b\n1,2\n")  # not at the top
    one_error_line(cli(["report", "empty"], tmp_path), "holds no seapilot results")
    one_error_line(inproc(["report", "notes"]), "holds no seapilot results")
    assert not list(tmp_path.glob("*/report.html"))


def test_scenariodoc_has_a_parser_and_writes_only_where_asked(tmp_path):
    proc = cli(["--help"], tmp_path, module="seapilot.cli.scenariodoc")
    assert proc.returncode == 0 and "--out PATH" in proc.stdout
    proc = cli([], tmp_path, module="seapilot.cli.scenariodoc")
    assert proc.returncode == 0 and proc.stdout.startswith("# Scenario file reference")
    assert list(tmp_path.iterdir()) == []  # nothing written relative to the cwd
    target = tmp_path / "ref.md"
    target.write_text("mine\n")
    assert scenariodoc.main(["--out", str(target)]) == 2
    assert target.read_text() == "mine\n"
    assert scenariodoc.main(["--out", str(target), "--overwrite"]) == 0
    assert target.read_text() == scenariodoc.scenario_reference()


def test_fourdof_benchmark_does_not_overwrite_without_asking(tmp_path):
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "fourdof_comparison.py"
    target = tmp_path / "table.csv"
    target.write_text("mine\n")
    env = {**os.environ, "PYTHONPATH": SRC, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, str(script), "--out", str(target)], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--overwrite" in proc.stderr
    assert target.read_text() == "mine\n"
    assert "/work/" not in script.read_text() and "venv" not in script.read_text()


def test_a_later_run_removes_staging_folders_of_killed_runs(tmp_path, inproc):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    host = "".join(c if c.isalnum() or c in "_." else "_" for c in socket.gethostname())
    killed = tmp_path / f".o.staging-{int(dead.stdout)}@{host}-abc123"
    old_style = tmp_path / ".o.staging-k2j4h5"
    live = tmp_path / f".o.staging-{os.getpid()}@{host}-live00"  # this process: running
    elsewhere = tmp_path / f".o.staging-{int(dead.stdout)}@another_host-x"
    for folder in (killed, old_style, live, elsewhere):
        folder.mkdir()
        (folder / "metrics.csv").write_text("partial\n")
    proc = inproc(["run", "liu2019", *TINY, "--no-figures", "--no-report", "--out", "o"])
    assert proc.returncode == 0, proc.stderr
    assert not killed.exists() and not old_style.exists()
    assert live.exists() and elsewhere.exists()
    assert (tmp_path / "o" / "metrics.csv").read_text() != "partial\n"


# -- help -------------------------------------------------------------------------------------

def _subparsers():
    parser = build_parser()
    return next(a for a in parser._actions
                if isinstance(a, argparse._SubParsersAction)).choices


def test_every_option_says_its_default():
    for command, sub in _subparsers().items():
        for action in sub._actions:
            if action.option_strings == ["-h", "--help"]:
                continue
            assert action.help, f"{command} {action.dest}: no help text"
            if action.option_strings:
                assert "default" in action.help, f"{command} {action.option_strings}: no default"


@pytest.mark.parametrize(("command", "option", "words"), [
    ("reproduce", "--out", ["results/liu2019", "_wave_shaped", "_fourdof"]),
    ("reproduce", "--seeds", ["[1, 100000]", "40"]),
    ("manoeuvres", "--rudder", ["deg", "(0, 35]", "default 25"]),
    ("manoeuvres", "--zigzag", ["deg", "(0, 90]", "default 10/10"]),
    ("run", "--seeds", ["[1, 100000]"]),
    ("run", "--duration", [" s,", "86400"]),
    ("manoeuvres", "--duration", [" s,", "86400"]),
    ("sweep", "--policy", ["MODULE:NAME", "FILE.py:NAME", "searched last", "default: none"]),
    ("run", "--no-figures", ["default"]),
])
def test_help_gives_unit_and_range(command, option, words):
    sub = _subparsers()[command]
    text = next(a.help for a in sub._actions if option in a.option_strings)
    for word in words:
        assert word in text, (command, option, text)


def test_help_prints_and_scenarios_lists_the_sweeps(tmp_path):
    assert "results/run_NAME" in _subparsers()["run"].format_help()
    proc = cli(["scenarios"], tmp_path)
    assert proc.returncode == 0 and proc.stderr == ""
    assert "course_change" in proc.stdout and "headings" in proc.stdout
    assert "seapilot sweep NAME" in proc.stdout


# -- one spelling per name --------------------------------------------------------------------

def test_other_controller_spellings_are_accepted_with_a_note(tmp_path, inproc):
    text = scenario_to_toml(load_scenario("liu2019")).replace("[controllers.smc_ndo]",
                                                               "[controllers.SMCNDO]")
    (tmp_path / "s.toml").write_text(text.replace('moment = "rao"', 'moment = "wave-shaped"'))
    proc = inproc(["run", "s.toml", *TINY, "--no-figures", "--no-report", "--out", "o"])
    assert proc.returncode == 0, proc.stderr
    # Besides what the kernel cache's state says (compiling, or the numpy path while cold):
    assert [line for line in proc.stderr.splitlines()
            if "compil" not in line and "not cached yet" not in line] == [
        "seapilot: note: sea.moment: 'wave-shaped' is spelled 'wave_shaped'; accepted",
        "seapilot: note: controllers.SMCNDO: 'SMCNDO' is spelled 'smc_ndo'; accepted"]
    written = load_scenario(tmp_path / "o" / "scenario.toml")
    assert list(written.controllers)[0] == "smc_ndo" and written.sea.moment == "wave_shaped"
    assert (tmp_path / "o" / "summary.csv").read_text().count("smc_ndo") > 0
    assert "SMCNDO" not in (tmp_path / "o" / "summary.csv").read_text()


# -- validation where the parameter lives -----------------------------------------------------

def test_a_component_names_its_own_parameter_in_its_own_unit():
    with pytest.raises(ParameterError, match=r"^SteeringMachine\.max_angle_rad: .* rad, "
                                             r"got -0\.1$") as info:
        SteeringMachine(max_angle_rad=-0.1)
    assert isinstance(info.value, ValueError) and not isinstance(info.value, ConfigError)
    cases = [(lambda: ReferenceModel(max_rate_rad_s=0.0), "ReferenceModel.max_rate_rad_s"),
             (lambda: SensorModel(heading_noise_rad=-1.0), "SensorModel.heading_noise_rad"),
             (lambda: WaveFilter(YawModel().coefficients, -1.0),
              "WaveFilter.wave_frequency_rad_s"),
             (lambda: VesselParticulars(beam_m=0.0), "VesselParticulars.beam_m"),
             (lambda: VesselParticulars(n_ur_kg_m2_s=1.0), "VesselParticulars.n_ur_kg_m2_s")]
    for build, name in cases:
        with pytest.raises(ParameterError, match=f"^{name}: "):
            build()


def test_the_scenario_layer_names_the_key_the_file_and_the_range(tmp_path):
    # built in code without the schema's check, the degree key gets the component's error
    s = dataclasses.replace(Scenario(), steering=SteeringConfig(max_angle_deg=-5.0))
    with pytest.raises(ConfigError) as info:
        s.steering_machine()
    assert info.value.field == "steering.max_angle_deg"
    assert "SteeringMachine.max_angle_rad" in info.value.message
    assert "allowed here: > 0, <= 90" in info.value.message
    assert issubclass(ConfigError, ValueError)
    # from a file: the TOML key, the range in the key's unit, and the file
    path = tmp_path / "bad.toml"
    for section, key, value, needle in [
            ("controllers.smc", "eta", -1.0, "controllers.smc.eta: must be > 0 and <= 1e+06 "
                                             "rad/s^2, got -1.0"),
            ("controllers.smc_ndo", "eta0", -0.5, "controllers.smc_ndo.eta0: must be > 0"),
            ("controllers.asmc", "eta0", 20.0, "controllers.asmc.eta0: must lie in "
                                               "[eta_min, eta_max] = [1.0, 10.0]"),
            ("steering", "max_angle_deg", -5.0,
             "steering.max_angle_deg: must be > 0 and <= 90, got -5.0")]:
        path.write_text(f"[{section}]\n{key} = {value}\n")
        with pytest.raises(ConfigError) as info:
            load_scenario(path)
        assert str(info.value).startswith(needle), str(info.value)
        assert str(info.value).endswith(f"(in {path})")


def test_negative_switching_gains_fail_in_one_line(tmp_path, inproc):
    for controller, gain in (("smc", "eta"), ("smc_ndo", "eta0")):
        (tmp_path / "neg.toml").write_text(f"[controllers.{controller}]\n{gain} = -1.0\n")
        run = cli if controller == "smc" else lambda args, _: inproc(args)
        proc = run(["run", "neg.toml", *TINY, "--out", "never"], tmp_path)
        one_error_line(proc, f"controllers.{controller}.{gain}: must be > 0")
        assert not (tmp_path / "never").exists()


def test_with_overrides_validates_nested_changes():
    s = load_scenario("liu2019")
    t = s.with_overrides(controllers={"asmc": {"alpha": 3.5}, "pid": {"damping": 1.2}})
    assert t.controller("asmc").alpha == 3.5 and t.controller("asmc").eta_max == 10.0
    assert list(t.controllers) == ["smc_ndo", "asmc", "smc", "pid"]
    assert s.controller("asmc").alpha == 2.17  # the original is unchanged
    bad = [({"weather": {"speed": 1}}, "weather"),
           ({"wind": {"speed": 1}}, "wind.speed"),
           ({"controllers": {"asmc": {"alpha": -1.0}}}, "controllers.asmc.alpha"),
           ({"controllers": {"asmc": {"beta": 1.0}}}, "controllers.asmc.beta"),
           ({"controllers": {"asmc": {"alpha": "fast"}}}, "controllers.asmc.alpha"),
           ({"controllers": {"mpc": {}}}, "controllers.mpc"),
           ({"controllers": {"asmc": 3.5}}, "controllers.asmc"),
           ({"sea": {"hs_m": -1.0}}, "sea.hs_m"),
           ({"sea": 2.0}, "sea"),
           ({"reference": {"damping": 0.0}}, "reference.damping")]
    for change, field in bad:
        with pytest.raises(ConfigError) as info:
            s.with_overrides(**change)
        assert info.value.field == field, (change, str(info.value))


def test_one_default_per_parameter():
    s = Scenario()
    assert SteeringMachine() == s.steering_machine()
    assert SteeringMachine().time_constant_s == SteeringConfig().time_constant_s == 0.8
    assert ReferenceModel() == s.reference_model()
    assert VesselParticulars() == ParticularsConfig().vessel()
    noisy = dataclasses.replace(s, sensors=SensorsConfig(observer="wave_filter",
                                                         wave_frequency_rad_s=1.0))
    built = noisy.observer()
    default = WaveFilter(noisy.plant().coefficients, 1.0)
    for f in dataclasses.fields(WaveFilter):
        assert getattr(built, f.name) == getattr(default, f.name), f.name
    assert SensorModel() == SensorModel(*(0.0,) * 4)
    for name, cls in CONTROLLERS.items():
        design = YawModel().coefficients
        extra = {"rudder_limit_rad": 0.4} if "rudder_limit_rad" in controller_fields(name) \
            else {}
        ctl = cls(design=design, **extra)
        assert {g: getattr(ctl, g) for g in controller_fields(name)} == controller_fields(name)


def test_every_gain_has_a_documented_range():
    reference = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    for name, cls in CONTROLLERS.items():
        gains = set(controller_fields(name))
        assert set(GAIN_RANGES[name]) == gains, name
        for gain, allowed in GAIN_RANGES[name].items():
            assert allowed.doc, (name, gain)
            assert allowed.contains(controller_fields(name)[gain]), (name, gain)
            row = next(line for line in reference.split(f"[controllers.{name}]")[1].splitlines()
                       if line.startswith(f"| `{gain}` |"))
            assert allowed.text().removesuffix(allowed.unit).strip() in row, row
            documented = re.compile(rf"^\s+(\w+, )*{gain}(, \w+)* : float$", re.M)
            assert documented.search(cls.__doc__) or documented.search(SMC.__doc__), gain


# -- the written scenario.toml re-runs to the same bits ---------------------------------------

def _same_bits(a, b):
    assert list(a) == list(b)
    for name in a:
        x, y = a[name], b[name]
        np.testing.assert_array_equal(x.time_s, y.time_s)
        assert x.seeds == y.seeds and sorted(x.signals) == sorted(y.signals)
        for key in x.signals:
            np.testing.assert_array_equal(x.signals[key], y.signals[key], err_msg=key)


@pytest.mark.parametrize("variant", ["liu2019", "course_change", "sensors", "constant",
                                     "jonswap_ittc"])
def test_written_scenario_toml_reruns_to_the_same_bits(variant, tmp_path):
    short = {"simulation": {"duration_s": 20.0, "seeds": 2}}
    if variant == "course_change":
        s = load_scenario("course_change").with_overrides(
            simulation={"duration_s": 40.0, "seeds": 2},
            reference={"change_times_s": [5.0, 15.0, 25.0]})
    elif variant == "sensors":
        s = load_scenario("liu2019").with_overrides(
            **short, sensors={"heading_noise_deg": 0.2, "observer": "wave_filter"},
            controllers={"lqr": {"rate_weight": 5.0}})
    elif variant == "constant":
        # keys that do not act (the spectrum of a constant moment) are not written
        s = load_scenario("liu2019").with_overrides(
            **short, sea={"disturbance": "constant", "moment_Nm": 2e5, "gamma": 5.0})
    elif variant == "jonswap_ittc":
        s = load_scenario("liu2019").with_overrides(**short, sea={"gamma": 7.0})
    else:
        s = load_scenario("liu2019").with_overrides(**short)
    text = scenario_to_toml(s)
    data = tomllib.loads(text)
    for name in s.controllers:  # every gain is written, defaults included
        assert set(data["controllers"][name]) == set(controller_fields(name))
    if variant == "constant":
        assert set(data["sea"]) == {"disturbance", "moment_Nm"}
    if variant in ("jonswap_ittc", "liu2019"):
        assert "gamma" not in data["sea"] and "rms_moment_Nm" not in data["sea"]
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    again = load_scenario(path)
    _same_bits(simulate_scenario(s), simulate_scenario(again))
    assert scenario_to_toml(again) == text  # and it writes itself back unchanged


def test_range_text_and_bounds():
    r = Range(0.0, 1.0, low_open=True, unit="s")
    assert r.text() == "> 0 and <= 1 s"
    assert not r.contains(0.0) and r.contains(1.0) and not r.contains(math.nan)
    assert not r.contains(True) and not r.contains("1")
    assert scenario_from_dict({}).controllers == {n: {} for n in ("smc_ndo", "asmc", "smc")}


def test_an_out_of_range_option_is_named_as_the_option(tmp_path, inproc):
    one_error_line(inproc(["run", "liu2019", "--seeds", "200000", "--out", "never"]),
                   "--seeds: must be >= 1 and <= 100000, got 200000")
    one_error_line(inproc(["reproduce", "--duration", "0.01", "--out", "never"]),
                   "--duration: must be at least one step")
    assert not (tmp_path / "never").exists()
