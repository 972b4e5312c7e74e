"""The Signal K WebSocket stream of ``seapilot live`` (``--signalk-ws``), read by a real
WebSocket client library (``websockets``) and by raw sockets that break the protocol.

The clients open their connection before the run (the test turns the wire's selector
until the handshake is done), so that what they are sent is decided by simulated steps
alone: every delta is compared, exactly, with the run's record of the same step; no
assertion is on the wall clock.
"""

from __future__ import annotations

import base64
import datetime as dt
import json
import math
import select
import socket
import struct
import threading
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seapilot.cli import main
from seapilot.io.scenario import load_scenario
from seapilot.live import signalk, stream, websocket
from seapilot.live.command import REJECTIONS
from seapilot.live.record import read_record
from seapilot.live.session import live_run, replay
from seapilot.live.transport import Wire

TWO_PI = 2 * math.pi


def short(duration_s: float = 3.0):
    return load_scenario("liu2019").with_overrides(simulation={"duration_s": duration_s})


def pump(wire: Wire, until, events: list, timeout_s: float = 10.0) -> None:
    """Turn the wire's selector (as the loop does between steps) until ``until()``; what
    arrives meanwhile is handed to the run's first step."""
    end = time.monotonic() + timeout_s
    while not until():
        assert time.monotonic() < end, "the stream did not answer"
        wire.poll(time.perf_counter() + 0.005, events)
    wire.events.extend(events)
    events.clear()


class Client(threading.Thread):
    """A ``websockets`` client in its own thread: opens ``query``, sends ``first`` (before
    the run starts), then keeps every message until the server closes the stream;
    ``react(client, message)`` may send more as messages arrive."""

    def __init__(self, port: int, query: str = "", first=(), react=None):
        super().__init__(daemon=True)
        self.library = pytest.importorskip("websockets.sync.client",
                                           reason="the test extra's websockets client library")
        self.url = f"ws://127.0.0.1:{port}/signalk/v1/stream{query}"
        self.first, self.react = list(first), react
        self.ready = threading.Event()
        self.received: list[dict] = []
        self.closed_by: int | None = None
        self.ws = None

    def run(self):
        with self.library.connect(self.url, open_timeout=10, max_size=2**20) as ws:
            self.ws = ws
            for message in self.first:
                ws.send(json.dumps(message))
            self.ready.set()
            try:
                for text in ws:
                    self.received.append(json.loads(text))
                    if self.react is not None:
                        self.react(self, self.received[-1])
            except Exception:  # noqa: BLE001 - the close is read below
                pass
        self.closed_by = ws.close_code
        self.ready.set()


def open_clients(wire: Wire, *clients: Client) -> None:
    for c in clients:
        c.start()
    pump(wire, lambda: all(c.ready.is_set() for c in clients), [])


def finish(*clients: Client) -> None:
    for c in clients:
        c.join(10)
        assert not c.is_alive()


def deltas(client: Client) -> list[dict]:
    """The client's deltas (after the hello and any PUT answers), each as its values."""
    return [{v["path"]: v["value"] for v in m["updates"][0]["values"]}
            | {"_stamp": m["updates"][0]["timestamp"], "_context": m["context"]}
            for m in client.received if "updates" in m]


def step_of(delta: dict, first: dict, dt_s: float) -> int:
    """The step of a delta, from its time stamp (the start's wall clock plus k dt)."""
    def stamp(d):
        return dt.datetime.fromisoformat(d["_stamp"].replace("Z", "+00:00"))
    k = (stamp(delta) - stamp(first)).total_seconds() / dt_s
    assert abs(k - round(k)) < 1e-3
    return round(k)


def test_hello_then_every_delta_carries_the_recorded_heading_and_rudder(tmp_path):
    wire = Wire(signalk_ws_port=0)
    client = Client(wire.ports["signalk_ws"])  # no query: subscribe=self
    try:
        open_clients(wire, client)
        run = live_run(short(3.0), "smc", speedup=math.inf, wire=wire)
    finally:
        wire.close()
    finish(client)
    hello = client.received[0]
    assert set(hello) == {"name", "version", "self", "roles", "timestamp"}
    assert hello["self"] == signalk.SELF_URN and hello["version"] == signalk.SIGNALK_VERSION
    assert hello["roles"] == ["master", "main"] and hello["timestamp"].endswith("Z")
    got = deltas(client)
    sig = {k: v[0] for k, v in run.batch.signals.items()}
    assert len(got) == sig["yaw_rad"].size == 31  # one a step, steps 0 to 30
    for k, d in enumerate(got):
        assert d["_context"] == hello["self"]
        assert step_of(d, got[0], 0.1) == k
        assert d["navigation.headingTrue"] == sig["yaw_rad"][k] % TWO_PI  # bit for bit
        assert d["steering.rudderAngle"] == -sig["rudder_rad"][k]
        assert d["navigation.rateOfTurn"] == sig["yaw_rate_rad_s"][k]
        assert ("navigation.position" in d) == (k % 10 == 0)
    assert math.degrees(max(abs(sig["rudder_rad"]))) > 0.1  # the values do change
    assert client.closed_by == 1001  # the run ended: going away
    assert run.counters["connect"] == 1 and run.pacing["signalk_ws_unsent"] == 0


def test_subscriptions_select_paths_and_pace_them_in_simulated_time():
    wire = Wire(signalk_ws_port=0)
    port = wire.ports["signalk_ws"]
    message = {"context": "vessels.self", "subscribe": [
        {"path": "navigation.headingTrue", "period": 500},  # every 5 steps
        {"path": "steering.rudder*", "policy": "instant", "minPeriod": "200"},  # every 2
        {"path": "environment.depth.belowKeel"}]}  # not published: nothing, no error
    picky = Client(port, "?subscribe=none", first=[message])
    silent = Client(port, "?subscribe=none")
    everything = Client(port, "?subscribe=all")
    try:
        open_clients(wire, picky, silent, everything)
        run = live_run(short(3.0), "smc", speedup=math.inf, wire=wire)
    finally:
        wire.close()
    finish(picky, silent, everything)
    sig = {k: v[0] for k, v in run.batch.signals.items()}
    assert deltas(silent) == [] and len(silent.received) == 1  # the hello only
    assert len(deltas(everything)) == 31
    got = deltas(picky)
    first = deltas(everything)[0]
    steps = {}
    for d in got:
        k = step_of(d, first, 0.1)
        paths = set(d) - {"_stamp", "_context"}
        steps[k] = paths
        if "navigation.headingTrue" in paths:
            assert d["navigation.headingTrue"] == sig["yaw_rad"][k] % TWO_PI
        if "steering.rudderAngle" in paths:
            assert d["steering.rudderAngle"] == -sig["rudder_rad"][k]
    expected = {k: {p for p, every in (("navigation.headingTrue", 5),
                                       ("steering.rudderAngle", 2)) if k % every == 0}
                for k in range(31)}
    assert steps == {k: p for k, p in expected.items() if p}
    assert run.counters["subscriptions"] == 1 and run.counters["connect"] == 3


def test_unsubscribe_and_subscribe_again_take_effect_at_the_recorded_step(tmp_path):
    wire = Wire(signalk_ws_port=0)
    sent = []

    def react(client, message):
        if "updates" not in message:
            return
        n = len(deltas(client))
        if n == 5 and not sent:
            client.ws.send(json.dumps({"context": "*", "unsubscribe": [{"path": "*"}]}))
            sent.append("unsubscribe")
            client.ws.send(json.dumps({"context": "vessels.*", "subscribe": [
                {"path": "navigation.position", "policy": "fixed"}]}))
            sent.append("subscribe")

    client = Client(wire.ports["signalk_ws"], react=react)
    try:
        open_clients(wire, client)
        # paced, so that the client's messages arrive while the run goes on
        run = live_run(short(20.0), "smc", speedup=20.0, wire=wire,
                       record=tmp_path / "r.jsonl")
    finally:
        wire.close()
    finish(client)
    assert sent == ["unsubscribe", "subscribe"]
    record = read_record(tmp_path / "r.jsonl")
    at = {json.loads(item[1]).get("context"): k for k, items in record.steps.items()
          for item in items if item[1] is not None}
    k_off, k_on = at["*"], at["vessels.*"]
    got = deltas(client)
    first = got[0]
    steps = [step_of(d, first, 0.1) for d in got]
    full = [k for k, d in zip(steps, got, strict=True) if "navigation.headingTrue" in d]
    assert full == list(range(len(full))) and 5 <= len(full) and full[-1] < k_off
    later = [(k, set(d) - {"_stamp", "_context"}) for k, d in zip(steps, got, strict=True)
             if k >= k_off]
    # fixed, 1 s: the position once a second from the subscription's step on (the
    # position is published every 10 steps)
    assert later and all(paths == {"navigation.position"} for _, paths in later)
    assert [k for k, _ in later] == [k for k in range(k_on, 201) if k % 10 == 0]
    assert run.counters["subscriptions"] == 2
    again = replay(tmp_path / "r.jsonl")
    assert again.counters == run.counters


# -- hostile clients ---------------------------------------------------------------------------
KEY = base64.b64encode(b"0123456789abcdef").decode()


def request(path="/signalk/v1/stream", headers=None, method="GET") -> bytes:
    fields = {"Host": "127.0.0.1", "Upgrade": "websocket", "Connection": "Upgrade",
              "Sec-WebSocket-Key": KEY, "Sec-WebSocket-Version": "13", **(headers or {})}
    lines = [f"{method} {path} HTTP/1.1"] + [f"{k}: {v}" for k, v in fields.items()
                                              if v is not None]
    return ("\r\n".join(lines) + "\r\n\r\n").encode()


def read_all(c: socket.socket, timeout_s: float = 5.0) -> bytes:
    data = b""
    c.settimeout(timeout_s)
    try:
        while chunk := c.recv(65536):
            data += chunk
    except (TimeoutError, ConnectionResetError):
        pass
    return data


def server_frames(data: bytes) -> list[tuple[int, bytes]]:
    """``(opcode, payload)`` of the (unmasked) frames after the server's 101 answer."""
    data = data.split(b"\r\n\r\n", 1)[1]
    out, i = [], 0
    while i + 2 <= len(data):
        opcode, n, i = data[i] & 0x0F, data[i + 1] & 0x7F, i + 2
        if n == 126:
            (n,), i = struct.unpack_from("!H", data, i), i + 2
        elif n == 127:
            (n,), i = struct.unpack_from("!Q", data, i), i + 8
        out.append((opcode, data[i:i + n]))
        i += n
    return out


def close_code(data: bytes) -> int | None:
    """The code of the server's close frame, the last of what a raw client received."""
    frames = server_frames(data)
    if frames and frames[-1][0] == websocket.CLOSE:
        return struct.unpack("!H", frames[-1][1][:2])[0]
    return None


def raw(port: int, data: bytes) -> socket.socket:
    c = socket.create_connection(("127.0.0.1", port))
    c.sendall(data)
    return c


def test_hostile_handshakes_frames_and_messages_close_or_count_and_the_run_goes_on(tmp_path,
                                                                                   capfd):
    wire = Wire(signalk_ws_port=0)
    port = wire.ports["signalk_ws"]
    events: list = []
    # Handshakes: each is answered as soon as the selector reads it.
    answers = {}
    for name, data in {
            "garbage": b"hello\r\n\r\n",
            "long": b"GET /signalk/v1/stream HTTP/1.1\r\nX: " + b"a" * 9000 + b"\r\n\r\n",
            "root": request("/", {"Upgrade": None, "Connection": None}),
            "discovery": request("/signalk", {"Upgrade": None, "Connection": None,
                                              "Host": "boat:3000"}),
            "no_upgrade": request(headers={"Upgrade": None}),
            "version": request(headers={"Sec-WebSocket-Version": "8"}),
            "key": request(headers={"Sec-WebSocket-Key": "short"}),
            "subscribe": request("/signalk/v1/stream?subscribe=everything"),
            "playback": request("/signalk/v1/stream?startTime=2026-01-01T00:00:00Z"),
            "origin": request(headers={"Origin": "http://evil.example"}),
            "post": request(method="POST")}.items():
        c = raw(port, data)
        pump(wire, lambda c=c: select.select([c], [], [], 0)[0], events)
        answers[name] = read_all(c)
        c.close()
    status = {k: int(v.split(b" ", 2)[1]) for k, v in answers.items()}
    assert status == {"garbage": 400, "long": 431, "root": 404, "discovery": 200,
                      "no_upgrade": 426, "version": 426, "key": 400, "subscribe": 400,
                      "playback": 501, "origin": 403, "post": 400}
    found = json.loads(answers["discovery"].split(b"\r\n\r\n", 1)[1])
    assert found["endpoints"]["v1"]["signalk-ws"] == "ws://boat:3000/signalk/v1/stream"
    # Open streams that then misbehave (sent before the run: read at its first steps).
    hostile = {
        "unmasked": b"\x81\x02hi",
        "huge": b"\x81\xff" + struct.pack("!Q", 1 << 30) + b"\0\0\0\0",
        "fragments": websocket.mask_frame(websocket.TEXT, b"{" * 5000, fin=False)
        + websocket.mask_frame(websocket.CONTINUATION, b"{" * 5000),
        "binary": websocket.mask_frame(websocket.BINARY, b"\x00\x01"),
        "utf8": websocket.mask_frame(websocket.TEXT, b"\xff\xfe"),
        "reserved": b"\xc1\x80\0\0\0\0",
        "lone_continuation": websocket.mask_frame(websocket.CONTINUATION, b"x"),
    }
    texts = ["not json", "[1, 2]", '{"subscribe": "x"}',
             '{"context": "vessels.self", "subscribe": [{"path": "a b"}]}',
             '{"subscribe": [{"path": "*", "format": "full"}]}',
             '{"subscribe": [{"path": "*", "period": -1}]}',
             '{"subscribe": [{"path": "*", "period": 1e999}]}',
             '{"subscribe": [{"path": "*", "policy": "sometimes"}]}',
             '{"subscribe": [{"path": "*"}], "unsubscribe": [{"path": "*"}]}',
             json.dumps({"subscribe": [{"path": "x"}] * 65}),
             '{"subscribe": [{"path": "environment.depth.belowKeel"}]}',  # accepted
             '{"requestId": "1", "put": {"path": "steering.rudderAngle", "value": NaN}}',
             '{"requestId": "2", "put": {"path": "navigation.headingTrue", "value": 1}}',
             '{"requestId": "3", "put": {"path": "steering.rudderAngle", "value": 0.05}}']
    chatty = websocket.mask_frame(websocket.PING, b"are you there") + b"".join(
        websocket.mask_frame(websocket.TEXT, t.encode()) for t in texts)
    sockets = {}
    for name in [*hostile, "chatty"]:
        c = raw(port, request())
        pump(wire, lambda c=c: select.select([c], [], [], 0)[0], events)
        c.sendall(hostile.get(name, chatty))
        sockets[name] = c
    try:
        run = live_run(short(2.0), "external", speedup=math.inf, wire=wire,
                       record=tmp_path / "r.jsonl")
    finally:
        wire.close()
    got = {name: read_all(c) for name, c in sockets.items()}
    for c in sockets.values():
        c.close()
    codes = {name: close_code(data) for name, data in got.items()}
    assert codes == {"unmasked": 1002, "huge": 1009, "fragments": 1009, "binary": 1003,
                     "utf8": 1007, "reserved": 1002, "lone_continuation": 1002,
                     "chatty": 1001}, codes
    c = run.counters
    assert c["protocol_error"] == 7 + 5 and c["overlong"] == 1 + 2, c  # 431 is overlong
    assert c["refused"] == 1 and c["connect"] == len(sockets), c
    assert c["subscriptions"] == 1 and c["rudder_orders"] == 1, c
    assert c["unsupported"] == 1 and c["out_of_range"] == 3, c  # -1, 1e999, 65 entries
    assert c["unknown_path"] == 1, c
    assert c["messages"] == len(texts) == sum(c.get(k, 0) for k in REJECTIONS) + 2, c
    frames = server_frames(got["chatty"])
    assert (websocket.PONG, b"are you there") in frames
    answers = [json.loads(p) for op, p in frames if op == websocket.TEXT and b"requestId" in p]
    assert [(a["requestId"], a["statusCode"]) for a in answers] == [("1", 400), ("2", 404),
                                                                    ("3", 200)]
    assert run.batch.signals["yaw_rad"].shape == (1, 21)  # every step ran
    assert "Traceback" not in capfd.readouterr().err
    again = replay(tmp_path / "r.jsonl")
    assert again.counters == run.counters


def test_clients_beyond_the_limit_are_refused():
    wire = Wire(signalk_ws_port=0)
    port = wire.ports["signalk_ws"]
    events: list = []
    try:
        held = [socket.create_connection(("127.0.0.1", port))
                for _ in range(stream.MAX_CLIENTS + 1)]
        pump(wire, lambda: select.select([held[-1]], [], [], 0)[0], events)
        answer = read_all(held[-1])
        assert answer.startswith(b"HTTP/1.1 503 ")
        assert [e[2] for e in wire.events] == ["refused"]
        assert len(wire.stream.clients) == stream.MAX_CLIENTS
    finally:
        wire.close()
        for c in held:
            c.close()


def test_a_client_that_never_reads_loses_deltas_and_stalls_no_one():
    wire = Wire(signalk_ws_port=0)
    port = wire.ports["signalk_ws"]
    events: list = []
    slow = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    slow.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    slow.connect(("127.0.0.1", port))
    slow.sendall(request())
    pump(wire, lambda: select.select([slow], [], [], 0)[0], events)  # then never read
    for client in wire.stream.clients.values():  # small kernel buffers on its side too
        client.sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 4096)
    reader = Client(port)
    try:
        open_clients(wire, reader)
        run = live_run(short(200.0), "smc", speedup=math.inf, wire=wire)  # 2001 deltas
    finally:
        wire.close()
        slow.close()
    finish(reader)
    sig = run.batch.signals
    assert sig["yaw_rad"].shape == (1, 2001)
    # the slow client's outbox (256 KiB) filled: what did not fit was dropped, counted
    assert run.pacing["signalk_ws_unsent"] > 0, run.pacing
    got = deltas(reader)
    assert len(got) == 2001  # the reader was sent every one
    assert got[-1]["navigation.headingTrue"] == sig["yaw_rad"][0, -1] % TWO_PI


def test_a_handshake_that_never_comes_is_closed(monkeypatch):
    wire = Wire(signalk_ws_port=0)
    events: list = []
    c = socket.create_connection(("127.0.0.1", wire.ports["signalk_ws"]))
    try:
        pump(wire, lambda: len(wire.stream.clients) == 1, events)
        monkeypatch.setattr(stream, "HANDSHAKE_S", -1.0)  # the 5 s have passed
        pump(wire, lambda: not wire.stream.clients, events)
    finally:
        wire.close()
        c.close()
    assert [e[2] for e in wire.events] == ["protocol_error"]


@settings(max_examples=200, deadline=None)
@given(payloads=st.lists(st.binary(max_size=300), max_size=5), cut=st.integers(0, 2000),
       noise=st.binary(max_size=64))
def test_frames_are_read_whole_and_anything_else_is_a_protocol_error(payloads, cut, noise):
    data = b"".join(websocket.mask_frame(websocket.TEXT, p) for p in payloads)
    frames, rest = websocket.read_frames(data, 1024)
    assert [f[2] for f in frames] == payloads and rest == b""
    head, _ = websocket.read_frames(data[:cut], 1024)  # a stream cut short: a prefix
    assert [f[2] for f in head] == payloads[:len(head)]
    try:
        websocket.read_frames(noise, 1024)
    except websocket.ProtocolError as exc:
        assert exc.code in (1002, 1009)


def test_the_command_line_serves_the_stream(tmp_path, capsys):
    code = main(["live", "liu2019", "--signalk-ws", "0", "--duration", "1", "--speedup",
                 "100", "--out", str(tmp_path / "o"), "--no-figures", "--no-report"])
    out = capsys.readouterr().out
    assert code == 0 and "signalk_ws 127.0.0.1:" in out, out
    code = main(["live", "liu2019", "--signalk-ws", "x", "--out", str(tmp_path / "p")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("seapilot: error: --signalk-ws: must be a port"), err



JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8)
                    | st.sampled_from(["*", "navigation.*", "vessels.self", "instant", "fixed",
                                       "delta", "500"]),
                    lambda inner: st.lists(inner, max_size=3)
                    | st.dictionaries(st.sampled_from(["path", "period", "minPeriod", "policy",
                                                       "format", "x"]), inner, max_size=4),
                    max_leaves=10)


@settings(max_examples=300, deadline=None)
@given(context=JSON, entries=JSON, action=st.sampled_from(["subscribe", "unsubscribe"]))
def test_any_subscription_message_is_a_subscription_or_a_classified_rejection(context, entries,
                                                                              action):
    from seapilot.live.session import LiveLink

    text = json.dumps({"context": context, action: entries})
    try:
        parsed = signalk.subscription_from_message(text)
    except signalk.SignalKRejected as exc:
        assert exc.kind in REJECTIONS
    else:
        assert parsed is not None and parsed[0] == action
        assert all(isinstance(e, signalk.Subscription) for e in parsed[1])
        client = stream._Client(None, "x", 0.0)  # the stream's side takes it too
        (client.subscribe if action == "subscribe" else client.unsubscribe)(parsed[1])
        client.select(0.0, {p: 0.0 for p in signalk.PUBLISHED_PATHS})
    link = LiveLink(0.1, 10, "own", 0.5, speedup=math.inf)  # the loop counts it once
    link._apply(0, ("signalk-ws:x:1", text), 0.0)
    c = link.counters
    assert c["messages"] == 1 == c.get("subscriptions", 0) + sum(c[k] for k in REJECTIONS)


@settings(max_examples=500, deadline=None)
@given(pattern=st.text("ab.*", max_size=12), text=st.text("ab.", max_size=12))
def test_path_patterns_match_as_shell_globs_do(pattern, text):
    import fnmatch

    assert signalk.glob_match(pattern, text) == fnmatch.fnmatchcase(text, pattern)


def test_a_pattern_of_many_stars_costs_no_backtracking():
    pattern = "a*" * 99 + "b"  # 199 characters, what a regular expression would choke on
    assert not signalk.glob_match(pattern, "a" * 100)
    entry = signalk.Subscription("vessels.self", pattern)
    assert not any(entry.matches(p) for p in signalk.PUBLISHED_PATHS)


@pytest.mark.parametrize("origin, status", [
    ("http://localhost:8080", 101), ("http://127.0.0.1", 101), ("null", 101),
    ("http://boat.local:3000", 101),  # the host the client asked for, another port
    ("http://evil.example", 403), ("https://boat.local.evil.example", 403)])
def test_pages_of_this_host_or_loopback_may_open_the_stream_others_not(origin, status):
    wire = Wire(signalk_ws_port=0)
    events: list = []
    c = raw(wire.ports["signalk_ws"], request(headers={"Origin": origin,
                                                       "Host": "boat.local:8375"}))
    try:
        pump(wire, lambda: select.select([c], [], [], 0)[0], events)
    finally:
        wire.close()
    answer = read_all(c)
    c.close()
    assert int(answer.split(b" ", 2)[1]) == status
    assert [e[2] for e in wire.events] == ["connect" if status == 101 else "refused"]
