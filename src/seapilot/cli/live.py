"""``seapilot live`` and ``seapilot replay``: the ship on the wire, and a record re-run.

``live`` runs one seed of a scenario paced to the wall clock (``--speedup`` times
faster), publishes the ship on NMEA 0183 (UDP datagrams, a TCP server) and Signal K
(delta messages), takes rudder orders or headings to steer from outside, and writes the
results folder of ``seapilot run``; ``--record`` keeps every received message for
``replay``, which re-runs it offline bit for bit (``docs/live.md``).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from ..errors import ConfigError

__all__ = ["add_live_arguments", "add_replay_arguments", "cmd_live", "cmd_replay"]


def _port(text: str) -> int:
    if not text.isdigit() or not 0 <= int(text) < 65536:
        raise ConfigError("port", f"must be an integer in 0..65535, got {text!r}")
    return int(text)


def add_live_arguments(parser, positive_float) -> None:
    """Options of ``seapilot live``."""
    parser.add_argument("scenario", help="scenario TOML file or packaged name")
    parser.add_argument("--duration", type=positive_float("--duration"), default=None,
                        help="simulated time, s (default: the scenario's duration_s)")
    parser.add_argument("--speedup", type=positive_float("--speedup"), default=1.0,
                        help="simulated seconds per wall-clock second, > 0 (default 1: "
                             "real time)")
    parser.add_argument("--controller", default="external",
                        help="external (rudder orders from outside: NMEA ROR or a Signal K "
                             "PUT of steering.rudderAngle) or one of the scenario's "
                             "controllers, steering to headings from outside (NMEA HTC, "
                             "APB, HSC or a PUT of steering.autopilot.target.headingTrue) "
                             "(default external)")
    parser.add_argument("--seed", type=int, default=None,
                        help="wave seed (default: the scenario's first_seed)")
    parser.add_argument("--nmea-udp", action="append", default=[], metavar="HOST:PORT",
                        help="send NMEA 0183 sentences to HOST:PORT over UDP (repeatable; "
                             "default: none)")
    parser.add_argument("--nmea-tcp", default=None, metavar="PORT",
                        help="serve NMEA 0183 on TCP PORT; clients may send sentences too "
                             "(default: no server)")
    parser.add_argument("--listen-udp", default=None, metavar="PORT",
                        help="receive NMEA sentences and Signal K PUT messages on UDP PORT "
                             "(default: none)")
    parser.add_argument("--signalk", default=None, metavar="URL",
                        help="send Signal K delta messages to udp://HOST:PORT or "
                             "tcp://HOST:PORT (a Signal K server's delta input; default: "
                             "none)")
    parser.add_argument("--signalk-tcp", default=None, metavar="PORT",
                        help="serve seapilot's own Signal K stream (hello, then deltas, one "
                             "JSON per line) on TCP PORT; clients may send PUT messages "
                             "(default: no server)")
    parser.add_argument("--signalk-http", default=None, metavar="PORT",
                        help="accept Signal K HTTP PUTs of steering.rudderAngle and "
                             "steering.autopilot.target.headingTrue on PORT (default: no "
                             "server)")
    parser.add_argument("--bind", default="127.0.0.1", metavar="ADDRESS",
                        help="address the listening sockets bind to (default 127.0.0.1, "
                             "loopback only; 0.0.0.0 listens on every interface)")
    parser.add_argument("--order-timeout", type=positive_float("--order-timeout"),
                        default=2.0, help="simulated seconds without a rudder order after "
                                          "which the rudder is held and the alarm raised "
                                          "(default 2)")
    parser.add_argument("--start", default="50.0,-2.0", metavar="LAT,LON",
                        help="start position, deg (default 50.0,-2.0: the English Channel)")
    parser.add_argument("--record", default=None, metavar="FILE",
                        help="record every received message with its step, for replay "
                             "(default: no record)")
    parser.add_argument("--out", default=None,
                        help="output folder (default results/live_NAME)")
    parser.add_argument("--no-figures", action="store_true",
                        help="skip the PNG figures (default: write them)")
    parser.add_argument("--no-report", action="store_true",
                        help="skip report.html (default: write it)")


def add_replay_arguments(parser) -> None:
    """Options of ``seapilot replay``."""
    parser.add_argument("record", metavar="RECORD", help="a file written by live --record")
    parser.add_argument("--out", default=None,
                        help="output folder (default results/replay_NAME)")
    parser.add_argument("--no-figures", action="store_true",
                        help="skip the PNG figures (default: write them)")
    parser.add_argument("--no-report", action="store_true",
                        help="skip report.html (default: write it)")


def _start(text: str) -> tuple[float, float]:
    try:
        lat, lon = (float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError("--start", f"must be LAT,LON in degrees, got {text!r}") from None
    return lat, lon


def _summary(run, out, files) -> str:
    from ..live.session import jitter_summary

    counts = ", ".join(f"{k} {v}" for k, v in sorted(run.counters.items()))
    j = jitter_summary(run.lags_s)
    lines = [f"{run.scenario.name} seed {run.seed}, controller {run.controller}: "
             f"{run.scenario.simulation.duration_s:g} s simulated in {run.wall_s:.1f} s",
             f"received: {counts}"]
    if j["steps"]:
        lines.append(f"pacing |wall - sim/speedup| over {j['steps']} steps: p50 "
                     f"{j['p50_ms']:.2f} ms, p99 {j['p99_ms']:.2f} ms, max {j['max_ms']:.2f} ms")
    if run.record is not None:
        lines.append(f"record: {run.record}")
    lines.append(f"wrote {len(files)} files to {out}")
    return "\n".join(lines)


def cmd_live(args) -> int:
    """Run ``seapilot live``."""
    from ..io.scenario import canonical_controller, load_scenario
    from ..live.session import live_run
    from ..live.transport import Wire, parse_host_port, parse_signalk_url
    from ..studies.runfiles import run_scenario_files

    scenario = load_scenario(args.scenario)
    controller = (args.controller if args.controller == "external"
                  else canonical_controller(args.controller, "--controller"))
    if args.duration is not None:
        scenario = scenario.with_overrides(simulation={"duration_s": args.duration})
    start = _start(args.start)
    targets = [parse_host_port(t, "--nmea-udp") for t in args.nmea_udp]
    signalk = parse_signalk_url(args.signalk) if args.signalk else None
    ports = {name: _port(value) if value is not None else None for name, value in
             (("nmea_tcp_port", args.nmea_tcp), ("listen_udp_port", args.listen_udp),
              ("http_port", args.signalk_http), ("signalk_tcp_port", args.signalk_tcp))}
    out = Path(args.out) if args.out else Path("results") / f"live_{scenario.name}"
    wire = Wire(targets, signalk=signalk, bind=args.bind, **ports)
    try:
        bound = ", ".join(f"{k} {args.bind}:{v}" for k, v in wire.ports.items())
        print(f"seapilot live: {scenario.name}, controller {controller}, speedup "
              f"{args.speedup:g}" + (f"; listening: {bound}" if bound else ""), flush=True)
        run = live_run(scenario, controller, args.seed, speedup=args.speedup, wire=wire,
                       record=args.record, order_timeout_s=args.order_timeout,
                       start_deg=start)
    finally:
        wire.close()
    _, files = run_scenario_files(run.scenario, out, figures=not args.no_figures,
                                  report=not args.no_report, results=run.results)
    print(_summary(run, out, files))
    return 0


def cmd_replay(args) -> int:
    """Run ``seapilot replay``."""
    from ..live.session import replay
    from ..studies.runfiles import run_scenario_files

    start = time.perf_counter()
    run = replay(args.record)
    out = Path(args.out) if args.out else Path("results") / f"replay_{run.scenario.name}"
    _, files = run_scenario_files(run.scenario, out, figures=not args.no_figures,
                                  report=not args.no_report, results=run.results)
    run.wall_s = time.perf_counter() - start if not math.isnan(run.wall_s) else run.wall_s
    print(_summary(run, out, files))
    return 0
