"""The Signal K WebSocket stream of a live run: ``ws://HOST:PORT/signalk/v1/stream``.

A client connects as to a Signal K server: ``GET /signalk`` answers the discovery
document (the stream's URL), ``GET /signalk/v1/stream?subscribe=self|all|none`` opens
the WebSocket (:mod:`seapilot.live.websocket`), which sends the hello message and then
the ship's deltas, filtered and paced by the client's subscriptions
(:class:`~seapilot.live.signalk.Subscription`).  A client may send ``subscribe`` and
``unsubscribe`` messages and PUT messages (answered, when they carry a ``requestId``,
with their state).

The server runs in the simulation's thread, on the :class:`~seapilot.live.transport.Wire`'s
selector, and never waits for a client: what a client sends is read when it arrives and
handed to the loop as messages, bounded in size; what it is sent waits in its own buffer
of :data:`OUTBOX_BYTES`, and a delta that does not fit is dropped for that client and
counted (``signalk_ws_unsent``).  A client that breaks the protocol is closed with the
RFC 6455 code and counted (``protocol_error``, ``overlong``); one beyond
:data:`MAX_CLIENTS`, or whose ``Origin`` is another host's web page, is refused (403,
503; ``refused``); one that has not finished its handshake after :data:`HANDSHAKE_S` s
of wall clock is closed (``protocol_error``).
"""

from __future__ import annotations

import selectors
import socket
import time

from . import signalk, websocket
from .signalk import SignalKRejected, Subscription
from .websocket import ProtocolError

__all__ = ["MAX_CLIENTS", "MAX_MESSAGE_BYTES", "OUTBOX_BYTES", "HANDSHAKE_S", "SOURCE",
           "STREAM_PATH", "StreamServer", "receive"]

MAX_CLIENTS = 16
"""WebSocket clients at once (handshakes included); more are refused with 503."""
MAX_MESSAGE_BYTES = 8192
"""A client's message (all its fragments) longer than this closes it (1009, ``overlong``):
the record keeps messages up to that length."""
OUTBOX_BYTES = 1 << 18
"""What may wait for one client that reads slowly; a delta beyond it is dropped."""
HANDSHAKE_S = 5.0
"""Wall-clock seconds a connection may take to send its opening handshake."""
STREAM_PATH = "/signalk/v1/stream"
SOURCE = "signalk-ws:"
"""How the names of the stream's clients begin (``signalk-ws:HOST:PORT``)."""
_LOOPBACK_NAMES = ("localhost", "127.0.0.1", "[::1]", "::1")


def _host(authority: str) -> str:
    """The host of ``HOST[:PORT]`` (or of a URL's authority), lower case."""
    authority = authority.split("://", 1)[-1].split("/", 1)[0].lower()
    if authority.startswith("["):
        return authority.split("]", 1)[0] + "]"
    return authority.rsplit(":", 1)[0] if authority.count(":") == 1 else authority


class _Client:
    def __init__(self, sock: socket.socket, name: str, now: float):
        self.sock, self.name, self.accepted = sock, name, now
        self.inbox = b""
        self.outbox = bytearray()
        self.open = False  # the handshake done
        self.fragments: list[bytes] | None = None
        self.subscriptions: list[Subscription] = []
        self.intervals: dict[str, float | None] = {}  # path -> least time between sends
        self.last_sent: dict[str, float] = {}

    def subscribe(self, entries: list[Subscription]) -> None:
        for entry in entries:
            if entry in self.subscriptions:
                self.subscriptions.remove(entry)
            self.subscriptions.append(entry)
        del self.subscriptions[:-signalk.MAX_SUBSCRIPTIONS]
        self.intervals.clear()

    def unsubscribe(self, entries: list[Subscription]) -> None:
        paths = {e.path for e in entries}
        self.subscriptions = [] if "*" in paths else [
            s for s in self.subscriptions if s.path not in paths]
        self.intervals.clear()

    def select(self, t_s: float, values: dict) -> dict:
        """What of ``values`` (published at simulated time ``t_s``) this client is sent."""
        out = {}
        for path, value in values.items():
            interval = self.intervals.get(path, -1.0)
            if interval == -1.0:  # first sight of the path since the subscriptions changed
                matching = [s.interval_s for s in self.subscriptions if s.matches(path)]
                interval = self.intervals[path] = min(matching) if matching else None
            if interval is None:
                continue
            last = self.last_sent.get(path)
            # a small tolerance: t_s is k * dt, which need not add up to a period exactly
            if last is None or t_s - last >= interval - 1e-9:
                out[path] = value
                self.last_sent[path] = t_s
        return out


class StreamServer:
    """The stream's listening socket and its clients, driven by the wire's selector.

    Parameters
    ----------
    sock : socket.socket
        The bound, listening, non-blocking server socket.
    url_host : str
        The host the discovery document names when a request has no ``Host`` header.
    drops : dict
        The wire's counters of what was not sent; ``signalk_ws_unsent`` is added.
    """

    def __init__(self, sock: socket.socket, url_host: str, drops: dict):
        self.sock, self.url_host, self.drops = sock, url_host, drops
        self.clients: dict[int, _Client] = {}
        drops.setdefault("signalk_ws_unsent", 0)

    @property
    def port(self) -> int:
        return self.sock.getsockname()[1]

    # -- in ---------------------------------------------------------------------------
    def accept(self, selector, messages: list) -> None:
        try:
            sock, address = self.sock.accept()
        except OSError:
            return
        name = f"{SOURCE}{address[0]}:{address[1]}"
        sock.setblocking(False)
        if len(self.clients) >= MAX_CLIENTS:
            _send_now(sock, websocket.http_response(503, f"more than {MAX_CLIENTS} clients"))
            sock.close()
            messages.append((name, None, "refused"))
            return
        self.clients[sock.fileno()] = _Client(sock, name, time.monotonic())
        selector.register(sock, selectors.EVENT_READ, "ws")

    def read(self, fd: int, selector, messages: list) -> None:
        client = self.clients.get(fd)
        if client is None:
            return
        data = receive(client.sock)
        if data is None:
            return
        if not data:
            self._drop(client, selector, messages, "disconnect" if client.open else None)
            return
        client.inbox += data
        try:
            if not client.open:
                self._handshake(client, selector, messages)
            if client.open:
                self._frames(client, selector, messages)
        except ProtocolError as exc:
            kind = "overlong" if exc.code in (431, 1009) else "protocol_error"
            if client.open:
                client.outbox += websocket.close_frame(exc.code, str(exc))
            else:
                client.outbox += websocket.http_response(exc.code, str(exc))
            self._flush(client)
            self._drop(client, selector, messages, kind)

    def _handshake(self, client: _Client, selector, messages: list) -> None:
        request = websocket.read_request(client.inbox)
        if request is None:
            return
        client.inbox = client.inbox[client.inbox.find(b"\r\n\r\n") + 4:]
        path = request.path.rstrip("/")
        if path == "/signalk" and request.method == "GET" and not request.wants_upgrade:
            host = request.headers.get("host") or f"{self.url_host}:{self.port}"
            client.outbox += websocket.http_response(
                200, signalk.discovery(f"ws://{host[:200]}{STREAM_PATH}"), "application/json")
            self._flush(client)
            self._drop(client, selector, messages, None)
            return
        if path != STREAM_PATH:
            client.outbox += websocket.http_response(404, f"not found; the stream is "
                                                          f"{STREAM_PATH}")
            self._flush(client)
            self._drop(client, selector, messages, None)
            return
        if not request.wants_upgrade:
            raise ProtocolError(426, f"{STREAM_PATH} is a WebSocket (Upgrade: websocket)")
        origin = request.headers.get("origin")
        if origin is not None and origin != "null" and _host(origin) not in (
                _host(request.headers.get("host", "")), *_LOOPBACK_NAMES):
            client.outbox += websocket.http_response(403, "a web page of another host may "
                                                          "not open the stream")
            self._flush(client)
            self._drop(client, selector, messages, "refused")
            return
        if "startTime" in request.query or "playbackRate" in request.query:
            raise ProtocolError(501, "no history playback: the stream is the live ship")
        subscribe = request.query.get("subscribe", ["self"])
        if len(subscribe) != 1 or subscribe[0] not in ("self", "all", "none"):
            raise ProtocolError(400, "subscribe must be self, all or none")
        response = websocket.upgrade_response(request)
        client.open = True
        if subscribe[0] != "none":
            client.subscribe([Subscription("vessels.self", "*")])
        client.outbox += response + websocket.frame(websocket.TEXT, signalk.hello().encode())
        self._flush(client)
        messages.append((client.name, None, "connect"))

    def _frames(self, client: _Client, selector, messages: list) -> None:
        frames, client.inbox = websocket.read_frames(client.inbox, MAX_MESSAGE_BYTES)
        for fin, opcode, payload in frames:
            if opcode == websocket.PING:
                client.outbox += websocket.frame(websocket.PONG, payload)
            elif opcode == websocket.CLOSE:
                code = payload[:2] if len(payload) >= 2 else b"\x03\xe8"  # 1000
                client.outbox += websocket.frame(websocket.CLOSE, code)
                self._flush(client)
                self._drop(client, selector, messages, "disconnect")
                return
            elif opcode == websocket.BINARY:
                raise ProtocolError(1003, "Signal K messages are text frames")
            elif opcode == websocket.TEXT:
                if client.fragments is not None:
                    raise ProtocolError(1002, "a new message inside a fragmented one")
                client.fragments = [payload]
            elif opcode == websocket.CONTINUATION:
                if client.fragments is None:
                    raise ProtocolError(1002, "a continuation frame without a message")
                client.fragments.append(payload)
                if sum(map(len, client.fragments)) > MAX_MESSAGE_BYTES:
                    raise ProtocolError(1009, f"a message longer than {MAX_MESSAGE_BYTES} "
                                              "bytes")
            if fin and opcode in (websocket.TEXT, websocket.CONTINUATION):
                data, client.fragments = b"".join(client.fragments), None
                self._message(client, data, messages)
        if client.outbox:
            self._flush(client)

    def _message(self, client: _Client, data: bytes, messages: list) -> None:
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise ProtocolError(1007, "a text message that is not UTF-8") from None
        messages.append((client.name, text))  # the loop counts and records it
        try:
            subscription = signalk.subscription_from_message(text)
        except SignalKRejected:  # the loop counts it, by the same decoder
            subscription = None
        if subscription is not None:
            action, entries = subscription
            (client.subscribe if action == "subscribe" else client.unsubscribe)(entries)
            return
        answer = signalk.put_answer(text)
        if answer is not None:
            self._queue(client, websocket.frame(websocket.TEXT, answer.encode()))

    def expire(self, selector, messages: list) -> None:
        """Close the connections that have not finished their handshake in time."""
        now = time.monotonic()
        for client in list(self.clients.values()):
            if not client.open and now - client.accepted > HANDSHAKE_S:
                self._drop(client, selector, messages, "protocol_error")

    # -- out --------------------------------------------------------------------------
    def send(self, t_s: float, values: dict, timestamp: str) -> None:
        """Send each open client the delta of what its subscriptions select of ``values``."""
        shared: dict = {}  # one encoding per distinct selection
        for client in list(self.clients.values()):
            if not client.open:
                continue
            selected = client.select(t_s, values)
            if not selected:
                continue
            key = tuple(selected)
            data = shared.get(key)
            if data is None:
                text = signalk.delta(selected, timestamp, context=signalk.SELF_URN)
                data = shared[key] = websocket.frame(websocket.TEXT, text.encode())
            self._queue(client, data)

    def _queue(self, client: _Client, data: bytes) -> None:
        if len(client.outbox) + len(data) > OUTBOX_BYTES:
            self.drops["signalk_ws_unsent"] += 1  # whole frames only: the stream stays valid
        else:
            client.outbox += data
        self._flush(client)

    def _flush(self, client: _Client) -> None:
        if not client.outbox:
            return
        try:
            sent = client.sock.send(client.outbox)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:  # the peer is gone; its read event will say so
            client.outbox.clear()
            return
        del client.outbox[:sent]

    def _drop(self, client: _Client, selector, messages: list, kind: str | None) -> None:
        if kind is not None:
            messages.append((client.name, None, kind))
        if self.clients.pop(client.sock.fileno(), None) is not None:
            selector.unregister(client.sock)
        client.sock.close()

    def close(self) -> None:
        """Say goodbye to every open client (1001, going away) and close every socket."""
        for client in self.clients.values():
            if client.open:
                _send_now(client.sock, bytes(client.outbox)
                          + websocket.close_frame(1001, "the run has ended"))
            client.sock.close()
        self.clients.clear()
        self.sock.close()


def receive(sock: socket.socket) -> bytes | None:
    """What a non-blocking socket has: its bytes, ``b""`` when the peer has gone (or the
    connection failed), None when nothing has come after all."""
    try:
        return sock.recv(65536)
    except (BlockingIOError, InterruptedError):
        return None
    except OSError:
        return b""


def _send_now(sock: socket.socket, data: bytes) -> None:
    try:
        sock.send(data)
    except OSError:
        pass
