"""seapilot's own autopilot in a live run (engage, standby, target, adjust, dodge) as
Signal K PUTs drive it, without a Signal K server: the decoder, the state, hostile
messages, the TCP stream's answers and the replay of what arrived at wall-clock times.
``tests/test_live_autopilot_api.py`` drives the same through a real server and the
plugin."""

from __future__ import annotations

import json
import math
import socket
import threading
import time

import numpy as np
import pytest

from seapilot.cli import main
from seapilot.errors import ConfigError
from seapilot.io.scenario import load_scenario
from seapilot.live.autopilot import Pilot
from seapilot.live.record import RecordWriter
from seapilot.live.session import live_run, prepare, record_header, replay
from seapilot.live.signalk import SignalKRejected, command_from_put
from seapilot.live.transport import Wire


def short(duration_s: float):
    return load_scenario("liu2019").with_overrides(simulation={"duration_s": duration_s})


def put(path: str, value, request_id: str | None = None) -> str:
    message = {"put": {"path": f"steering.autopilot.{path}", "value": value}}
    if request_id is not None:
        message["requestId"] = request_id
    return json.dumps(message)


def record(path, scenario, entries, controller="smc", standby=True, **header):
    """A record of PUTs on the Signal K TCP stream at the given steps, without a run;
    ``header`` replaces header values."""
    writer = RecordWriter(path)
    writer.start({**record_header(prepare(scenario, controller), controller,
                                  standby=standby), **header})
    for k, text in entries:
        writer.put(k, ("signalk-tcp:127.0.0.1:1", text))
    writer.close({}, {})
    return path


# -- the decoder ----------------------------------------------------------------------------
@pytest.mark.parametrize("path, value, expected", [
    ("state", "auto", ("autopilot_state", "auto")),
    ("state", "standby", ("autopilot_state", "standby")),
    ("mode", "compass", ("autopilot_mode", "compass")),
    ("actions.adjustHeading", -0.1, ("heading_adjust", -0.1)),
    ("actions.dodge", 0.2, ("dodge", 0.2)),
    ("actions.dodge", None, ("dodge", None)),
    ("target.headingMagnetic", 1.0, ("heading_target", 1.0)),
])
def test_autopilot_puts_decode(path, value, expected):
    assert command_from_put(put(path, value)) == expected


@pytest.mark.parametrize("body, path, kind", [
    ('{"value": "gps"}', "mode", "unsupported"),
    ('{"value": "gps"}', "mode", "unsupported"),
    ('{"value": "banana"}', "mode", "out_of_range"),
    ('{"value": "gps"}', "state", "out_of_range"),
    ('{"value": 1}', "state", "malformed"),
    ('{"value": ["auto"]}', "state", "malformed"),
    ('{"value": null}', "state", "malformed"),
    ('{}', "actions.dodge", "malformed"),  # no value is not null: nothing ends
    ('{"value": "0.1"}', "actions.dodge", "malformed"),
    ('{"value": 4.0}', "actions.adjustHeading", "out_of_range"),
    ('{"value": 1e999}', "actions.adjustHeading", "out_of_range"),
    ('{"value": NaN}', "actions.adjustHeading", "malformed"),
    ('{"value": true}', "actions.adjustHeading", "malformed"),
    ('{"value": -7.0}', "target.headingTrue", "out_of_range"),
    ('{"value": 1}', "engage", "unknown_path"),
])
def test_hostile_autopilot_puts_are_refused_by_kind(body, path, kind):
    with pytest.raises(SignalKRejected) as exc:
        command_from_put(body, f"steering.autopilot.{path}")
    assert exc.value.kind == kind
    assert f"steering.autopilot.{path}" in str(exc.value) or kind == "malformed"


# -- the state ------------------------------------------------------------------------------
def test_the_pilot_engages_on_the_heading_keeps_its_target_and_dodges_only_engaged():
    pilot = Pilot(engaged=False)
    assert pilot.apply("dodge", 0.1, psi=0.3, delta=0.0) == "dodge needs the autopilot engaged"
    assert pilot.apply("autopilot_state", "auto", psi=0.3, delta=0.0) is None
    assert pilot.steered_rad == 0.3 and pilot.state == "auto"
    pilot.apply("heading_adjust", -0.05, psi=0.31, delta=0.0)
    assert pilot.steered_rad == pytest.approx(0.25)
    pilot.apply("dodge", 0.0, psi=0.3, delta=0.0)
    pilot.apply("dodge", 0.2, psi=0.3, delta=0.0)
    assert pilot.mode == "dodge" and pilot.steered_rad == pytest.approx(0.45)
    pilot.apply("autopilot_mode", "compass", psi=0.3, delta=0.0)  # ends the dodge
    assert pilot.mode == "compass" and pilot.steered_rad == pytest.approx(0.25)
    pilot.apply("autopilot_state", "standby", psi=0.3, delta=-0.07)
    assert pilot.hold_rad == -0.07 and pilot.target_rad == pytest.approx(0.25)
    # a target across north is stored the short way round from the ship's heading
    pilot.apply("heading_target", 2 * math.pi - 0.1, psi=0.3, delta=0.0)
    assert pilot.target_rad == pytest.approx(-0.1)
    values = pilot.values(pilot.steered_rad)
    assert values["steering.autopilot.state"] == "standby"
    assert values["steering.autopilot.target.headingTrue"] == pytest.approx(2 * math.pi - 0.1)


# -- in the loop ----------------------------------------------------------------------------
def test_engage_target_adjust_and_disengage_steer_the_ship_and_hold_the_rudder(tmp_path):
    s = short(120.0)
    rec = record(tmp_path / "r.jsonl", s, [
        (10, put("state", "auto")),                       # engage: holds the heading
        (50, put("target.headingTrue", math.radians(30.0))),
        (60, put("actions.adjustHeading", math.radians(-5.0))),
        (900, put("state", "standby")),                   # disengage: the rudder holds
    ])
    run = replay(rec)
    sig = {k: v[0] for k, v in run.batch.signals.items()}
    engaged = sig["autopilot_engaged"]
    assert not engaged[:10].any() and engaged[10:900].all() and not engaged[900:].any()
    assert np.all(sig["rudder_rad"][:11] == 0.0)  # standby from the start: amidships
    assert sig["heading_target_rad"][10] == sig["yaw_rad"][10]
    assert sig["heading_target_rad"][50] == pytest.approx(math.radians(30.0), abs=1e-12)
    assert sig["heading_target_rad"][60] == pytest.approx(math.radians(25.0), abs=1e-12)
    assert math.degrees(sig["yaw_rad"][899]) == pytest.approx(25.0, abs=1.0)
    held = sig["rudder_rad"][900]
    assert np.all(sig["rudder_command_rad"][900:] == held)
    assert np.all(sig["rudder_rad"][900:] == held)
    assert run.counters["autopilot_commands"] == 3 and run.counters["heading_targets"] == 1


def test_dodge_steers_an_offset_until_it_ends(tmp_path):
    s = short(20.0)
    rec = record(tmp_path / "r.jsonl", s, [
        (5, put("actions.dodge", 0.1)),       # on standby: ignored, counted
        (10, put("state", "auto")),
        (20, put("actions.dodge", 0.0)),
        (30, put("actions.dodge", math.radians(10.0))),
        (40, put("actions.dodge", math.radians(-4.0))),
        (50, put("actions.dodge", None)),
    ])
    run = replay(rec)
    target = run.batch.signals["heading_target_rad"][0]
    psi10 = run.batch.signals["yaw_rad"][0, 10]
    assert target[20] == psi10
    assert target[30] == pytest.approx(psi10 + math.radians(10.0), abs=1e-12)
    assert target[40] == pytest.approx(psi10 + math.radians(6.0), abs=1e-12)
    assert target[50] == psi10
    assert run.counters["ignored_autopilot"] == 1 and run.counters["autopilot_commands"] == 5


def test_hostile_autopilot_messages_are_counted_logged_once_and_the_run_goes_on(tmp_path,
                                                                                 caplog):
    caplog.set_level("INFO", logger="seapilot.live")
    s = short(5.0)
    bad = [put("mode", "gps"), put("state", 3), put("actions.adjustHeading", "left"),
           '{"put": {"path": "steering.autopilot.actions.adjustHeading", "value": 1e999}}',
           '{"put": {"path": "steering.autopilot.state", "value": {"a": [1, 2]}}}',
           "{" * 5000, put("actions.dodge", [None])]
    rec = record(tmp_path / "r.jsonl", s, [(k, text) for k, text in enumerate(bad)]
                 + [(10, put("state", "auto"))])
    run = replay(rec)
    assert run.counters["unsupported"] == 1 and run.counters["out_of_range"] == 1
    assert run.counters["malformed"] == 5 and run.counters["autopilot_commands"] == 1
    assert run.counters["messages"] == len(bad) + 1  # each counted once, under one kind
    assert run.batch.signals["autopilot_engaged"][0, -1] == 1.0
    assert len([r for r in caplog.records if "unsupported #1" in r.getMessage()]) == 1


def test_autopilot_commands_in_external_steering_are_ignored_and_counted(tmp_path):
    rec = record(tmp_path / "r.jsonl", short(2.0), [(1, put("state", "standby"))],
                 controller="external", standby=False)
    assert replay(rec).counters["ignored_autopilot"] == 1


def test_standby_needs_an_autopilot_and_a_header_of_another_state_is_refused(tmp_path,
                                                                            capsys):
    assert main(["live", "liu2019", "--standby", "--duration", "1", "--speedup", "100",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("seapilot: error: --standby")
    assert not (tmp_path / "o").exists()
    for value in ("asleep", True):
        rec = record(tmp_path / "r.jsonl", short(2.0), [], autopilot=value)
        with pytest.raises(ConfigError, match="header value: autopilot: must be one of"):
            replay(rec)


# -- over the wire --------------------------------------------------------------------------
def test_the_signalk_tcp_stream_answers_autopilot_puts_and_publishes_the_state(tmp_path):
    """What the Signal K plugin does, from a thread at wall-clock times; the replay has the
    run's bits."""
    wire = Wire(signalk_tcp_port=0)
    port = wire.ports["signalk_tcp"]
    lines: list[dict] = []

    def state_values(message):
        return [v["value"] for v in message.get("updates", [{}])[0].get("values", [])
                if v["path"] == "steering.autopilot.state"]

    def read_until(reader, done):
        """Read messages into ``lines`` until ``done()`` (a safety limit of 20 s)."""
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            line = reader.readline()
            if not line:
                return
            lines.append(json.loads(line))
            if done():
                return

    def plugin():
        with socket.create_connection(("127.0.0.1", port), timeout=5) as c:
            reader = c.makefile("r", encoding="utf-8")
            lines.append(json.loads(reader.readline()))  # the hello
            # A plugin acts on the state it has seen: the first delta before the first PUT
            # (sent at once, a PUT can reach the run before its first step is published).
            read_until(reader, lambda: bool(state_values(lines[-1])))
            for i, (path, value) in enumerate([
                    ("state", "auto"), ("target.headingTrue", 0.4), ("mode", "gps"),
                    ("actions.adjustHeading", -0.1), ("actions.dodge", 0.05),
                    ("actions.dodge", None), ("state", "standby")]):
                c.sendall((put(path, value, f"r{i}") + "\n").encode())
                time.sleep(0.05)
            c.sendall(b'{"requestId": "bad", "put": not json}\n')
            states: list = []

            def answered_and_back_in_standby():
                states.extend(state_values(lines[-1]))
                return (sum("requestId" in m for m in lines) == 7 and "auto" in states
                        and states[-1] == "standby")

            read_until(reader, answered_and_back_in_standby)

    thread = threading.Thread(target=plugin, daemon=True)
    thread.start()
    try:
        run = live_run(short(30.0), "smc", speedup=20.0, wire=wire, standby=True,
                       record=tmp_path / "live.jsonl")
    finally:
        thread.join()
        wire.close()
    answers = {m["requestId"]: m["statusCode"] for m in lines if "requestId" in m}
    assert answers == {"r0": 200, "r1": 200, "r2": 400, "r3": 200, "r4": 200, "r5": 200,
                       "r6": 200}
    states = [v["value"] for m in lines if "updates" in m for v in m["updates"][0]["values"]
              if v["path"] == "steering.autopilot.state"]
    assert states[0] == "standby" and "auto" in states and states[-1] == "standby"
    assert run.counters["autopilot_commands"] == 5 and run.counters["unsupported"] == 1
    again = replay(tmp_path / "live.jsonl")
    assert again.counters == run.counters
    for name, value in run.batch.signals.items():
        assert np.array_equal(value, again.batch.signals[name], equal_nan=True), name
