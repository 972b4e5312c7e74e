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
