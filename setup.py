"""The install's build step: the numba kernels of pichs_drake/scene/kernels.py compiled ahead of time
into the extension module pichs_drake.scene.kernels_aot (numba.pycc), so that no command pays their
JIT compile. Everything else about the package is in pyproject.toml.

The module is optional: when it cannot be built (no C compiler, numba without pycc, any error) the
install goes on without it after one warning, and kernels.py JIT-compiles the same functions on
first use. PICHS_NO_AOT=1 at install skips it.
"""
from __future__ import annotations

import importlib.util
import os
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

KERNELS = Path(__file__).resolve().parent / "pichs_drake" / "scene" / "kernels.py"
MODULE = "pichs_drake.scene.kernels_aot"


def compile_kernels(path: str) -> None:
    """Compile every kernel of kernels.py at its SIGNATURES entry into the extension module at `path`."""
    cache = tempfile.mkdtemp(prefix="pichs-numba-cache-")
    os.environ["PICHS_JIT"] = "1"  # the source as numba dispatchers (its helpers must be)
    os.environ["NUMBA_CACHE_DIR"] = cache  # nothing cached into the source tree
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numba.pycc's pending deprecation
            from numba.pycc import CC
        # by file path: the package's __init__ files import what the build environment lacks
        spec = importlib.util.spec_from_file_location("pichs_kernels_source", KERNELS)
        src = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(src)
        cc = CC(MODULE.rsplit(".", 1)[1], source_module=src)
        cc.output_dir, cc.output_file = os.path.split(os.path.abspath(path))
        for name, sig in src.SIGNATURES.items():
            cc.export(name, sig)(getattr(src, name).py_func)
        tag = src.source_tag(KERNELS.read_bytes())
        cc.export("built_from", "i8()")(lambda: tag)
        os.makedirs(cc.output_dir, exist_ok=True)
        cc.compile()
    finally:
        shutil.rmtree(cache, ignore_errors=True)


class BuildExt(build_ext):
    """build_ext that compiles the kernels module with numba.pycc, and never fails the install."""

    def build_extension(self, ext):
        if ext.name != MODULE:
            return super().build_extension(ext)
        if os.environ.get("PICHS_NO_AOT", "0") not in ("", "0"):
            print("pichs-drake: PICHS_NO_AOT is set: kernels left to the JIT", file=sys.stderr)
            return
        path = self.get_ext_fullpath(ext.name)
        try:
            compile_kernels(path)
        except Exception as e:  # noqa: BLE001 - any failure: install without it
            if os.path.exists(path):
                os.remove(path)
            why = (str(e).strip().splitlines() or [""])[0]
            print(f"WARNING: pichs-drake: the kernels were not compiled ahead of time ({type(e).__name__}: {why}); "
                  "they will be JIT-compiled on first use instead", file=sys.stderr)


# sources=[]: BuildExt makes it; optional: a missing module is not an error (e.g. for --inplace copies)
setup(ext_modules=[Extension(MODULE, sources=[], optional=True)], cmdclass={"build_ext": BuildExt})
