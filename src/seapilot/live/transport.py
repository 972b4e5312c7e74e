"""Sockets of a live run: NMEA over UDP and TCP, Signal K deltas out, HTTP PUT in.

One thread (the simulation's) owns the UDP and TCP sockets: :meth:`Wire.poll` waits on
them until the step's deadline with :mod:`selectors`, so reading the wire is what the
loop does while it waits for the wall clock.  Only the optional HTTP server runs in its
own thread; it hands each PUT to the loop through a queue.  Every socket binds to
``127.0.0.1`` unless ``bind`` names another address (the command line's ``--bind``).

What arrives is handed to the loop as messages ``(source, text)``: one UDP datagram,
one complete line of a TCP stream (a line ends with ``\\n``), or one HTTP PUT (``PUT
<path> <body>``).  Events that are not messages (a TCP client connecting, leaving, a
line cut off by a disconnect, a line longer than :data:`MAX_LINE_BYTES`) are handed as
``(source, None, kind)`` so that the loop counts and records them.

Examples
--------
>>> parse_host_port("127.0.0.1:10110")
('127.0.0.1', 10110)
"""

from __future__ import annotations

import datetime
import errno
import queue
import selectors
import socket
import threading
import time
import uuid
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from ..errors import ConfigError

__all__ = ["LOOPBACK", "MAX_LINE_BYTES", "MAX_DATAGRAM_BYTES", "SELF_URN", "Wire",
           "parse_host_port", "parse_signalk_url"]

LOOPBACK = "127.0.0.1"
MAX_LINE_BYTES = 1024
"""A TCP line longer than this (without ``\\n``) is discarded and counted ``overlong``."""
MAX_DATAGRAM_BYTES = 65535
_MAX_TCP_CLIENTS = 16
_FINE_S = 0.0015


def parse_host_port(text: str, option: str = "--nmea-udp") -> tuple[str, int]:
    """``HOST:PORT`` -> ``(host, port)``; :class:`ConfigError` naming ``option`` if not."""
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(option, f"must be HOST:PORT with PORT in 1..65535, got {text!r}")
    return host, int(port)


def parse_signalk_url(text: str) -> tuple[str, str, int]:
    """``udp://HOST:PORT`` or ``tcp://HOST:PORT`` -> ``(scheme, host, port)``.

    Examples
    --------
    >>> parse_signalk_url("udp://127.0.0.1:8375")
    ('udp', '127.0.0.1', 8375)
    """
    scheme, sep, rest = text.partition("://")
    if not sep or scheme not in ("udp", "tcp"):
        raise ConfigError("--signalk", f"must be udp://HOST:PORT or tcp://HOST:PORT (a "
                                       f"Signal K server's delta input), got {text!r}")
    host, port = parse_host_port(rest, "--signalk")
    return scheme, host, port


class _Client:
    def __init__(self, sock: socket.socket, name: str, stream: str):
        self.sock, self.name, self.buffer, self.stream = sock, name, b"", stream


class Wire:
    """The sockets of a live run.

    Parameters
    ----------
    nmea_udp : list of (host, port)
        Where NMEA sentences are sent as UDP datagrams (one sentence per datagram).
    nmea_tcp_port : int, optional
        A TCP server: every connected client receives the sentences and may send lines.
    listen_udp_port : int, optional
        A UDP port that receives NMEA sentences and Signal K PUT messages.
    signalk : (scheme, host, port), optional
        Where Signal K delta messages are sent (UDP datagrams or TCP lines).
    http_port : int, optional
        An HTTP server accepting Signal K PUTs (``/signalk/v1/api/vessels/self/...``).
    signalk_tcp_port : int, optional
        seapilot's own Signal K stream over TCP: every client gets a hello message, then
        the delta messages (one JSON object per line), and may send PUT messages.
    bind : str
        Address the servers bind to (default loopback).
    """

    def __init__(self, nmea_udp=(), nmea_tcp_port=None, listen_udp_port=None, signalk=None,
                 http_port=None, bind: str = LOOPBACK, signalk_tcp_port=None):
        self.selector = selectors.DefaultSelector()
        self.events: list = []
        self.clients: dict[int, _Client] = {}
        self.nmea_udp = list(nmea_udp)
        self.out_udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.out_udp.setblocking(False)
        self.bind = bind
        self.tcp_server = self.listen_udp = self.http = self.sk_server = None
        self.http_queue: queue.SimpleQueue = queue.SimpleQueue()
        self.signalk = signalk
        self.signalk_tcp = None
        self.send_errors = 0
        try:
            if listen_udp_port is not None:
                self.listen_udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                self.listen_udp.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
                self.listen_udp.bind((bind, listen_udp_port))
                self.listen_udp.setblocking(False)
                self.selector.register(self.listen_udp, selectors.EVENT_READ, "udp")
            if nmea_tcp_port is not None:
                self.tcp_server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                self.tcp_server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                self.tcp_server.bind((bind, nmea_tcp_port))
                self.tcp_server.listen(_MAX_TCP_CLIENTS)
                self.tcp_server.setblocking(False)
                self.selector.register(self.tcp_server, selectors.EVENT_READ, "accept")
            if signalk_tcp_port is not None:
                self.sk_server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                self.sk_server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                self.sk_server.bind((bind, signalk_tcp_port))
                self.sk_server.listen(_MAX_TCP_CLIENTS)
                self.sk_server.setblocking(False)
                self.selector.register(self.sk_server, selectors.EVENT_READ, "accept-sk")
            if http_port is not None:
                self.http = _http_server(bind, http_port, self.http_queue)
        except OSError as exc:
            self.close()
            raise ConfigError("sockets", f"cannot bind on {bind}: {exc.strerror}") from None

    @property
    def wants_signalk(self) -> bool:
        """Whether anyone takes Signal K deltas (a URL or the TCP stream)."""
        return self.signalk is not None or self.sk_server is not None

    @property
    def ports(self) -> dict[str, int]:
        """The ports actually bound (useful with port 0)."""
        out = {}
        if self.listen_udp is not None:
            out["listen_udp"] = self.listen_udp.getsockname()[1]
        if self.tcp_server is not None:
            out["nmea_tcp"] = self.tcp_server.getsockname()[1]
        if self.http is not None:
            out["http"] = self.http.server_address[1]
        if self.sk_server is not None:
            out["signalk_tcp"] = self.sk_server.getsockname()[1]
        return out

    # -- in ---------------------------------------------------------------------------
    def poll(self, deadline: float, messages: list) -> None:
        """Read what arrives until ``time.perf_counter() >= deadline`` into ``messages``.

        At least one non-blocking pass is made, so a loop that is late still reads.
        """
        while True:
            remaining = deadline - time.perf_counter()
            # epoll's timeout is whole milliseconds (rounded up): wait on the sockets
            # until the last 1.5 ms, then sleep (microsecond resolution) to the instant.
            if 0.0 < remaining <= _FINE_S:
                time.sleep(remaining)
                remaining = 0.0
            for key, _ in self.selector.select(max(remaining - _FINE_S, 0.0)):
                self._read(key, messages)
            while True:
                try:
                    item = self.http_queue.get_nowait()
                except queue.Empty:
                    break
                messages.append(item)
            if time.perf_counter() >= deadline:
                return

    def _read(self, key, messages: list) -> None:
        what = key.data
        if what == "udp":
            for _ in range(256):  # bounded, so that a flood cannot hold the loop
                try:
                    data, (host, port) = self.listen_udp.recvfrom(MAX_DATAGRAM_BYTES)
                except (BlockingIOError, InterruptedError):
                    return
                except OSError:
                    return
                messages.append((f"udp:{host}:{port}", data.decode("latin-1")))
        elif what in ("accept", "accept-sk"):
            server = self.tcp_server if what == "accept" else self.sk_server
            try:
                sock, (host, port) = server.accept()
            except OSError:
                return
            stream = "nmea" if what == "accept" else "signalk"
            name = f"tcp:{host}:{port}" if stream == "nmea" else f"signalk-tcp:{host}:{port}"
            if len(self.clients) >= _MAX_TCP_CLIENTS:
                sock.close()
                messages.append((name, None, "refused"))
                return
            sock.setblocking(False)
            self.clients[sock.fileno()] = client = _Client(sock, name, stream)
            if stream == "signalk":
                self._send_client(client, (_hello() + "\n").encode("utf-8"))
            self.selector.register(sock, selectors.EVENT_READ, "client")
            messages.append((name, None, "connect"))
        else:
            client = self.clients.get(key.fd)
            if client is None:
                return
            try:
                data = client.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                data = b""
            if not data:
                self._drop(client, messages)
                return
            client.buffer += data
            *lines, client.buffer = client.buffer.split(b"\n")
            for line in lines:
                messages.append((client.name, line.decode("latin-1")))
            if len(client.buffer) > MAX_LINE_BYTES:
                client.buffer = b""
                messages.append((client.name, None, "overlong"))

    def _drop(self, client: _Client, messages: list) -> None:
        if client.buffer.strip():
            messages.append((client.name, None, "truncated"))
        messages.append((client.name, None, "disconnect"))
        self.selector.unregister(client.sock)
        self.clients.pop(client.sock.fileno(), None)
        client.sock.close()

    # -- out --------------------------------------------------------------------------
    def send_nmea(self, sentences: list[str]) -> None:
        """Send sentences: one UDP datagram each, and CRLF-terminated to every TCP client."""
        if not sentences:
            return
        for target in self.nmea_udp:
            for s in sentences:
                self._sendto((s + "\r\n").encode("ascii"), target)
        if self.clients:
            blob = "".join(s + "\r\n" for s in sentences).encode("ascii")
            for client in list(self.clients.values()):
                if client.stream == "nmea":
                    self._send_client(client, blob)

    def _send_client(self, client: _Client, data: bytes) -> None:
        try:
            client.sock.send(data)
        except (BlockingIOError, InterruptedError):
            self.send_errors += 1  # a slow client misses messages, not the loop
        except OSError:
            self._drop(client, self.events)

    def send_signalk(self, text: str) -> None:
        """Send one delta message to the Signal K URL and to the Signal K TCP clients."""
        if self.sk_server is not None and self.clients:
            data = (text + "\n").encode("utf-8")
            for client in list(self.clients.values()):
                if client.stream == "signalk":
                    self._send_client(client, data)
        if self.signalk is None:
            return
        scheme, host, port = self.signalk
        data = (text + "\n").encode("utf-8")
        if scheme == "udp":
            self._sendto(data, (host, port))
            return
        if self.signalk_tcp is None:
            try:
                self.signalk_tcp = socket.create_connection((host, port), timeout=0.05)
                self.signalk_tcp.setblocking(False)
            except OSError:
                self.send_errors += 1
                self.signalk_tcp = None
                return
        try:
            self.signalk_tcp.send(data)
        except (BlockingIOError, InterruptedError):
            self.send_errors += 1
        except OSError:
            self.send_errors += 1
            self.signalk_tcp.close()
            self.signalk_tcp = None  # reconnect at the next delta

    def _sendto(self, data: bytes, target) -> None:
        try:
            self.out_udp.sendto(data, target)
        except OSError as exc:
            # ECONNREFUSED from a previous datagram, a full buffer, an unresolvable host:
            # a peer that is not listening must not stop the ship.
            if exc.errno not in (errno.ECONNREFUSED, errno.EAGAIN):
                pass
            self.send_errors += 1

    def close(self) -> None:
        """Close every socket and stop the HTTP server."""
        for client in list(self.clients.values()):
            client.sock.close()
        self.clients.clear()
        for sock in (self.out_udp, self.listen_udp, self.tcp_server, self.signalk_tcp,
                     self.sk_server):
            if sock is not None:
                sock.close()
        if self.http is not None:
            self.http.shutdown()
            self.http.server_close()
            self.http = None
        self.selector.close()


SELF_URN = "vessels.urn:mrn:signalk:uuid:" + str(uuid.uuid5(uuid.NAMESPACE_URL,
                                                          "https://seapilot/self"))
"""The simulated ship's Signal K identity on seapilot's own stream."""


def _hello() -> str:
    import json

    from .. import __version__
    stamp = datetime.datetime.now(datetime.UTC).isoformat().replace("+00:00", "Z")
    return json.dumps({"name": "seapilot", "version": __version__, "self": SELF_URN,
                       "roles": ["master", "main"], "timestamp": stamp})


def _http_server(bind: str, port: int, out: queue.SimpleQueue) -> ThreadingHTTPServer:
    class Handler(BaseHTTPRequestHandler):
        def do_PUT(self):  # noqa: N802 - http.server API
            try:
                length = min(max(int(self.headers.get("Content-Length") or 0), 0),
                             MAX_LINE_BYTES)
            except ValueError:
                length = 0  # the empty body is then counted as malformed by the loop
            body = self.rfile.read(length).decode("latin-1")
            out.put((f"http:{self.client_address[0]}:{self.client_address[1]}",
                     f"PUT {self.path[:200]} {body}"))
            reply = b'{"state":"COMPLETED","statusCode":200}'
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(reply)))
            self.end_headers()
            self.wfile.write(reply)

        def log_message(self, *args):  # the loop counts and logs, not the server
            pass

    server = ThreadingHTTPServer((bind, port), Handler)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, args=(0.05,), name="seapilot-live-http",
                     daemon=True).start()
    return server
