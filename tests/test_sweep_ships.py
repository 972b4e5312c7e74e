"""`seapilot sweep` with ship as an axis: each ship its own plant, design model and gains."""

from dataclasses import replace

import numpy as np
import pytest

from seapilot.cli.commands import main
from seapilot.errors import ConfigError
from seapilot.ships.library import ship
from seapilot.studies import runner
from seapilot.studies.campaign import ALLOWED_AXES, load_sweep, run_chunk, sweep_from_text

TEXT = ('[sweep]\nbase = "liu2019_wave_shaped"\nduration_s = 20\n[axes]\n'
        'ship = ["naval_vessel", "mariner", "kvlcc2"]\ncontroller = ["smc", "pid"]\n'
        'seeds = 2\n')


def test_ship_axis_sets_vessel_model_and_each_ship_runs_as_a_single_scenario():
    sw = sweep_from_text(TEXT)
    assert "ship" in ALLOWED_AXES
    assert [n for n, _ in sw.axes] == ["ship", "controller"] and sw.shape == (3, 2, 2)
    chunks = sw.chunks()
    assert [c.scenario.vessel.model for c in chunks] == ["naval_vessel", "mariner", "kvlcc2"]
    for chunk in chunks[1:]:
        s = chunk.scenario
        name = s.vessel.model
        assert s.plant().name == name
        # The ship's own steering limits, design model and default gains.
        assert np.degrees(s.steering_machine().max_angle_rad) == pytest.approx(
            ship(name).max_rudder_deg)
        smc = s.controller("smc")
        gains = ship(name).default_gains(s.vessel.speed_m_s)
        assert smc.k == pytest.approx(gains["smc"]["k"], rel=1e-12) and smc.k < 0.1
        assert smc.design == s.plant().coefficients
        got = run_chunk(chunk)  # (combos, seeds, metrics); metric 0 is yaw_deg
        one = replace(s, controllers={"smc": s.controllers["smc"], "pid": {}})
        want = runner.simulate_scenario(one, ["smc", "pid"], list(chunk.seeds), record="none")
        for i, controller in enumerate(("smc", "pid")):
            np.testing.assert_allclose(got[i, :, 0], want[controller].metrics["yaw_deg"],
                                       rtol=1e-9)
    # Different ships, different results.
    assert run_chunk(chunks[0])[0, 0, 0] != run_chunk(chunks[1])[0, 0, 0]


@pytest.mark.parametrize(("text", "message"), [
    (TEXT.replace('"kvlcc2"', '"ferry"'), "axes.ship: unknown ship 'ferry'; known: naval_vessel"),
    (TEXT.replace('"kvlcc2"', '"mariner"'), "axes.ship: has repeated values"),
    (TEXT.replace('["naval_vessel", "mariner", "kvlcc2"]', "[1, 2]"),
     "axes.ship: must be a non-empty list of ship names"),
    (TEXT.replace("liu2019_wave_shaped", "liu2019"),
     "the point ship = mariner is invalid: sea.moment: must be wave_shaped"),
])
def test_bad_ship_axis_is_one_clear_line(text, message):
    with pytest.raises(ConfigError, match=message):
        sweep_from_text(text)


def test_packaged_ship_sweep_and_cli_error(tmp_path, capsys):
    sw = load_sweep("ships")
    assert dict(sw.axes)["ship"] == ("naval_vessel", "mariner", "container", "tanker", "kvlcc2")
    bad = tmp_path / "bad.toml"
    bad.write_text(TEXT.replace('"kvlcc2"', '"ferry"'))
    assert main(["sweep", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "kvlcc2" in err
    assert not (tmp_path / "out").exists()
