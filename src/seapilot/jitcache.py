"""Compiled kernels with an on-disk cache that cannot go stale.

numba's own cache (``cache=True``) keys a compiled function on the one source file that
defines it.  The compiled engine (:mod:`seapilot.sim.fastengine`) inlines the kernels of
:mod:`seapilot.models.vessel`, :mod:`seapilot.models.steering` and
:mod:`seapilot.control.controllers`, so after an edit to one of those numba still finds the cache of
``fastengine.py`` fresh and the
next process runs the old equations, silently.

The decorators here compile with numba as usual but store the machine code under a key
that is a hash of the source of every kernel module (:data:`KERNEL_MODULES`), of this
module, and of the Python, numba and NumPy versions.  The cache is content-addressed:

``<root>/kernels-<hash>/``
    ``root`` is ``$SEAPILOT_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/seapilot`` (by
    default ``~/.cache/seapilot``); if that cannot be written, ``__pycache__`` beside the
    package.  ``hash`` is :func:`source_hash`.

Any edit to a kernel module gives another folder, so compiled code is only ever loaded for
the very sources it was compiled from; going back to earlier sources (a branch switch, a
reverted edit) finds their folder again.  Copies of the package with the same kernel
sources share one folder.  ``python -m seapilot.cli.cache`` prints where the cache is and
its size; ``python -m seapilot.cli.cache --clear`` (or :func:`clear_cache`) removes it;
``SEAPILOT_CACHE_DIR=off`` compiles in memory only.

A kernel may only be compiled from a module in :data:`KERNEL_MODULES` (the decorators
refuse others), and may read module-level constants only from those modules, since numba
freezes the values of globals into the machine code.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import warnings
from functools import cache
from pathlib import Path

__all__ = ["KERNEL_MODULES", "ENV_VAR", "source_hash", "cache_root", "cache_dir", "clear_cache",
           "kernel_jit", "inline_jit"]

KERNEL_MODULES = ("angles", "fastmath", "models.vessel", "models.fourdof", "models.steering",
                  "control.controllers", "control.baselines", "control.sensors", "sea.waves",
                  "sim.fastengine", "sim.stepper", "envs.outcome", "jitcache", "sea.wind",
                  "sea.current", "ships.mariner", "ships.container", "ships.tanker",
                  "ships.kvlcc2")
"""Modules of :mod:`seapilot` whose source keys the cache: every module that defines a
compiled function or a kernel that one inlines."""

ENV_VAR = "SEAPILOT_CACHE_DIR"
"""Environment variable naming the cache root (``off`` disables the disk cache)."""

_PACKAGE_DIR = Path(__file__).resolve().parent


@cache
def source_hash() -> str:
    """Hash of the kernel sources and of the toolchain versions (hex, 16 characters).

    Read once per process, when the first kernel is decorated, i.e. as the modules are
    imported: the hash describes the code that was imported.

    Examples
    --------
    >>> len(source_hash())
    16
    """
    import numba
    import numpy

    digest = hashlib.sha256()
    versions = f"python {sys.version_info[:3]} numba {numba.__version__} numpy {numpy.__version__}"
    digest.update(versions.encode())
    for name in KERNEL_MODULES:
        digest.update(f"\0{name}\0".encode())
        digest.update((_PACKAGE_DIR / f"{name.replace('.', '/')}.py").read_bytes())
    return digest.hexdigest()[:16]


def cache_root() -> Path | None:
    """Folder that holds the cache folders of all kernel sources (None: caching is off).

    Examples
    --------
    >>> import os
    >>> os.environ.get("SEAPILOT_CACHE_DIR") == "off" or cache_root().name != ""
    True
    """
    value = os.environ.get(ENV_VAR, "")
    if value.strip().lower() == "off":
        return None
    if value:
        return Path(value).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "seapilot"


def cache_dir() -> Path | None:
    """Folder of the compiled kernels of the sources as imported (None: caching is off).

    Examples
    --------
    >>> d = cache_dir()
    >>> d is None or d.name == "kernels-" + source_hash()
    True
    """
    root = cache_root()
    return None if root is None else root / f"kernels-{source_hash()}"


def _fallback_dir() -> Path:
    return _PACKAGE_DIR / "__pycache__" / f"kernels-{source_hash()}"


def clear_cache() -> list[Path]:
    """Remove every cached kernel (of all sources) from the cache root and ``__pycache__``.

    Returns
    -------
    list of Path
        The folders removed.
    """
    removed = []
    roots = [r for r in (cache_root(), _PACKAGE_DIR / "__pycache__") if r is not None]
    for root in roots:
        for folder in sorted(root.glob("kernels-*")):
            if folder.is_dir():
                shutil.rmtree(folder, ignore_errors=True)
                removed.append(folder)
    return removed


def _caching_classes():
    """numba cache classes keyed on :func:`source_hash` (built on first use)."""
    from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator

    class KernelLocator(_CacheLocator):
        """Cache files in :func:`cache_dir`; fresh exactly when the kernel sources match."""

        def __init__(self, py_func, py_file):
            self._lineno = py_func.__code__.co_firstlineno
            self._path = str(self._folder())

        @staticmethod
        def _folder():
            return cache_dir()

        def get_cache_path(self):
            return self._path

        def get_source_stamp(self):
            return source_hash()

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            if cls._folder() is None:
                return None
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError:  # not writable: the next locator
                return None
            return self

    class InTreeKernelLocator(KernelLocator):
        """The same layout in the package's ``__pycache__`` (the cache root unwritable)."""

        @staticmethod
        def _folder():
            return _fallback_dir()

    class KernelCacheImpl(CompileResultCacheImpl):
        _locator_classes = [KernelLocator, InTreeKernelLocator]

    class KernelCache(FunctionCache):
        _impl_class = KernelCacheImpl

        def _index_key(self, sig, codegen):
            # Also in the key, so that no locator (NUMBA_CACHE_LOCATOR_CLASSES overrides
            # ours) can hand back code compiled from other kernel sources.
            return (*super()._index_key(sig, codegen), source_hash())

    return KernelCache


_KERNEL_CACHE = None


def _check_module(func) -> None:
    module = getattr(func, "__module__", "") or ""
    package, _, name = module.partition(".")
    if package != __package__.partition(".")[0] or name not in KERNEL_MODULES:
        raise ValueError(f"jitcache: {func.__qualname__} is defined in {module!r}; compiled "
                         f"kernels must come from seapilot modules listed in KERNEL_MODULES "
                         f"({', '.join(KERNEL_MODULES)}), whose sources key the cache")


def kernel_jit(**options):
    """``numba.njit(**options)`` with the disk cache keyed on all kernel sources.

    Parameters
    ----------
    **options
        numba options (``error_model``, ``inline``, ``fastmath``, ...); ``cache`` is
        implied (pass ``cache=False`` to compile in memory only).

    Returns
    -------
    callable
        A decorator.

    Examples
    --------
    >>> from seapilot.models import vessel
    >>> f = kernel_jit(error_model="numpy")(vessel.yaw_acceleration)
    >>> float(f(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0))
    2.0
    """
    use_cache = options.pop("cache", True)

    def decorate(func):
        global _KERNEL_CACHE
        import numba
        from numba.core.dispatcher import Dispatcher

        _check_module(func)
        dispatcher = numba.njit(**options)(func)
        if not use_cache or not isinstance(dispatcher, Dispatcher) or cache_root() is None:
            return dispatcher  # NUMBA_DISABLE_JIT gives back the function itself
        if _KERNEL_CACHE is None:
            _KERNEL_CACHE = _caching_classes()
        try:
            # What numba's enable_caching() does, with our cache class.
            dispatcher._cache = _KERNEL_CACHE(func)
        except RuntimeError as exc:  # no writable folder anywhere
            warnings.warn(f"seapilot: compiled kernels are not cached on disk ({exc})",
                          RuntimeWarning, stacklevel=2)
        return dispatcher

    return decorate


def inline_jit(**options):
    """:func:`kernel_jit` with ``inline="always"``: inlined into its callers at numba-IR
    level (a kernel called four times per RK4 step costs more as a call than its body).

    Parameters
    ----------
    **options
        As :func:`kernel_jit`.

    Returns
    -------
    callable
        A decorator.
    """
    return kernel_jit(inline="always", **options)
