"""Where a result came from: the commit of the code that produced it and the libraries it ran with.

A benchmark row records the commit (`code_commit`) of the checkout its job ran in (on a Dask
cluster: the worker's), so a resumed sweep whose rows come from two commits says so; table.md also
lists the libraries of the process that wrote it (`library_versions`): the same commit on another
install can make other plans (2026-12-25: 20 of the 40 nominal plans moved with a fresh install).
"""
from __future__ import annotations

import subprocess
import sys
from functools import lru_cache
from importlib import metadata
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parents[1]  # pichs_drake/
LIBRARIES = ("drake", "numpy", "scipy", "shapely", "numba", "networkx")
UNKNOWN = "unknown"  # not a git checkout, or git missing


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(PACKAGE_DIR.parent), *args], capture_output=True, text=True,
                             timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


@lru_cache(maxsize=1)
def code_commit() -> str:
    """The short commit of the checkout the package is imported from, with "+changes" when its code
    (pichs_drake/, controllers/) differs from that commit; UNKNOWN when the package is not the top of
    a checkout (an installed copy, say in a venv that lies inside some other checkout)."""
    top = _git("rev-parse", "--show-toplevel")
    if not top or Path(top).resolve() != PACKAGE_DIR.parent:
        return UNKNOWN
    sha = _git("rev-parse", "--short=7", "HEAD")
    if not sha:
        return UNKNOWN
    changed = _git("status", "--porcelain", "--", "pichs_drake", "controllers")
    return sha + ("+changes" if changed else "")


@lru_cache(maxsize=1)
def library_versions() -> dict[str, str]:
    """{name: version} of Python and the libraries the results depend on ("-" when not installed)."""
    out = {"python": sys.version.split()[0]}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "-"
    return out
