"""The ``seapilot`` command.  All command-line code lives in this subpackage: ``commands``
(the parser and the subcommands), ``sweep``, ``tune``, ``manoeuvres``, and the module
entry points ``python -m seapilot.cli.cache`` and ``python -m seapilot.cli.scenariodoc``."""

from .commands import build_parser, console, main

__all__ = ["build_parser", "console", "main"]
