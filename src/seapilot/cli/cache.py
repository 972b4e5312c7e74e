"""``python -m seapilot.cli.cache [--clear]``: where the compiled-kernel cache is, or remove it."""

from __future__ import annotations

import sys
from pathlib import Path

from ..jitcache import ENV_VAR, cache_dir, cache_root, clear_cache

__all__ = ["main"]


def _folder_size(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def main(argv: list[str] | None = None) -> int:
    """``python -m seapilot.cli.cache [--clear]``: where the cache is, or remove it."""
    args = sys.argv[1:] if argv is None else argv
    if args not in ([], ["--clear"]):
        print("usage: python -m seapilot.cli.cache [--clear]", file=sys.stderr)
        return 2
    if args == ["--clear"]:
        removed = clear_cache()
        print(f"removed {len(removed)} cache folder(s)")
        return 0
    root = cache_root()
    if root is None:
        print(f"disk cache off ({ENV_VAR}=off)")
        return 0
    print(f"cache root:      {root}")
    print(f"current sources: {cache_dir()}")
    folders = sorted(root.glob("kernels-*")) if root.is_dir() else []
    total = sum(_folder_size(f) for f in folders)
    print(f"{len(folders)} folder(s), {total / 1e6:.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
