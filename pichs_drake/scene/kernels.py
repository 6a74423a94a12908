"""Compiled inner loops: exact planar distances between convex cores (clearance graph),
ray exits from grown cores, lens corners, coverage and ray-crossing tests, the floor friction
of a sample patch (mechanics), the transit planner's segment test and the push MPC's prediction
and QP (control.push_mpc).

Shapes come as ShapeArrays fields: V (n, K, 2) padded CCW core vertices, E (n, K, 2) edge vectors,
rho (n,) sweep radii, k (n,) vertex counts (1 = a point core). Only the first k[j] vertices and
edges of obstacle j are read.

One source, two builds with identical results:
- ahead of time: installing the package (`pip install .` or `pip install -e .`) compiles every
  public kernel below, at the signature its `_kernel` decorator gives, into the extension module
  pichs_drake.scene.kernels_aot (setup.py, numba.pycc, about 15 s). When that module is there
  and was built from this very file, the names here are its functions and numba is not imported.
- just in time: otherwise (no C compiler or no numba.pycc at install, this file edited since the
  install, or PICHS_JIT=1 in the environment) each kernel is numba.njit(cache=True), compiled
  on first use (5-10 s for all of them) and cached next to this file.
`BUILD` tells which ("aot" or "jit"). The compiled functions take positional arguments of exactly
their signature's types (arrays of that dtype and dimension, any strides) and raise TypeError on
others; the JIT ones compile for whatever numba accepts. PICHS_NO_AOT=1 at install skips the build.
The JIT cache goes under the temporary directory where this folder and the user's cache are read-only.
"""
from __future__ import annotations

import functools
import hashlib
import importlib
import math
import os
import re
import tempfile
import warnings
from pathlib import Path

import numpy as np


def can_write_dir(path: str) -> bool:
    """Whether a folder exists or can be made and takes a new file (numba's own test of a cache folder)."""
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def cache_fallback(in_tree: str, user_wide: str) -> str | None:
    """The cache folder to give numba when it has none it can write: None when the package's
    __pycache__ (`in_tree`) or the user's cache folder (`user_wide`) takes files, else a folder
    under the temporary directory. (numba refuses to compile `cache=True` functions at all
    without a writable cache: a read-only install with no writable $HOME.)"""
    if can_write_dir(in_tree) or can_write_dir(user_wide):
        return None
    return os.path.join(tempfile.gettempdir(), f"pichs_drake_numba_{os.getuid() if hasattr(os, 'getuid') else 0}")


def _use_writable_cache() -> None:
    """Point numba at a writable cache folder (NUMBA_CACHE_DIR) before the kernels are declared,
    unless the user chose one."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba
    from numba.misc.appdirs import AppDirs

    user = AppDirs(appname="numba", appauthor=False).user_cache_dir
    folder = cache_fallback(os.path.join(os.path.dirname(os.path.abspath(__file__)), "__pycache__"), user)
    if folder is not None:
        os.environ["NUMBA_CACHE_DIR"] = folder  # kept when numba reloads its config at each compile
        numba.config.CACHE_DIR = folder


_NOPY = dict(cache=True, nogil=True, fastmath=False)
_CORES = "f8[:, :, :], f8[:, :, :], f8[:], i8[:]"  # V, E, rho, k
SIGNATURES: dict[str, str] = {}  # public kernel -> its ahead-of-time signature (numba types)


def source_tag(source: bytes) -> int:
    """The tag of a kernels.py source (60 bits of its SHA-256) that a module compiled from it returns
    from built_from()."""
    return int(hashlib.sha256(source).hexdigest()[:15], 16)


_AOT = None  # the compiled module, when it is used
if os.environ.get("PICHS_JIT", "0") in ("", "0"):
    try:  # the compiled extension module beside this file (no source module: nothing of the package is loaded)
        _AOT = importlib.import_module(f"{__package__}.kernels_aot")
    except ImportError:  # not built (or not importable here): the JIT kernels
        _AOT = None
    else:
        if getattr(_AOT, "built_from", lambda: None)() != source_tag(Path(__file__).read_bytes()):
            warnings.warn("pichs_drake.scene.kernels_aot was compiled from another kernels.py: using the "
                          "JIT kernels (re-install the package to compile them again)", stacklevel=2)
            _AOT = None
BUILD = "jit" if _AOT is None else "aot"  # which build the kernels here are
if _AOT is None:
    _use_writable_cache()
    from numba import njit


def _helper(fn=None, **opts):
    """A function the kernels call (never Python code): numba-compiled with them."""
    if fn is None:
        return lambda f: _helper(f, **opts)
    return fn if _AOT is not None else njit(**_NOPY, **opts)(fn)


_TYPES = {"f8": np.dtype(np.float64), "i8": np.dtype(np.int64), "b1": np.dtype(np.bool_)}
_REAL = (int, float, np.integer, np.floating)
_INT = (int, np.integer)


def _checked(compiled, fn, sig: str):
    """`compiled` behind a check of its arguments against `sig`: the compiled module reads any
    array of the right element size as its declared type (an int64 array as float64 bits, a 3-d
    one as 2-d), so an array of another dtype or number of dimensions, or a non-integer where an
    int64 is due, raises TypeError (1-2 us a call)."""
    args = [(_TYPES[t], dims.count(":")) for t, dims in re.findall(r"(\w\d)(\[[^\]]*\])?", sig[sig.rindex("("):])]
    arrays = [(i, dt, nd) for i, (dt, nd) in enumerate(args) if nd]
    numbers = [(i, _INT if dt.kind == "i" else _REAL) for i, (dt, nd) in enumerate(args) if not nd]
    name, n = fn.__name__, len(args)

    def call(*a):
        if len(a) != n:
            raise TypeError(f"{name}() takes {n} positional arguments but {len(a)} were given")
        for i, dt, nd in arrays:
            x = a[i]
            if not isinstance(x, np.ndarray) or x.ndim != nd or x.dtype != dt:
                got = f"a {x.ndim}-d {x.dtype} array" if isinstance(x, np.ndarray) else type(x).__name__
                raise TypeError(f"{name}: argument {i + 1} must be a {nd}-d {dt} array, not {got}")
        for i, kinds in numbers:
            if not isinstance(a[i], kinds):
                raise TypeError(f"{name}: argument {i + 1} must be {'an integer' if kinds is _INT else 'a number'}, "
                                f"not {type(a[i]).__name__}")
        return compiled(*a)

    return functools.update_wrapper(call, fn)


def _kernel(sig: str):
    """A public kernel and its ahead-of-time signature (numba types; `[:, :]` arrays take any
    strides): the compiled module's function (argument-checked) when it is used, else the JIT
    dispatcher of the function below."""
    def wrap(fn):
        SIGNATURES[fn.__name__] = sig
        if _AOT is None:
            return njit(**_NOPY)(fn)
        return _checked(getattr(_AOT, fn.__name__), fn, sig)
    return wrap


@_helper(inline="always")
def _pt_seg(px, py, ax, ay, dx, dy):
    dd = dx * dx + dy * dy
    t = 0.0
    if dd > 0.0:
        t = ((px - ax) * dx + (py - ay) * dy) / dd
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    qx = ax + t * dx
    qy = ay + t * dy
    return math.sqrt((px - qx) ** 2 + (py - qy) ** 2), qx, qy


@_helper
def _core_closest(V, E, k, j, px, py):
    """Distance from (px, py) to the core of obstacle j (0 inside a polygon) and the closest point."""
    best, bx, by = np.inf, 0.0, 0.0
    for e in range(k[j]):
        d, qx, qy = _pt_seg(px, py, V[j, e, 0], V[j, e, 1], E[j, e, 0], E[j, e, 1])
        if d < best:
            best, bx, by = d, qx, qy
    return best, bx, by


@_helper
def _inside_core(V, E, k, j, px, py):
    """Strictly inside the polygon core of obstacle j (never for point cores)."""
    if k[j] < 3:
        return False
    for e in range(k[j]):
        if E[j, e, 0] * (py - V[j, e, 1]) - E[j, e, 1] * (px - V[j, e, 0]) <= 0.0:
            return False
    return True


@_helper
def _separated(A, B):
    """Whether some edge normal of A or B (k >= 3) separates the two convex cores (SAT); a point core
    is separated from a polygon unless it lies inside it."""
    for P, Q in ((A, B), (B, A)):
        n = P.shape[0]
        if n < 3:
            continue
        for e in range(n):
            w = (e + 1) % n
            nx, ny = P[w, 1] - P[e, 1], P[e, 0] - P[w, 0]  # outward for CCW
            if nx == 0.0 and ny == 0.0:
                continue  # a repeated vertex: no axis
            pmax = -np.inf
            for v in range(n):
                pmax = max(pmax, P[v, 0] * nx + P[v, 1] * ny)
            qmin = np.inf
            for v in range(Q.shape[0]):
                qmin = min(qmin, Q[v, 0] * nx + Q[v, 1] * ny)
            if qmin > pmax:
                return True
    return A.shape[0] < 3 and B.shape[0] < 3


@_kernel("Tuple((f8, b1))(f8[:, :], f8[:, :])")
def core_clearance(A, B):
    """(distance between two convex cores A (ka, 2) and B (kb, 2), CCW, whether they intersect):
    the least vertex-to-edge distance either way, exact when they are apart."""
    best = np.inf
    for P, Q in ((A, B), (B, A)):
        n = Q.shape[0]
        for v in range(P.shape[0]):
            for e in range(n):
                w = (e + 1) % n
                d, _, _ = _pt_seg(P[v, 0], P[v, 1], Q[e, 0], Q[e, 1], Q[w, 0] - Q[e, 0], Q[w, 1] - Q[e, 1])
                best = min(best, d)
    if best > 0.0 and _separated(A, B):
        return best, False
    return best, True


@_kernel(f"Tuple((f8[:], f8[:, :], f8[:, :]))({_CORES}, i8[:], i8[:])")
def pair_clearance(V, E, rho, k, I, J):
    """Clearances (m,) and closest points (m, 2) x 2 of obstacle pairs (I, J); negative if they overlap."""
    m = len(I)
    out = np.empty(m)
    PA = np.empty((m, 2))
    PB = np.empty((m, 2))
    for q in range(m):
        i, j = I[q], J[q]
        best, ax, ay, bx, by = np.inf, 0.0, 0.0, 0.0, 0.0
        for v in range(k[i]):
            d, qx, qy = _core_closest(V, E, k, j, V[i, v, 0], V[i, v, 1])
            if d < best:
                best, ax, ay, bx, by = d, V[i, v, 0], V[i, v, 1], qx, qy
        for v in range(k[j]):
            d, qx, qy = _core_closest(V, E, k, i, V[j, v, 0], V[j, v, 1])
            if d < best:
                best, ax, ay, bx, by = d, qx, qy, V[j, v, 0], V[j, v, 1]
        ux, uy = 0.0, 0.0
        if best > 0.0:
            ux, uy = (bx - ax) / best, (by - ay) / best
        c = best - rho[i] - rho[j]
        if c < 0.05:  # interpenetration is only possible this close
            inside = False
            for v in range(k[i]):
                inside = inside or _inside_core(V, E, k, j, V[i, v, 0], V[i, v, 1])
            for v in range(k[j]):
                inside = inside or _inside_core(V, E, k, i, V[j, v, 0], V[j, v, 1])
            if inside:
                c = -abs(c) - 1e-9
        out[q] = c
        PA[q, 0], PA[q, 1] = ax + rho[i] * ux, ay + rho[i] * uy
        PB[q, 0], PB[q, 1] = bx - rho[j] * ux, by - rho[j] * uy
    return out, PA, PB


@_helper
def _ray_exit(V, E, k, j, R, bx, by, ux, uy):
    """Largest s with (bx, by) + s u inside core j grown by R (union of vertex disks and edge
    rectangles; the ray starts inside)."""
    best = -np.inf
    for e in range(k[j]):
        rx, ry = bx - V[j, e, 0], by - V[j, e, 1]
        b = rx * ux + ry * uy
        disc = b * b - (rx * rx + ry * ry - R * R)
        if disc >= 0.0:
            s = -b + math.sqrt(disc)
            if s > best:
                best = s
        ex, ey = E[j, e, 0], E[j, e, 1]
        L = math.sqrt(ex * ex + ey * ey)
        if L <= 1e-12:
            continue
        ex, ey = ex / L, ey / L
        lo, hi = -np.inf, np.inf
        for axis in range(2):
            if axis == 0:
                alpha, beta, a_lo, a_hi = ey * rx - ex * ry, ey * ux - ex * uy, -R, R
            else:
                alpha, beta, a_lo, a_hi = ex * rx + ey * ry, ex * ux + ey * uy, 0.0, L
            if abs(beta) < 1e-12:
                if alpha < a_lo or alpha > a_hi:
                    lo, hi = np.inf, -np.inf
            else:
                t1, t2 = (a_lo - alpha) / beta, (a_hi - alpha) / beta
                if t1 > t2:
                    t1, t2 = t2, t1
                lo, hi = max(lo, t1), min(hi, t2)
        if lo <= hi and hi > best:
            best = hi
    return best


@_helper
def _unit(x, y):
    n = math.sqrt(x * x + y * y)
    if n < 1e-12:
        return 0.0, 0.0
    return x / n, y / n


@_kernel(f"f8[:, :, :]({_CORES}, i8[:], i8[:], f8[:, :], f8[:, :], f8[:], i8, f8, f8)")
def probes(V, E, rho, k, a, b, pa, pb, d, n, r, eps):
    """Two free points (m, 2, 2) per blocking pair just outside the corners of its lens.

    b >= n means wall side b - n: walk along the wall at height r out of the grown obstacle.
    Otherwise leave the lens along the passage, then 4 Newton steps onto the corner where both
    clearances equal r, and step eps out along the sum of both clearance gradients."""
    m = len(a)
    out = np.empty((m, 2, 2))
    for q in range(m):
        nx, ny = _unit(pb[q, 0] - pa[q, 0], pb[q, 1] - pa[q, 1])
        tx, ty = -ny, nx
        i = a[q]
        wall = b[q] >= n
        if wall:
            bx, by = pb[q, 0] - r * nx, pb[q, 1] - r * ny
        else:
            bx, by = 0.5 * (pa[q, 0] + pb[q, 0]), 0.5 * (pa[q, 1] + pb[q, 1])
        for side in range(2):
            sg = 1.0 if side == 0 else -1.0
            ux, uy = sg * tx, sg * ty
            s = _ray_exit(V, E, k, i, r + rho[i], bx, by, ux, uy)
            if wall:
                out[q, side, 0] = bx + s * ux + eps * (ux - nx)
                out[q, side, 1] = by + s * uy + eps * (uy - ny)
                continue
            j = b[q]
            s = min(s, _ray_exit(V, E, k, j, r + rho[j], bx, by, ux, uy))
            x, y = bx + s * ux, by + s * uy
            for _ in range(4):
                du, qux, quy = _core_closest(V, E, k, i, x, y)
                dv, qvx, qvy = _core_closest(V, E, k, j, x, y)
                gux, guy = _unit(x - qux, y - quy)
                gvx, gvy = _unit(x - qvx, y - qvy)
                fu, fv = du - rho[i] - r, dv - rho[j] - r
                det = gux * gvy - guy * gvx
                if abs(det) <= 1e-6:
                    break
                dx = -(gvy * fu - guy * fv) / det
                dy = -(-gvx * fu + gux * fv) / det
                step = math.sqrt(dx * dx + dy * dy)
                if step > 0.25:
                    dx, dy = dx * 0.25 / step, dy * 0.25 / step
                x, y = x + dx, y + dy
            du, qux, quy = _core_closest(V, E, k, i, x, y)
            dv, qvx, qvy = _core_closest(V, E, k, j, x, y)
            g1x, g1y = _unit(x - qux, y - quy)
            g2x, g2y = _unit(x - qvx, y - qvy)
            gx, gy = _unit(g1x + g2x, g1y + g2y)
            out[q, side, 0] = x + eps * gx
            out[q, side, 1] = y + eps * gy
    return out


@_helper
def _covering(V, E, rho, k, cen, bound, px, py, r, skip, q):
    """The first obstacle closer than r to point (px, py) (or containing it), -1 for none,
    ignoring those in row q of skip (-1 = none)."""
    for j in range(len(rho)):
        sk = False
        for c in range(skip.shape[1]):
            if skip[q, c] == j:
                sk = True
        if sk:
            continue
        lim = bound[j] + r
        if (px - cen[j, 0]) ** 2 + (py - cen[j, 1]) ** 2 >= lim * lim:
            continue
        if _inside_core(V, E, k, j, px, py):
            return j
        d, _, _ = _core_closest(V, E, k, j, px, py)
        if d - rho[j] < r:
            return j
    return -1


@_kernel(f"i8[:]({_CORES}, f8[:, :], f8[:], f8[:, :], i8[:, :], f8)")
def first_covering(V, E, rho, k, cen, bound, P, skip, r):
    """For each point (p, 2), the first obstacle closer than r to it (or containing it), -1 for
    none, ignoring the obstacles listed in skip (p, s) (-1 = none)."""
    p = len(P)
    out = np.full(p, -1, dtype=np.int64)
    for q in range(p):
        out[q] = _covering(V, E, rho, k, cen, bound, P[q, 0], P[q, 1], r, skip, q)
    return out


@_kernel(f"b1[:]({_CORES}, f8[:, :], f8[:], f8[:], f8[:, :], f8, f8, f8, f8, f8, f8[:, :], f8[:])")
def segments_clear(V, E, rho, k, cen, bound, a, B, step, r, r_in, X, Y, OC, OR):
    """Which segments a-B[j] a disk of radius r fits along (the transit planner's shortcut test):
    at every check point, n = max(2, ceil(|B[j] - a| / step) + 1) of them evenly spaced (numpy's
    linspace: k / (n - 1), the last exactly 1), the disk is inside the room [0, X] x [0, Y] and no
    obstacle is closer than r_in (first_covering), nor any other disk (centres OC, radii OR) closer
    than r + its radius. A segment's test stops at its first blocked point."""
    out = np.zeros(len(B), dtype=np.bool_)
    skip = np.full((1, 1), -1, dtype=np.int64)
    for j in range(len(B)):
        dx, dy = B[j, 0] - a[0], B[j, 1] - a[1]
        n = max(2, int(math.ceil(math.sqrt(dx * dx + dy * dy) / step)) + 1)
        inv = 1.0 / (n - 1)
        ok = True
        for q in range(n):
            t = q * inv if q < n - 1 else 1.0
            px, py = a[0] + t * dx, a[1] + t * dy
            if not (px >= r_in and py >= r_in and px <= X - r_in and py <= Y - r_in):
                ok = False
                break
            for o in range(len(OR)):
                if math.hypot(px - OC[o, 0], py - OC[o, 1]) < r + OR[o]:
                    ok = False
                    break
            if not ok:
                break
            if len(rho) and _covering(V, E, rho, k, cen, bound, px, py, r_in, skip, 0) >= 0:
                ok = False
                break
        out[j] = ok
    return out


@_kernel("b1[:](i8[:], i8[:], i8)")
def two_core(a, b, n_nodes):
    """Mask of the edges in the 2-core of the graph (repeatedly drop edges at degree-1 nodes)."""
    m = len(a)
    alive = np.ones(m, dtype=np.bool_)
    deg = np.zeros(n_nodes, dtype=np.int64)
    for e in range(m):
        deg[a[e]] += 1
        deg[b[e]] += 1
    changed = True
    while changed:
        changed = False
        for e in range(m):
            if alive[e] and (deg[a[e]] < 2 or deg[b[e]] < 2):
                alive[e] = False
                deg[a[e]] -= 1
                deg[b[e]] -= 1
                changed = True
    return alive


@_kernel("i8[:](i8[:, :], i8[:])")
def face_keys(sig, H):
    """Per point: 0 if its signature equals point 0's (exact), else a random linear hash of it
    (wrapping int64; equal signatures give equal keys, distinct ones collide with odds ~2^-61)."""
    p, c = sig.shape
    out = np.zeros(p, dtype=np.int64)
    for q in range(p):
        same = True
        h = np.int64(0)
        for j in range(c):
            dlt = sig[q, j] - sig[0, j]
            if dlt != 0:
                same = False
                h += dlt * H[j]
        if not same:
            out[q] = h if h != 0 else 1
    return out


@_kernel("i8[:, :](f8[:, :, :], i8[:], i8[:], i8, f8[:, :])")
def signatures(poly, a, b, n_nodes, P):
    """Winding numbers (p, c) about points P of the fundamental cycles of the blocking graph.

    poly (m, 4, 2): each edge a -> b drawn as 3 segments. X[p, e]: signed crossings of the
    rightward ray from P[p] with edge e (half-open in y, exact for closed cycles). A DFS spanning
    forest gives potentials pot[p, v] (crossings along the tree path root -> v); non-tree edge e
    closes the cycle pot[a] + X[e] - pot[b]."""
    m = len(a)
    p = len(P)
    X = np.zeros((m, p), dtype=np.int64)  # edge-major: the inner loops run over points
    for e in range(m):
        for g in range(3):
            ax, ay, bx, by = poly[e, g, 0], poly[e, g, 1], poly[e, g + 1, 0], poly[e, g + 1, 1]
            if ay == by:
                continue
            lo, hi = min(ay, by), max(ay, by)
            sg = 1 if by > ay else -1
            slope = (bx - ax) / (by - ay)
            for q in range(p):
                py = P[q, 1]
                if lo <= py < hi and ax + (py - ay) * slope > P[q, 0]:
                    X[e, q] += sg
    # adjacency (CSR) and DFS forest
    deg = np.zeros(n_nodes + 1, dtype=np.int64)
    for e in range(m):
        deg[a[e] + 1] += 1
        deg[b[e] + 1] += 1
    start = np.cumsum(deg)
    fill = start[:-1].copy()
    nbr = np.empty(2 * m, dtype=np.int64)
    eid = np.empty(2 * m, dtype=np.int64)
    sgn = np.empty(2 * m, dtype=np.int64)
    for e in range(m):
        nbr[fill[a[e]]], eid[fill[a[e]]], sgn[fill[a[e]]] = b[e], e, 1
        fill[a[e]] += 1
        nbr[fill[b[e]]], eid[fill[b[e]]], sgn[fill[b[e]]] = a[e], e, -1
        fill[b[e]] += 1
    parent = -np.ones(n_nodes, dtype=np.int64)
    pedge = -np.ones(n_nodes, dtype=np.int64)
    psign = np.zeros(n_nodes, dtype=np.int64)
    seen = np.zeros(n_nodes, dtype=np.bool_)
    tree = np.zeros(m, dtype=np.bool_)
    order = np.empty(n_nodes, dtype=np.int64)
    n_order = 0
    stack = np.empty(n_nodes, dtype=np.int64)
    for root in range(n_nodes):
        if seen[root] or start[root + 1] == start[root]:
            continue
        seen[root] = True
        stack[0] = root
        top = 1
        while top > 0:
            top -= 1
            u = stack[top]
            for c in range(start[u], start[u + 1]):
                v = nbr[c]
                if not seen[v]:
                    seen[v] = True
                    tree[eid[c]] = True
                    parent[v], pedge[v], psign[v] = u, eid[c], sgn[c]
                    order[n_order] = v
                    n_order += 1
                    stack[top] = v
                    top += 1
    pot = np.zeros((n_nodes, p), dtype=np.int64)
    for t in range(n_order):
        v = order[t]
        for q in range(p):
            pot[v, q] = pot[parent[v], q] + psign[v] * X[pedge[v], q]
    n_nt = m - tree.sum()
    sig = np.zeros((n_nt, p), dtype=np.int64)
    col = 0
    for e in range(m):
        if tree[e]:
            continue
        for q in range(p):
            sig[col, q] = pot[a[e], q] + X[e, q] - pot[b[e], q]
        col += 1
    return sig.T.copy()


@_kernel(f"b1[:]({_CORES}, f8[:, :], f8[:], i8[:], i8[:], f8[:, :], f8[:, :])")
def occluded(V, E, rho, k, cen, bound, a, b, pa, pb):
    """Whether the closest-point segment of each pair runs through a third obstacle's footprint."""
    m = len(a)
    out = np.zeros(m, dtype=np.bool_)
    for q in range(m):
        for f in (0.25, 0.5, 0.75):
            px = pa[q, 0] + f * (pb[q, 0] - pa[q, 0])
            py = pa[q, 1] + f * (pb[q, 1] - pa[q, 1])
            for j in range(len(rho)):
                if j == a[q] or j == b[q]:
                    continue
                if (px - cen[j, 0]) ** 2 + (py - cen[j, 1]) ** 2 >= bound[j] ** 2:
                    continue
                if _inside_core(V, E, k, j, px, py):
                    out[q] = True
                elif rho[j] > 0.0:
                    d, _, _ = _core_closest(V, E, k, j, px, py)
                    out[q] = out[q] or d < rho[j]
            if out[q]:
                break
    return out


@_kernel("void(f8[:, :, :], i8[:], f8[:, :], i8[:], f8[:, :, :], f8[:, :, :])")
def pose_cores(body, k, poses, idx, V, E):
    """V[j] = R(theta_j) body[j] + (x_j, y_j) and its edge vectors E[j], for j in idx (in place)."""
    K = body.shape[1]
    for q in range(len(idx)):
        j = idx[q]
        c, s = math.cos(poses[q, 2]), math.sin(poses[q, 2])
        for v in range(K):
            V[j, v, 0] = c * body[j, v, 0] - s * body[j, v, 1] + poses[q, 0]
            V[j, v, 1] = s * body[j, v, 0] + c * body[j, v, 1] + poses[q, 1]
        for v in range(K):
            w = (v + 1) % k[j] if v < k[j] else v
            E[j, v, 0] = V[j, w, 0] - V[j, v, 0]
            E[j, v, 1] = V[j, w, 1] - V[j, v, 1]


@_kernel("void(f8[:, :, :], i8[:], f8[:], i8[:], f8[:, :], f8[:])")
def centres(V, k, rho, idx, cen, bound):
    """Vertex mean of each core and the bounding radius about it (sweep included), for j in idx."""
    for q in range(len(idx)):
        j = idx[q]
        cx, cy = 0.0, 0.0
        for v in range(k[j]):
            cx += V[j, v, 0]
            cy += V[j, v, 1]
        cx /= k[j]
        cy /= k[j]
        r = 0.0
        for v in range(k[j]):
            r = max(r, math.sqrt((V[j, v, 0] - cx) ** 2 + (V[j, v, 1] - cy) ** 2))
        cen[j, 0], cen[j, 1], bound[j] = cx, cy, r + rho[j]


@_kernel("void(f8[:, :, :], f8[:], i8[:], i8[:], f8, f8, f8[:, :], f8[:, :, :], f8[:, :, :])")
def walls(V, rho, k, idx, X, Y, DW, PW, QW):
    """Clearance to the sides (left, bottom, right, top), closest points and feet, for j in idx
    (negative when the obstacle crosses the wall)."""
    for q in range(len(idx)):
        j = idx[q]
        lo = np.array([np.inf, np.inf])
        hi = np.array([-np.inf, -np.inf])
        ilo = np.zeros(2, dtype=np.int64)
        ihi = np.zeros(2, dtype=np.int64)
        for v in range(k[j]):
            for ax in range(2):
                if V[j, v, ax] < lo[ax]:
                    lo[ax], ilo[ax] = V[j, v, ax], v
                if V[j, v, ax] > hi[ax]:
                    hi[ax], ihi[ax] = V[j, v, ax], v
        for side in range(4):
            ax = side % 2
            v = ilo[ax] if side < 2 else ihi[ax]
            px, py = V[j, v, 0], V[j, v, 1]
            lim = 0.0 if side < 2 else (X if ax == 0 else Y)
            sg = -1.0 if side < 2 else 1.0
            if ax == 0:
                px += sg * rho[j]
                PW[j, side, 0], PW[j, side, 1] = px, py
                QW[j, side, 0], QW[j, side, 1] = lim, py
                DW[j, side] = (lim - px) * sg
            else:
                py += sg * rho[j]
                PW[j, side, 0], PW[j, side, 1] = px, py
                QW[j, side, 0], QW[j, side, 1] = px, lim
                DW[j, side] = (lim - py) * sg


@_kernel("i8[:](f8[:, :], f8[:], i8[:], i8[:], f8)")
def near_pairs(cen, bound, I, J, limit):
    """Indices q of the pairs (I[q], J[q]) whose bounding circles come closer than `limit`."""
    out = np.empty(len(I), dtype=np.int64)
    m = 0
    for q in range(len(I)):
        i, j = I[q], J[q]
        dc = math.sqrt((cen[i, 0] - cen[j, 0]) ** 2 + (cen[i, 1] - cen[j, 1]) ** 2)
        if dc - bound[i] - bound[j] < limit:
            out[m] = q
            m += 1
    return out[:m]


@_kernel("f8[:, :](f8[:], f8[:], f8, f8[:, :])")
def friction_wrench(px, py, f_point, V):
    """Floor wrench (k, 3) on a patch of sample points (px, py) each carrying f_point of friction,
    for twists V (k, 3) at the origin: every moving point resists its own velocity."""
    out = np.zeros((V.shape[0], 3))
    for t in range(V.shape[0]):
        vx, vy, w = V[t, 0], V[t, 1], V[t, 2]
        fx = fy = tau = 0.0
        for i in range(len(px)):
            ux = vx - w * py[i]
            uy = vy + w * px[i]
            sp = math.sqrt(ux * ux + uy * uy)
            if sp > 1e-12:
                gx, gy = -f_point * ux / sp, -f_point * uy / sp
                fx += gx
                fy += gy
                tau += px[i] * gy - py[i] * gx
        out[t, 0], out[t, 1], out[t, 2] = fx, fy, tau
    return out



@_helper(inline="always")
def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


@_kernel("Tuple((f8[:, :], f8[:], f8[:]))(f8[:], f8[:], f8[:, :], i8, f8)")
def mpc_prediction_const(x, ref, G, H, dt):
    """The push MPC's linearised pose errors e = f + S mu over H steps of dt, and the reference body
    twists nu_ref, for a reference moving at the constant world twist ref[3:] (ref: x, y, theta,
    vx, vy, w) from obstacle pose x, with twist generators G (3, m): the closed form of
    control.push_mpc.PushController._prediction_const (see there). Returns S (3H, H m), f (3H,),
    nu_ref (3H,)."""
    m = G.shape[1]
    vx, vy, w = ref[3], ref[4], ref[5]
    a0, a1 = -vy * dt, vx * dt
    e02 = _wrap(x[2] - ref[2])
    dw = _wrap(w * dt)
    f = np.empty(3 * H)
    nu = np.empty(3 * H)
    S = np.zeros((3 * H, H * m))
    acc0, acc1 = x[0] - ref[0], x[1] - ref[1]
    for k in range(H):
        e2k = e02 - dw * k
        acc0 += a0 * e2k - vx * dt
        acc1 += a1 * e2k - vy * dt
        f[3 * k], f[3 * k + 1], f[3 * k + 2] = acc0, acc1, e02 - dw * (k + 1)
        th = ref[2] + w * dt * k
        c, s = math.cos(th), math.sin(th)
        nu[3 * k], nu[3 * k + 1], nu[3 * k + 2] = c * vx + s * vy, -s * vx + c * vy, w
        for col in range(m):  # block k of every row kk >= k
            gx, gy, gw = G[0, col], G[1, col], G[2, col]
            r0, r1 = dt * (c * gx - s * gy), dt * (s * gx + c * gy)
            for kk in range(k, H):
                lag = (kk - k) * dt
                S[3 * kk, k * m + col] = r0 + lag * a0 * gw
                S[3 * kk + 1, k * m + col] = r1 + lag * a1 * gw
                S[3 * kk + 2, k * m + col] = dt * gw
    return S, f, nu


@_kernel("Tuple((f8[:, :], f8[:], f8[:, :], f8[:], f8[:]))(f8[:, :], f8[:], f8[:], f8[:, :], f8[:, :], f8[:], f8[:], f8)")
def mpc_qp(S, f, nu, G, P, qw, rw, vmax):
    """The push MPC's dense QP (control.push_mpc.PushController.solve) from its prediction
    e = f + S mu (S (3H, n) lower block-triangular: the error at step k depends on the twists up to
    k), the reference body twists nu (3H,), generators G (3, m), contact points P (c, 2, body frame),
    pose-error weights qw (3,), twist-deviation weights rw (3,) and the contact points' speed limit:
        min 0.5 mu' Hm mu + gv' mu,  lower <= [mu; Ac mu] <= upper,  n = H m,
    Hm = 2 S' Q S + 2 blockdiag(G' R G) + 1e-6 I, gv = 2 S' Q f - 2 (G' R nu_k)_k; Ac's rows bound
    each contact point's velocity (vx - w py, vy + w px) at every step; mu >= 0.
    Returns Hm (n, n), gv (n,), Ac (2 c H, n), upper and lower (n + 2 c H,)."""
    m = G.shape[1]
    n = S.shape[1]
    H = n // m
    R3 = 3 * H
    St = np.empty((n, R3))  # S transposed (a column's rows contiguous) and Q S transposed
    QSt = np.empty((n, R3))
    for row in range(R3):
        wq = qw[row % 3]
        for A in range(n):
            St[A, row] = S[row, A]
            QSt[A, row] = wq * S[row, A]
    GRG = np.empty((m, m))
    for p in range(m):
        for q in range(m):
            GRG[p, q] = G[0, p] * rw[0] * G[0, q] + G[1, p] * rw[1] * G[1, q] + G[2, p] * rw[2] * G[2, q]
    Hm = np.empty((n, n))
    gv = np.empty(n)
    for A in range(n):
        jA, cA = A // m, A % m
        g = 0.0
        for row in range(3 * jA, R3):
            g += QSt[A, row] * f[row]
        for d in range(3):
            g -= nu[3 * jA + d] * rw[d] * G[d, cA]
        gv[A] = 2.0 * g
        for B in range(A, n):
            jB = B // m
            h = 0.0
            for row in range(3 * max(jA, jB), R3):
                h += QSt[A, row] * St[B, row]
            h *= 2.0
            if jA == jB:
                h += 2.0 * GRG[cA, B % m]
            Hm[A, B] = h
            Hm[B, A] = h
        Hm[A, A] += 1e-6
    c_pts = P.shape[0]
    r = 2 * c_pts
    Ac = np.zeros((H * r, n))
    for k in range(H):
        for p in range(c_pts):
            for col in range(m):
                Ac[k * r + 2 * p, k * m + col] = G[0, col] - P[p, 1] * G[2, col]
                Ac[k * r + 2 * p + 1, k * m + col] = G[1, col] + P[p, 0] * G[2, col]
    upper = np.full(n + H * r, vmax)
    lower = np.full(n + H * r, -vmax)
    upper[:n] = np.inf
    lower[:n] = 0.0
    return Hm, gv, Ac, upper, lower
