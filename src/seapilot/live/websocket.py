"""The server side of the WebSocket protocol (RFC 6455), as pure functions on bytes.

seapilot's Signal K stream (:mod:`seapilot.live.transport`) is served by the simulation's
own thread from its selector, like every other socket of a live run; these functions are
what it needs of the protocol: read a client's opening handshake, answer it, cut the
client's frames out of what arrived, and frame what is sent.  Nothing here touches a
socket, so every hostile byte sequence can be tested without one.

What a client may send is bounded: the handshake at :data:`MAX_REQUEST_BYTES`, a message
(all its fragments) at ``limit`` bytes; a frame that breaks the protocol (not masked,
reserved bits set, an unknown opcode, a fragmented or long control frame, a continuation
without a start) raises :class:`ProtocolError` with the close code RFC 6455 gives.
Extensions (``permessage-deflate``) and subprotocols are not negotiated.

Examples
--------
>>> accept_key("dGhlIHNhbXBsZSBub25jZQ==")  # RFC 6455, section 1.3
's3pPLMBiTxaQ9kYGzzhZRbK+xOo='
>>> frames, rest = read_frames(mask_frame(TEXT, b"hi") + b"\\x81", 1024)
>>> frames, rest
([(True, 1, b'hi')], b'\\x81')
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import os
import struct
from dataclasses import dataclass
from urllib.parse import parse_qs, urlsplit

__all__ = ["CONTINUATION", "TEXT", "BINARY", "CLOSE", "PING", "PONG", "MAX_REQUEST_BYTES",
           "ProtocolError", "Request", "accept_key", "read_request", "upgrade_response",
           "http_response", "frame", "close_frame", "read_frames", "mask_frame"]

CONTINUATION, TEXT, BINARY, CLOSE, PING, PONG = 0x0, 0x1, 0x2, 0x8, 0x9, 0xA
MAX_REQUEST_BYTES = 8192
"""A handshake (request line and headers) longer than this is refused (431)."""
_GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
_OPCODES = (CONTINUATION, TEXT, BINARY, CLOSE, PING, PONG)


class ProtocolError(ValueError):
    """What a client sent breaks RFC 6455 (or a limit); ``code`` is the close code to
    send (1002 protocol error, 1003 unsupported data, 1007 invalid UTF-8, 1009 too big)
    or, for a handshake, the HTTP status to answer."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class Request:
    """An HTTP request's line and headers (names lower case): ``path`` without the query,
    ``query`` the parsed query string (``{name: [values]}``)."""

    method: str
    path: str
    query: dict
    headers: dict

    @property
    def wants_upgrade(self) -> bool:
        """Whether it asks to become a WebSocket."""
        return (self.headers.get("upgrade", "").lower() == "websocket"
                and "upgrade" in [t.strip().lower()
                                  for t in self.headers.get("connection", "").split(",")])


def accept_key(key: str) -> str:
    """``Sec-WebSocket-Accept`` for a client's ``Sec-WebSocket-Key``."""
    return base64.b64encode(hashlib.sha1(key.encode("ascii") + _GUID).digest()).decode()


def read_request(data: bytes) -> Request | None:
    """The request at the start of ``data``, or None while its headers are incomplete.

    Raises :class:`ProtocolError` (``code`` an HTTP status) for headers longer than
    :data:`MAX_REQUEST_BYTES` (431) or a request that is not HTTP/1.1 text (400).

    >>> read_request(b"GET /signalk?x=1 HTTP/1.1\\r\\nHost: a\\r\\n\\r\\n").query
    {'x': ['1']}
    """
    end = data.find(b"\r\n\r\n")
    if end < 0:
        if len(data) > MAX_REQUEST_BYTES:
            raise ProtocolError(431, f"request headers longer than {MAX_REQUEST_BYTES} bytes")
        return None
    if end > MAX_REQUEST_BYTES:
        raise ProtocolError(431, f"request headers longer than {MAX_REQUEST_BYTES} bytes")
    try:
        text = data[:end].decode("ascii")
    except UnicodeDecodeError:
        raise ProtocolError(400, "request headers are not ASCII") from None
    line, *fields = text.split("\r\n")
    parts = line.split(" ")
    if len(parts) != 3 or parts[2] != "HTTP/1.1" or not parts[1].startswith("/"):
        raise ProtocolError(400, f"not an HTTP/1.1 request line: {line[:80]!r}")
    headers = {}
    for field in fields:
        name, sep, value = field.partition(":")
        if not sep or not name or name != name.strip():
            raise ProtocolError(400, f"bad header line {field[:80]!r}")
        headers[name.lower()] = value.strip()
    url = urlsplit(parts[1])
    try:
        query = parse_qs(url.query, max_num_fields=20)
    except ValueError:
        raise ProtocolError(400, "more than 20 query fields") from None
    return Request(parts[0], url.path, query, headers)


def upgrade_response(request: Request) -> bytes:
    """The ``101 Switching Protocols`` answer to a valid upgrade request; raises
    :class:`ProtocolError` (400, 426) for one that is not."""
    if request.method != "GET":
        raise ProtocolError(400, f"a WebSocket is opened with GET, not {request.method[:10]}")
    if request.headers.get("sec-websocket-version") != "13":
        raise ProtocolError(426, "Sec-WebSocket-Version must be 13")
    key = request.headers.get("sec-websocket-key", "")
    try:
        if len(base64.b64decode(key, validate=True)) != 16:
            raise ValueError
    except (ValueError, binascii.Error):
        raise ProtocolError(400, "Sec-WebSocket-Key must be 16 bytes in base64") from None
    return ("HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Accept: {accept_key(key)}\r\n\r\n").encode()


_REASONS = {200: "OK", 400: "Bad Request", 403: "Forbidden", 404: "Not Found",
            405: "Method Not Allowed", 426: "Upgrade Required",
            431: "Request Header Fields Too Large", 501: "Not Implemented",
            503: "Service Unavailable"}


def http_response(status: int, body: str, content_type: str = "text/plain") -> bytes:
    """A complete HTTP/1.1 answer that closes the connection."""
    data = body.encode("utf-8")
    extra = "Sec-WebSocket-Version: 13\r\n" if status == 426 else ""
    return (f"HTTP/1.1 {status} {_REASONS.get(status, 'Error')}\r\n"
            f"Content-Type: {content_type}; charset=utf-8\r\nContent-Length: {len(data)}\r\n"
            f"{extra}Connection: close\r\n\r\n").encode() + data


def frame(opcode: int, payload: bytes) -> bytes:
    """One unfragmented, unmasked frame (what a server sends)."""
    n = len(payload)
    if n < 126:
        head = struct.pack("!BB", 0x80 | opcode, n)
    elif n < 65536:
        head = struct.pack("!BBH", 0x80 | opcode, 126, n)
    else:
        head = struct.pack("!BBQ", 0x80 | opcode, 127, n)
    return head + payload


def close_frame(code: int, reason: str = "") -> bytes:
    """A close frame with ``code`` and a reason cut to fit a control frame."""
    return frame(CLOSE, struct.pack("!H", code) + reason.encode("utf-8")[:120])


def mask_frame(opcode: int, payload: bytes, fin: bool = True, key: bytes | None = None) -> bytes:
    """A masked frame, as a client sends it (for tests and examples)."""
    key = os.urandom(4) if key is None else key
    n = len(payload)
    first = (0x80 if fin else 0) | opcode
    if n < 126:
        head = struct.pack("!BB", first, 0x80 | n)
    elif n < 65536:
        head = struct.pack("!BBH", first, 0x80 | 126, n)
    else:
        head = struct.pack("!BBQ", first, 0x80 | 127, n)
    return head + key + _unmask(payload, key)


def _unmask(payload: bytes, key: bytes) -> bytes:
    # XOR by a repeated 4-byte key, on whole integers rather than byte by byte.
    n = len(payload)
    if not n:
        return b""
    pad = key * (n // 4 + 1)
    return (int.from_bytes(payload, "little")
            ^ int.from_bytes(pad[:n], "little")).to_bytes(n, "little")


def read_frames(buffer: bytes, limit: int) -> tuple[list[tuple[bool, int, bytes]], bytes]:
    """Complete client frames ``(fin, opcode, payload)`` at the start of ``buffer`` (the
    payloads unmasked), and the rest (an incomplete frame).

    A frame longer than ``limit`` raises :class:`ProtocolError` 1009 as soon as its
    header says so (nothing of it is buffered); a frame that breaks the protocol raises
    1002.  Messages are not reassembled here (see the transport).

    >>> read_frames(b"\\x81\\x02hi", 1024)
    Traceback (most recent call last):
    ...
    seapilot.live.websocket.ProtocolError: a client's frames must be masked
    """
    frames = []
    i, n = 0, len(buffer)
    while n - i >= 2:
        first, second = buffer[i], buffer[i + 1]
        fin, opcode = bool(first & 0x80), first & 0x0F
        if first & 0x70:
            raise ProtocolError(1002, "reserved bits set (no extension was negotiated)")
        if opcode not in _OPCODES:
            raise ProtocolError(1002, f"unknown opcode {opcode:#x}")
        if not second & 0x80:
            raise ProtocolError(1002, "a client's frames must be masked")
        length, at = second & 0x7F, i + 2
        if opcode >= CLOSE and (length > 125 or not fin):
            raise ProtocolError(1002, "a control frame must be whole and at most 125 bytes")
        if length == 126:
            if n - at < 2:
                break
            (length,), at = struct.unpack_from("!H", buffer, at), at + 2
        elif length == 127:
            if n - at < 8:
                break
            (length,), at = struct.unpack_from("!Q", buffer, at), at + 8
        if length > limit:
            raise ProtocolError(1009, f"a frame of {length} bytes (the limit is {limit})")
        if n - at < 4 + length:
            break
        key = buffer[at:at + 4]
        frames.append((fin, opcode, _unmask(buffer[at + 4:at + 4 + length], key)))
        i = at + 4 + length
    return frames, buffer[i:]
