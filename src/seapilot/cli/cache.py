"""``seapilot cache [--clear | --warm [--all]]`` (also ``python -m seapilot.cli.cache``): where
the compiled-kernel cache is, remove it, or fill it ahead of a first run."""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from ..jitcache import ENV_VAR, cache_root, clear_cache

__all__ = ["add_cache_arguments", "cmd_cache", "warm", "combinations", "warm_combinations",
           "compile_notices", "main"]


def _guided(plant: str, law: str) -> tuple[str, dict, None]:
    """The :data:`LOOPS` entry of the guided lane loop of ``plant`` with the guidance
    ``law``: a route of one leg."""
    text = (f"the {'4' if plant == 'fourdof' else '1'}-DOF guided lane loop with "
            f"{law.upper()} (a route: the naval vessel with SMC, ASMC, SMC+NDO)")
    change = {"route": {"waypoints_m": [[0.0, 0.0], [500.0, 0.0]],
                        "acceptance_radius_m": 50.0},
              "guidance": {"law": law}, "vessel": {"plant": plant}}
    return text, change, None


LOOPS = {
    "lanes": ("the 1-DOF lane loop (reproduce, the naval vessel with SMC, ASMC, SMC+NDO)",
              {}, None),
    "lanes4": ("the 4-DOF lane loop (reproduce --plant fourdof, naval_vessel_4dof)",
               {"vessel": {"plant": "fourdof"}}, None),
    "general": ("the general loop (PID, LQR, library ships, sensors, wind and current)",
                {"controllers": {"pid": {}}}, ["pid"]),
    **{f"guided_{law}": _guided("yaw1dof", law) for law in ("los", "ilos", "alos")},
    **{f"guided4_{law}": _guided("fourdof", law) for law in ("los", "ilos", "alos")},
}
"""The compiled loops ``--warm`` compiles: what each serves, and the change of ``liu2019``
(one seed, one second) and the controllers that run on it.  A guided lane loop is
compiled once for each guidance law (its kernel is the loop's argument)."""


def add_cache_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``seapilot cache``."""
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--clear", action="store_true",
                      help="remove every cached kernel (default: print where the cache is)")
    what.add_argument("--warm", action="store_true",
                      help="compile the loop `seapilot reproduce` uses now, once, so that "
                           "even its first run is compiled (12 s of CPU, docs/performance.md; "
                           "default: print where the cache is)")
    parser.add_argument("--all", action="store_true",
                        help="with --warm: also the 4-DOF lane loop, the guided lane loops of "
                             "each guidance law and the general loop of every registered ship "
                             "with every registered controller, one compile each (minutes; "
                             "default: the 1-DOF lane loop only)")


def warm(loops=("lanes",), log=print) -> list[str]:
    """Run each of ``loops`` (keys of :data:`LOOPS`) once, compiling it if not cached."""
    from ..io.scenario import load_scenario
    from ..studies.runner import simulate_scenario

    base = load_scenario("liu2019").with_overrides(simulation={"seeds": 1, "duration_s": 1.0})
    done = []
    for name in loops:
        text, change, controllers = LOOPS[name]
        start = time.perf_counter()
        simulate_scenario(base.with_overrides(**change), controllers, record="none")
        log(f"{name}: {text}: ready ({time.perf_counter() - start:.1f} s)")
        done.append(name)
    return done


def combinations() -> list[tuple[str, str]]:
    """Every registered ship with every registered controller: the general loop is
    compiled once for each pair of their kernels (``--warm --all``).

    Examples
    --------
    >>> ("mariner", "pid") in combinations()
    True
    """
    from .. import registry

    return [(ship, controller) for ship in registry.names("ship")
            for controller in registry.names("controller")]


def warm_combinations(pairs, log=print) -> int:
    """Run each ``(ship, controller)`` of ``pairs`` for one second (one seed), compiling
    its loop if not cached; returns how many ran."""
    from ..errors import ConfigError
    from ..io.scenario import load_scenario
    from ..studies.runner import simulate_scenario

    base = load_scenario("liu2019").with_overrides(simulation={"seeds": 1, "duration_s": 1.0})
    for ship, controller in pairs:
        start = time.perf_counter()
        chosen = {"vessel": {"model": ship}, "controllers": {controller: {}}}
        try:
            scenario = base.with_overrides(**chosen)
        except ConfigError:  # a library ship: not the naval vessel's RAO moments
            scenario = base.with_overrides(**chosen, sea={"moment": "wave_shaped"})
        simulate_scenario(scenario, [controller], record="none")
        log(f"{ship} with {controller}: ready ({time.perf_counter() - start:.1f} s)")
    return len(pairs)


def _folder_size(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def cmd_cache(args) -> int:
    """Handler of ``seapilot cache``; returns the exit status."""
    if args.all and not args.warm:
        from ..errors import ConfigError

        raise ConfigError("--all", "goes with --warm")
    if args.clear:
        removed = clear_cache()
        print(f"removed {len(removed)} cache folder(s)")
        return 0
    if args.warm:
        if cache_root() is None:
            print(f"disk cache off ({ENV_VAR}=off): nothing to keep", file=sys.stderr)
        warm(tuple(LOOPS) if args.all else ("lanes",))
        if args.all:
            warm_combinations(combinations())
        print(f"cached in {cache_root()}")
        return 0
    root = cache_root()
    if root is None:
        print(f"disk cache off ({ENV_VAR}=off)")
        return 0
    print(f"cache root:      {root}")
    folders = sorted(root.glob("kernels-*")) if root.is_dir() else []
    total = sum(_folder_size(f) for f in folders)
    print(f"{len(folders)} folder(s), {total / 1e6:.1f} MB")
    return 0


@contextlib.contextmanager
def compile_notices(write: Callable[[str], None], after_s: float = 0.5) -> Iterator[None]:
    """Report every compile of a kernel (a cache miss) that lasts, while the block runs.

    numba emits its ``numba:compile`` event only when it compiles, not when it loads a
    kernel from the disk cache, so a warm run says nothing.  When an outermost compile is
    still running ``after_s`` seconds after it started, ``write`` gets ``compiling the
    simulation kernels for NAME, once ...`` (from a timer thread: numba lets other threads
    run while it compiles); at its end ``compiled NAME in N s``.  A compile shorter than
    ``after_s`` is not reported.  The command line passes a function that prints to stderr,
    so that the minute of a first run is not silent.

    Parameters
    ----------
    write : callable
        Called with each line (no newline).
    after_s : float
        How long a compile runs before it is reported, s.
    """
    import threading

    from numba.core import event

    class Notices(event.Listener):
        def __init__(self) -> None:
            self.depth = 0
            self.start = 0.0
            self.name = ""
            self.timer: threading.Timer | None = None
            self.said = threading.Event()

        def announce(self) -> None:
            where = cache_root()
            write(f"compiling the simulation kernels for {self.name}, once "
                  f"({'cached in ' + str(where) if where else 'disk cache off'}) ...")
            self.said.set()

        def on_start(self, ev) -> None:
            self.depth += 1
            if self.depth == 1:
                self.start, self.name = time.perf_counter(), _kernel_name(ev)
                self.said.clear()
                self.timer = threading.Timer(after_s, self.announce)
                self.timer.daemon = True
                self.timer.start()

        def on_end(self, ev) -> None:
            self.depth -= 1
            if self.depth == 0 and self.timer is not None:
                self.timer.cancel()
                self.timer.join()
                if self.said.is_set():
                    write(f"compiled {self.name} in {time.perf_counter() - self.start:.1f} s")

    with event.install_listener("numba:compile", Notices()):
        yield


def _kernel_name(ev) -> str:
    func = getattr(ev.data.get("dispatcher"), "py_func", None)
    if func is None:
        return "a kernel"
    return f"{func.__module__.removeprefix('seapilot.')}.{func.__qualname__}"


def main(argv: list[str] | None = None) -> int:
    """``python -m seapilot.cli.cache [--clear | --warm [--all]]`` (as ``seapilot cache``)."""
    from ..errors import ConfigError

    parser = argparse.ArgumentParser(prog="python -m seapilot.cli.cache")
    add_cache_arguments(parser)
    try:
        args = parser.parse_args(sys.argv[1:] if argv is None else argv)
        return cmd_cache(args)
    except SystemExit as exc:  # argparse's usage error (status 2) or --help (0)
        return int(exc.code or 0)
    except ConfigError as exc:
        print(f"seapilot: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
