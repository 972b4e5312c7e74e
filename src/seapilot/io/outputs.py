"""Writing results atomically: either every file of a run appears, or none does.

:func:`staged_output` checks the output folder can be written *before* any work starts,
collects every file in a hidden staging folder beside it, and moves them into place only
when the run succeeds.  An error or Ctrl-C removes the staging folder and leaves the
output folder as it was.  A process killed outright (SIGKILL, power loss) cannot clean
up; its staging folder carries the host and process id in its name, and the next run into
the same output folder removes the staging folders of processes that no longer exist
(:func:`remove_stale_staging`).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import ConfigError

__all__ = ["staged_output", "write_text_atomic"]


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9_.]", "_", socket.gethostname()) or "host"


def _staging_prefix(out: Path) -> str:
    return f".{out.name}.staging-"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's live process
    return True


def remove_stale_staging(out_dir: str | Path) -> list[Path]:
    """Remove the staging folders that killed runs into ``out_dir`` left beside it.

    A staging folder is ``.<name>.staging-<pid>@<host>-<random>``; it is stale when its
    process no longer runs on this host.  Folders of other hosts (a shared file system) or
    of live processes are kept; an old-style name without a process id is stale.

    Parameters
    ----------
    out_dir : str or Path
        The output folder.

    Returns
    -------
    list of Path
        The folders removed.

    Examples
    --------
    >>> import tempfile
    >>> parent = Path(tempfile.mkdtemp())
    >>> (parent / ".out.staging-999999999@nohost-x").mkdir()
    >>> (parent / f".out.staging-{os.getpid()}@{_host()}-y").mkdir()
    >>> [p.name for p in remove_stale_staging(parent / "out")]
    []
    >>> (parent / f".out.staging-999999999@{_host()}-z").mkdir()
    >>> [p.name.split("@")[0] for p in remove_stale_staging(parent / "out")]
    ['.out.staging-999999999']
    """
    out = Path(out_dir)
    parent = out.absolute().parent
    prefix = _staging_prefix(out)
    removed = []
    try:
        candidates = [p for p in parent.iterdir() if p.name.startswith(prefix) and p.is_dir()]
    except OSError:
        return removed
    host = _host()
    for path in candidates:
        match = re.fullmatch(r"(\d+)@(.+)-[^-]+", path.name[len(prefix):])
        if match is not None and (match.group(2) != host or _alive(int(match.group(1)))):
            continue
        shutil.rmtree(path, ignore_errors=True)
        if not path.exists():
            removed.append(path)
    return removed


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
        remove_stale_staging(out)
        staging = Path(tempfile.mkdtemp(prefix=f"{_staging_prefix(out)}{os.getpid()}@{_host()}-",
                                        dir=parent))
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
