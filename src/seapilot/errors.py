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
class ParameterError(SeapilotError, ValueError):
    """A component refused one of its own parameters (named in the component's own unit).

    Components (the steering machine, controllers, the reference model, the sensors and
    the wave filter, the vessel particulars) check their parameters where they live and
    raise this error naming *their* parameter (``SteeringMachine.max_angle_rad``), in
    their unit.  The scenario layer turns it into a :class:`ConfigError` naming the TOML
    key, the file and the allowed range.

    Parameters
    ----------
    owner : str
        The component's class name (``"SteeringMachine"``).
    parameter : str
        The parameter's name in the component (``"max_angle_rad"``).
    message : str
        What is allowed, in the parameter's unit (``"must be > 0 rad, got -0.1"``).
    allowed : str, optional
        The allowed range alone (``"> 0 rad"``), for the scenario layer's message.

    Attributes
    ----------
    key : str or None
        The scenario key the parameter comes from, set by the
        :class:`~seapilot.registry.Recipe` that built the component (None: not built from
        a scenario).
    """

    def __init__(self, owner: str, parameter: str, message: str, allowed: str = "") -> None:
        self.owner = owner
        self.parameter = parameter
        self.message = message
        self.allowed = allowed
        self.key: str | None = None
        super().__init__(one_line(f"{owner}.{parameter}: {message}"))


class SeapilotWarning(UserWarning):
    """A notice about accepted input (an old spelling); the CLI prints it in one line."""


class SpellingWarning(SeapilotWarning):
    """An alternative spelling of a name was accepted and mapped to the one spelling."""
