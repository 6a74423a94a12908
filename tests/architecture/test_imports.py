"""The package's import graph, built from the source with `ast` (nothing is imported): no cycle
between modules, folders import only lower layers, no module takes another module's private
(`_underscore`) names, and imports inside functions are there only to defer a real import cost."""
from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

PKG = Path(__file__).resolve().parents[2] / "pichs_drake"
# The data flow, lowest first: a folder may import only folders before it (and the top-level modules).
LAYERS = ("scene", "wccg", "modes", "world", "control", "evalsim", "search", "execution", "viz", "apps")
TOP_LEVEL = ("errors", "config", "files")
HEAVY = ("pydrake", "matplotlib", "numba", "dask", "lcm", "nbformat", "tqdm")  # worth deferring to a function
# extension modules compiled at install from the package's own source (setup.py): leaves of the graph
COMPILED = ("pichs_drake.scene.kernels_aot",)


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        rel = p.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The module a dotted import name refers to (its longest known prefix), or None outside the package."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        cand = ".".join(parts[:k])
        if cand in MODULES or cand in COMPILED:
            return cand
    return None


class _Imports(ast.NodeVisitor):
    """Every import of one module: (target module, imported names, inside a function?, line)."""

    def __init__(self, module: str):
        self.module, self.depth, self.found, self.external = module, 0, [], []

    def visit_FunctionDef(self, node):  # noqa: N802
        self.depth += 1
        self.generic_visit(node)
        self.depth -= 1

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_Import(self, node):  # noqa: N802
        for a in node.names:
            t = _resolve(a.name)
            if t is not None:
                self.found.append((t, [], self.depth > 0, node.lineno))
            else:
                self.external.append((a.name.split(".")[0], self.depth > 0))

    def visit_ImportFrom(self, node):  # noqa: N802
        if node.level:  # relative imports are not used in this package
            self.found.append((None, [], self.depth > 0, node.lineno))
            return
        base = node.module or ""
        if _resolve(base) is None:
            self.external.append((base.split(".")[0], self.depth > 0))
            return
        for a in node.names:
            sub = _resolve(f"{base}.{a.name}")
            if sub is not None and sub != _resolve(base):  # a submodule: the edge goes to it
                self.found.append((sub, [], self.depth > 0, node.lineno))
            else:
                self.found.append((_resolve(base), [a.name], self.depth > 0, node.lineno))


def _scan():
    out = {}
    for m, p in MODULES.items():
        tree = ast.parse(p.read_text(), str(p))
        v = _Imports(m)
        v.visit(tree)
        out[m] = (tree, v)
    return out


SCAN = _scan()


def _graph(top_level_only: bool = False) -> nx.DiGraph:
    G = nx.DiGraph()
    G.add_nodes_from(MODULES)
    for m, (_, v) in SCAN.items():
        for t, _, inner, _ in v.found:
            if t is not None and t != m and not (top_level_only and inner):
                G.add_edge(m, t)
    return G


def _folder(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_no_relative_imports():
    bad = [(m, line) for m, (_, v) in SCAN.items() for t, _, _, line in v.found if t is None]
    assert not bad, bad


def test_no_import_cycle_between_modules():
    cycles = list(nx.simple_cycles(_graph()))
    assert not cycles, f"import cycles: {cycles[:5]}"


def test_folders_import_only_lower_layers():
    top = set(TOP_LEVEL) | {"__init__"}
    assert {_folder(m) for m in MODULES} <= set(LAYERS) | top, "a folder outside the layer list"
    bad = []
    for a, b in _graph().edges:
        fa, fb = _folder(a), _folder(b)
        if fa == fb or fb in top:
            continue
        if fa in top or LAYERS.index(fa) < LAYERS.index(fb):
            bad.append(f"{a} -> {b}")
    assert not bad, bad


def test_only_errors_config_and_files_at_top_level():
    assert {m for m in MODULES if m.count(".") == 1 and (PKG / f"{m.split('.')[1]}.py").exists()} == \
        {f"pichs_drake.{n}" for n in TOP_LEVEL}


def test_no_private_names_across_modules():
    """No `from m import _x` of another module, no `module._x`, and no `obj._x` on anything but
    self/cls where `_x` is not defined in the module that uses it."""
    bad = []
    for m, (tree, v) in SCAN.items():
        for t, names, _, line in v.found:
            bad += [f"{m}:{line} imports {t}.{n}" for n in names if n.startswith("_") and t != m]
        own = {n.name for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef))}
        own |= {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
        own |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and isinstance(n.ctx, ast.Store)}
        for n in ast.walk(tree):
            if isinstance(n, ast.Attribute) and n.attr.startswith("_") and not n.attr.startswith("__"):
                base = n.value
                if isinstance(base, ast.Name) and base.id in ("self", "cls"):
                    if n.attr not in own:
                        bad.append(f"{m}:{n.lineno} self.{n.attr} is not defined in this module")
                    continue
                if n.attr not in own:
                    bad.append(f"{m}:{n.lineno} uses {ast.unparse(base)}.{n.attr}")
    assert not bad, "\n".join(bad)


def _heavy_closure() -> dict[str, set[str]]:
    """The heavy libraries that importing a module (its top-level imports, transitively) loads."""
    G = _graph(top_level_only=True)
    own = {m: {e for e, inner in v.external if e in HEAVY and not inner} for m, (_, v) in SCAN.items()}
    return {m: own[m].union(*(own.get(d, set()) for d in nx.descendants(G, m))) for m in MODULES}


def test_imports_inside_functions_defer_a_real_cost():
    """A package module imported inside a function must load a heavy library (Drake, matplotlib,
    ...) that the importing module does not load at its top level; cycles are not a reason."""
    heavy = _heavy_closure()
    bad = [f"{m}:{line} imports {t} inside a function" for m, (_, v) in SCAN.items()
           for t, _, inner, line in v.found if inner and t is not None and not heavy[t] - heavy[m]]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("folder", LAYERS)
def test_every_folder_has_a_docstring(folder):
    init = PKG / folder / "__init__.py"
    assert init.exists() and ast.get_docstring(ast.parse(init.read_text())), folder
