"""Writing results atomically: either every file of a run appears, or none does.

:func:`staged_output` checks the output folder can be written *before* any work starts,
collects every file in a hidden staging folder beside it, and moves them into place only
when the run succeeds.  An error or Ctrl-C removes the staging folder and leaves the
output folder as it was.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import ConfigError

__all__ = ["staged_output", "write_text_atomic"]


@contextlib.contextmanager
def staged_output(out_dir: str | Path, option: str = "--out") -> Iterator[Path]:
    """Context manager yielding a staging folder whose files land in ``out_dir`` on success.

    Parameters
    ----------
    out_dir : str or Path
        Final output folder (created if needed).
    option : str
        Name of the option or field reported in errors.

    Raises
    ------
    ConfigError
        If the folder (or a parent) cannot be created or written.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(option, f"{str(out)!r} exists and is not a folder")
    parent = out.absolute().parent
    created: list[Path] = []
    probe = parent
    while not probe.exists():
        created.append(probe)
        probe = probe.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.staging-", dir=parent))
    except OSError as exc:
        for path in created:
            with contextlib.suppress(OSError):
                path.rmdir()
        raise ConfigError(option, f"cannot write to {str(out)!r}: {exc.strerror or exc}") from None
    if out.is_dir() and not os.access(out, os.W_OK | os.X_OK):
        shutil.rmtree(staging, ignore_errors=True)
        raise ConfigError(option, f"cannot write to {str(out)!r}: permission denied")
    try:
        yield staging
        out.mkdir(exist_ok=True)
        for item in sorted(staging.iterdir()):
            target = out / item.name
            if target.is_dir() and item.is_dir():
                shutil.rmtree(target)
            os.replace(item, target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        for path in created:
            with contextlib.suppress(OSError):
                path.rmdir()
        raise
    shutil.rmtree(staging, ignore_errors=True)


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write a text file via a temporary file and ``os.replace``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        # mkstemp creates 0600; results are meant to be read by others, like open()'s.
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
