"""The memory allocator of a `pichs` process: mimalloc (pip package cmeel-mimalloc) instead of glibc's.

A rollout allocates and frees many small blocks at every plant step (Drake builds a new SAP model
each step, numpy makes temporaries): with glibc's allocator malloc and free are about a fifth of a
rollout's CPU, and mimalloc makes a rollout about 14 % cheaper, with the same results
(docs/benchmarks.md, "Fast, faithful rollouts"). An allocator can only be chosen before the
process starts, so the `pichs` command (`entry`) re-executes itself once with the library in
LD_PRELOAD; the processes it starts (rollout workers, the hardware loop's planner) inherit it.
It does not when the library is missing, when it is already preloaded, off Linux, or with
PICHS_ALLOCATOR=system. Library use (notebooks, tests, `python -m`) keeps the interpreter's
allocator; the same preload works there:

    LD_PRELOAD=$(python -m pichs_drake.apps.allocator) jupyter lab
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

ENV = "PICHS_ALLOCATOR"  # "system": keep glibc's allocator
_DONE = "PICHS_ALLOCATOR_EXEC"  # set in the re-executed process: never twice


def library_path() -> str | None:
    """The mimalloc shared library installed with the package (cmeel-mimalloc), or None."""
    for base in map(Path, sys.path):
        lib = base / "cmeel.prefix" / "lib"
        if lib.is_dir():
            found = sorted(p for p in lib.glob("libmimalloc.so*") if p.is_file())
            if found:
                return str(found[0])
    return None


def preload_env(environ: dict | None = None) -> dict | None:
    """The environment to re-execute `pichs` in with mimalloc preloaded, or None when it should
    not (no library, not Linux, already preloaded or re-executed, PICHS_ALLOCATOR=system)."""
    env = dict(os.environ if environ is None else environ)
    if not sys.platform.startswith("linux") or env.get(ENV, "").lower() == "system" or env.get(_DONE):
        return None
    lib = library_path()
    if lib is None or "mimalloc" in env.get("LD_PRELOAD", ""):
        return None
    env["LD_PRELOAD"] = ":".join(x for x in (lib, env.get("LD_PRELOAD", "")) if x)
    env[_DONE] = "1"
    return env


def loaded() -> bool:
    """Whether mimalloc is mapped into this process."""
    try:
        return "libmimalloc" in Path("/proc/self/maps").read_text()
    except OSError:
        return False


def entry() -> None:
    """The `pichs` console script: once with mimalloc preloaded (see the module), then the CLI."""
    env = preload_env()
    if env is not None and sys.argv and Path(sys.argv[0]).is_file():
        try:
            os.execve(sys.executable, [sys.executable, sys.argv[0], *sys.argv[1:]], env)
        except OSError:
            pass  # run on with the allocator this process has
    from pichs_drake.apps.cli import main

    sys.exit(main())


if __name__ == "__main__":
    print(library_path() or "")
