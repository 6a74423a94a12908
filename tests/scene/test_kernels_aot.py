"""The kernels compiled at install (pichs_drake.scene.kernels_aot, setup.py) against the JIT kernels
of the same source: bit-equal results on the calls a real workload makes (and on strided copies
of them), no numba import when the compiled module is used, and the PICHS_JIT=1 fallback.

Where the compiled module is absent (not built, or built from another kernels.py) the comparisons
are skipped and the package runs the JIT kernels everywhere."""
from __future__ import annotations

import ast
import copy
import importlib
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pichs_drake.scene import kernels as kn

ROOT = Path(__file__).resolve().parents[2]
SCENES = [ROOT / "models" / "scenarios" / f for f in ("nominal.yaml", "dense30.yaml")] + \
    sorted((ROOT / "tests" / "scenes").glob("*.yaml"))
MAX_CALLS = 40  # recorded calls kept per kernel


def _compiled_module():
    """kernels_aot's raw functions if it is there and was built from this kernels.py, else None."""
    try:
        mod = importlib.import_module("pichs_drake.scene.kernels_aot")
    except ImportError:
        return None
    tag = getattr(mod, "built_from", lambda: None)()
    return mod if tag == kn.source_tag(Path(kn.__file__).read_bytes()) else None


AOT = _compiled_module()
needs_aot = pytest.mark.skipif(AOT is None, reason="the compiled kernels (kernels_aot) are not built from this "
                                                   "kernels.py: the package runs the JIT kernels")


def _workload() -> None:
    """Clearance graphs (build, query with robot access, faces, free points, moves), distances,
    transit and contact clearance, floor friction, the push MPC's QP, on every scene of the repository."""
    from pichs_drake.control.push_mpc import PushController
    from pichs_drake.modes import contacts, mechanics
    from pichs_drake.modes.transit import TransitPlanner
    from pichs_drake.scene import geometry as geo
    from pichs_drake.scene.format import load_scene
    from pichs_drake.wccg.graph import WCCG

    rng = np.random.default_rng(7)
    for path in SCENES:
        s = load_scene(path)
        pts = rng.uniform((0.0, 0.0), s.workspace.size, (300, 2))
        g = WCCG(s, s.vehicle.width)
        g.query(corridor=False, robots=True)
        g.face_ids(pts)
        g.free(pts)
        movable = [o for o in s.obstacles if o.movable][:2]
        if movable:
            g.update({o.name: (o.pose[0] + 0.3, o.pose[1] - 0.2, o.pose[2] + 0.4) for o in movable})
            g.query(corridor=False)
        shapes = [geo.shape2d(o) for o in s.obstacles[:8]]
        for a in shapes:
            for b in shapes:
                geo.distance(a, b)
        TransitPlanner(s).clear(pts, 0.2)
        TransitPlanner(s).segments_clear(pts[0], pts[1:60], 0.2, [(pts[60], 0.2)])
        for o in movable:
            contacts.reachable_mask(s, o, contacts.boundary_candidates(o), 0.18, 0.05)
            mechanics.friction_wrench_B(mechanics.cached_patch(o, 0.5), rng.normal(size=(6, 3)))
        ctrl = PushController(s)
        for c in (1, 2, 3):
            ctrl.solve(rng.normal(size=3), 0.3 * rng.normal(size=6), [rng.normal(size=(3, 2)) for _ in range(c)],
                       list(0.3 * rng.normal(size=(c, 2))))


@pytest.fixture(scope="module")
def calls() -> list[tuple[str, tuple]]:
    """(kernel, copies of its arguments) of the calls the workload makes, at most MAX_CALLS each."""
    from pichs_drake.modes import mechanics

    out: list[tuple[str, tuple]] = []
    count: dict[str, int] = {}

    def recorder(name, fn):
        def call(*args):
            if count.get(name, 0) < MAX_CALLS:
                count[name] = count.get(name, 0) + 1
                out.append((name, copy.deepcopy(args)))
            return fn(*args)
        return call

    with pytest.MonkeyPatch.context() as mp:
        for name in kn.SIGNATURES:
            mp.setattr(kn, name, recorder(name, getattr(kn, name)))
        mp.setattr(mechanics, "friction_wrench", kn.friction_wrench)
        _workload()
    return out


# Runs the recorded calls on the JIT kernels: the package itself with PICHS_JIT=1, in its own process
# (so with the numba cache of kernels.py that any JIT use of the package shares).
_REPLAY = """
import copy, pickle, sys
from pichs_drake.scene import kernels as kn
assert kn.BUILD == "jit", kn.BUILD
calls = pickle.load(open(sys.argv[1], "rb"))
out = []
for name, args in calls:
    args = copy.deepcopy(args)
    out.append((getattr(kn, name)(*args), args))
pickle.dump(out, open(sys.argv[2], "wb"))
"""


@pytest.fixture(scope="module")
def jit_results(calls, tmp_path_factory) -> list[tuple[object, tuple]]:
    """(result, arguments after the call) of every recorded call on the JIT kernels."""
    d = tmp_path_factory.mktemp("kernels_jit")
    with open(d / "calls.pkl", "wb") as f:
        pickle.dump(calls, f)
    r = subprocess.run([sys.executable, "-c", _REPLAY, str(d / "calls.pkl"), str(d / "out.pkl")],
                       env={**os.environ, "PICHS_JIT": "1"}, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    with open(d / "out.pkl", "rb") as f:
        return pickle.load(f)


def _strided(x):
    """The same values in a non-contiguous view (every other element of a twice-wider array)."""
    if not isinstance(x, np.ndarray) or x.ndim == 0:
        return x
    wide = np.zeros(x.shape[:-1] + (2 * x.shape[-1],), dtype=x.dtype)
    view = wide[..., ::2]
    view[...] = x
    return view


def _assert_same(a, b, what: str) -> None:
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), what
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_same(x, y, f"{what}[{i}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, what
        np.testing.assert_array_equal(a, b, err_msg=what, strict=True)
    else:
        assert type(a) is type(b) and (a == b or (a != a and b != b)), f"{what}: {a!r} != {b!r}"


def _run(fn, args):
    """fn's result and its arguments after the call (the in-place outputs)."""
    args = copy.deepcopy(args)
    return fn(*args), args


def test_every_compiled_function_is_a_kernel_or_a_helper():
    """Public kernels carry their signature (@_kernel), the functions they call are private
    @_helper; a bare @njit would never be compiled ahead of time."""
    tree = ast.parse(Path(kn.__file__).read_text())
    decos = {f.name: [ast.unparse(d) for d in f.decorator_list] for f in tree.body if isinstance(f, ast.FunctionDef)}
    kernels = {n for n, d in decos.items() if any(x.startswith("_kernel(") for x in d)}
    helpers = {n for n, d in decos.items() if any(x.startswith("_helper") for x in d)}
    assert kernels == set(kn.SIGNATURES)
    assert not [n for n in kernels if n.startswith("_")] and not [n for n in helpers if not n.startswith("_")]
    assert not [n for n, d in decos.items() if any("njit" in x for x in d)]


def test_the_workload_calls_every_kernel(calls):
    assert {name for name, _ in calls} == set(kn.SIGNATURES)


@needs_aot
def test_compiled_kernels_equal_the_jit_kernels(calls, jit_results):
    compiled = kn if kn.BUILD == "aot" else AOT  # the argument-checked functions where the package uses them
    assert len(jit_results) == len(calls)
    for q, ((name, args), (want, want_args)) in enumerate(zip(calls, jit_results)):
        for variant, a in (("contiguous", args), ("strided", tuple(_strided(x) for x in args))):
            got, got_args = _run(getattr(compiled, name), a)
            what = f"call {q}: {name} ({variant})"
            _assert_same(got, want, f"{what} result")
            _assert_same(tuple(np.ascontiguousarray(x) if isinstance(x, np.ndarray) else x for x in got_args),
                         want_args, f"{what} arguments after the call")


@needs_aot
def test_no_numba_import_with_the_compiled_kernels():
    code = ("import sys, pichs_drake.wccg.graph, pichs_drake.modes.mechanics, pichs_drake.evalsim.rollout\n"
            "from pichs_drake.scene import kernels\n"
            "assert kernels.BUILD == 'aot', kernels.BUILD\n"
            "assert 'numba' not in sys.modules, sorted(m for m in sys.modules if m.startswith('numba'))\n")
    env = {k: v for k, v in os.environ.items() if k != "PICHS_JIT"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


@needs_aot
def test_compiled_kernels_reject_arguments_of_another_type():
    if kn.BUILD != "aot":
        pytest.skip("PICHS_JIT is set: this process runs the JIT kernels")
    cen, bound, idx = np.zeros((3, 2)), np.ones(3), np.arange(3)
    assert list(kn.near_pairs(cen, bound, idx, idx[::-1], 0.5)) == [0, 1, 2]
    for bad in ((cen, bound, idx.astype(float), idx, 0.5),  # float64 bits read as indices: a crash
                (cen[None], bound, idx, idx, 0.5),
                (cen.tolist(), bound, idx, idx, 0.5),
                (cen, bound, idx, idx, "0.5"),
                (cen, bound, idx, idx)):
        with pytest.raises(TypeError):
            kn.near_pairs(*bad)
    with pytest.raises(TypeError):
        kn.two_core(idx, idx, 3.0)


def test_pichs_jit_forces_the_jit_kernels():
    code = ("from numba.core.dispatcher import Dispatcher\n"
            "from pichs_drake.scene import kernels as kn\n"
            "assert kn.BUILD == 'jit', kn.BUILD\n"
            "assert all(isinstance(getattr(kn, n), Dispatcher) for n in kn.SIGNATURES)\n")
    r = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PICHS_JIT": "1"}, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
