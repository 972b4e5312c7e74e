"""Exceptions raised by seapilot.

Every problem a user can fix (a bad scenario value, an unknown key, an unwritable output
folder) is raised as :class:`ConfigError`, whose message is one line naming the field and
what is allowed.  The command-line interface turns it into that line on stderr and exit
status 2; library users can catch it like any ``ValueError``.
"""

from __future__ import annotations

__all__ = ["one_line", "SeapilotError", "ConfigError", "SimulationError"]


def one_line(text: str) -> str:
    """``text`` with control characters escaped, so that an error stays one printable line.

    A field name or value read from a file can hold anything (``"\\r"`` is a valid TOML
    key); printed raw it would split or overwrite the error line.

    Parameters
    ----------
    text : str
        Any text.

    Returns
    -------
    str

    Examples
    --------
    >>> one_line("sea.\\r: unknown key")
    'sea.\\\\r: unknown key'
    """
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


class SeapilotError(Exception):
    """Base class of all seapilot errors."""


class ConfigError(SeapilotError, ValueError):
    """Invalid user input: a scenario field, a command-line option or an output path.

    Parameters
    ----------
    field : str
        Dotted name of the offending field (``"sea.hs_m"``) or option (``"--seeds"``).
    message : str
        What is allowed, phrased to follow the field name (``"must be > 0, got -1"``).
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(one_line(f"{field}: {message}"))


class SimulationError(SeapilotError, RuntimeError):
    """A simulation left the physically meaningful region (non-finite or runaway state)."""


def caused_by_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` is, or was raised because of, a ``KeyboardInterrupt``.

    A Ctrl-C that lands while numba-compiled code is calling back into Python (numba
    unpickles constants and exceptions lazily through ``_numba_unpickle``) surfaces as a
    ``SystemError`` chained to the ``KeyboardInterrupt``; it is still the user's interrupt.

    Examples
    --------
    >>> try:
    ...     try:
    ...         raise KeyboardInterrupt
    ...     except KeyboardInterrupt as inner:
    ...         raise SystemError("returned a result with an exception set") from inner
    ... except SystemError as exc:
    ...     caused_by_interrupt(exc)
    True
    >>> caused_by_interrupt(SystemError("unrelated"))
    False
    """
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return True
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return False
