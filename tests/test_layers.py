"""The layers of docs/architecture.md hold: checked by static analysis of every import in the code.

Every ``.py`` under ``sdm_env/``, ``agents/`` and ``benchmarks/`` is parsed (nothing is imported); imports inside
functions count, and so do module names given as strings (``importlib.import_module("sdm_env.fom.cli")``, a
Gymnasium ``entry_point``), since they are imports made later. Checked:

- the layer order (a module imports only its own layer or the layers the table below allows);
- ``envs`` and ``dynamics`` never import ``fom``; ``aero`` imports nothing above it;
- no import cycle between modules, nor between packages (``sdm_env.envs`` → ``sdm_env.controllers`` →
  ``sdm_env.envs`` is a cycle even when no single module closes it);
- no private name (leading underscore) taken from another module, by ``from m import _x`` or ``m._x``
  (private *modules* such as ``sdm_env._jit`` are fine to import: the underscore there marks them as not part
  of the public API, not as internal to one file).
"""

from __future__ import annotations

import ast
import functools
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TREES = ("sdm_env", "agents", "benchmarks")

# Layer of a module: the longest matching prefix wins.
LAYER_OF = {
    "sdm_env._jit": "base",
    "sdm_env._version": "base",
    "sdm_env._plot": "base",
    "sdm_env._layout": "base",
    "sdm_env._argtypes": "base",
    "sdm_env._cachedir": "base",
    "sdm_env.aero": "aero",
    "sdm_env.fom": "fom",
    "sdm_env.dynamics": "dynamics",
    "sdm_env.controllers": "controllers",
    "sdm_env.envs": "envs",
    "sdm_env.validation": "validation",
    "sdm_env": "app",  # the package root (registers the envs) and the console entry that wires every layer's CLI
    "agents": "agents",
    "benchmarks": "benchmarks",
}
# What each layer may import (besides itself). Bottom to top: base < aero < dynamics < controllers < envs < app;
# fom is an offline tool beside the runtime layers that writes aero's database format; validation compares aero's
# models with fom's runs (above both, beside the runtime layers); agents use the public env API (and the reference
# controllers); benchmarks measure any layer.
ALLOWED = {
    "base": set(),
    "aero": {"base"},
    "fom": {"base", "aero"},
    "dynamics": {"base", "aero"},
    "controllers": {"base", "aero", "dynamics"},
    "envs": {"base", "aero", "dynamics", "controllers"},
    "validation": {"base", "aero", "fom"},
    "app": {"base", "aero", "fom", "validation", "dynamics", "controllers", "envs"},
    "agents": {"base", "app", "envs", "controllers"},
    "benchmarks": {"base", "aero", "fom", "validation", "dynamics", "controllers", "envs", "app"},
}


@dataclass(frozen=True)
class Edge:
    src: str  # importing module
    dst: str  # imported module
    where: str  # "path:line"


@dataclass(frozen=True)
class PrivateUse:
    src: str
    module: str
    name: str
    where: str


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer(module: str) -> str:
    best = ""
    for prefix in LAYER_OF:
        if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > len(best):
            best = prefix
    return LAYER_OF[best]


class _Analyser(ast.NodeVisitor):
    """Imports, string module references and private-name uses of one module."""

    def __init__(self, name: str, is_package: bool, modules: set[str], where: str) -> None:
        self.name, self.is_package, self.modules, self.where = name, is_package, modules, where
        self.edges: list[Edge] = []
        self.private: list[PrivateUse] = []
        self.module_aliases: dict[str, str] = {}  # local name -> internal module it is bound to

    def _base(self, level: int, module: str | None) -> str:
        if level == 0:
            return module or ""
        package = self.name.split(".") if self.is_package else self.name.split(".")[:-1]
        package = package[: len(package) - (level - 1)]
        return ".".join(package + ([module] if module else []))

    def _add(self, dst: str, node: ast.AST) -> None:
        if dst in self.modules and dst != self.name:
            self.edges.append(Edge(self.name, dst, f"{self.where}:{getattr(node, 'lineno', 0)}"))

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self._add(alias.name, node)
            if alias.asname and alias.name in self.modules:
                self.module_aliases[alias.asname] = alias.name
            elif not alias.asname and alias.name.split(".")[0] in {m.split(".")[0] for m in self.modules}:
                self.module_aliases.setdefault(alias.name.split(".")[0], alias.name.split(".")[0])

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        base = self._base(node.level, node.module)
        for alias in node.names:
            full = f"{base}.{alias.name}" if base else alias.name
            if full in self.modules:  # a submodule
                self._add(full, node)
                self.module_aliases[alias.asname or alias.name] = full
            else:
                self._add(base, node)
                if base in self.modules and _is_private(alias.name) and base != self.name:
                    self.private.append(PrivateUse(self.name, base, alias.name, f"{self.where}:{node.lineno}"))
        self.generic_visit(node)

    def visit_Attribute(self, node: ast.Attribute) -> None:
        if isinstance(node.value, ast.Name) and node.value.id in self.module_aliases and _is_private(node.attr):
            module = self.module_aliases[node.value.id]
            if f"{module}.{node.attr}" not in self.modules and module != self.name:
                self.private.append(PrivateUse(self.name, module, node.attr, f"{self.where}:{node.lineno}"))
        self.generic_visit(node)

    def visit_Constant(self, node: ast.Constant) -> None:
        # "pkg.module" or "pkg.module:attr": a module named in a string (import_module, entry points)
        if isinstance(node.value, str) and node.value[:1].isalpha() and " " not in node.value:
            target = node.value.split(":", 1)[0]
            if target in self.modules:
                self._add(target, node)


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def analyse_source(source: str, name: str, modules: set[str], *, is_package: bool = False, where: str = "<src>"):
    an = _Analyser(name, is_package, modules, where)
    an.visit(ast.parse(source))
    return an.edges, an.private


@functools.lru_cache(maxsize=1)
def analyse_tree() -> tuple[dict[str, Path], list[Edge], list[PrivateUse]]:
    files = {}
    for tree in TREES:
        for path in sorted((ROOT / tree).rglob("*.py")):
            if "__pycache__" not in path.parts:
                files[module_name(path, ROOT)] = path
    modules = set(files)
    edges: list[Edge] = []
    private: list[PrivateUse] = []
    for name, path in files.items():
        e, p = analyse_source(path.read_text(encoding="utf-8"), name, modules, is_package=path.name == "__init__.py",
                              where=str(path.relative_to(ROOT)))
        edges += e
        private += p
    return files, edges, private


def _report(title: str, lines: list[str]) -> str:
    return f"{title} ({len(lines)}):\n  " + "\n  ".join(sorted(set(lines)))


# -- the analyser itself ------------------------------------------------------------------------------------------
def test_analyser_sees_lazy_string_relative_and_private_imports():
    modules = {"pkg", "pkg.a", "pkg.b", "pkg.sub", "pkg.sub.c"}
    src = (
        "import importlib\n"
        "from . import b as _b\n"
        "def f():\n"
        "    from pkg.sub import c\n"
        "    importlib.import_module('pkg.sub')\n"
        "    from pkg.b import _hidden\n"
        "    return _b._secret, c.public\n"
    )
    edges, private = analyse_source(src, "pkg.a", modules)
    assert {e.dst for e in edges} == {"pkg.b", "pkg.sub", "pkg.sub.c"}
    assert {(p.module, p.name) for p in private} == {("pkg.b", "_hidden"), ("pkg.b", "_secret")}


def test_the_tree_is_seen():
    files, edges, _ = analyse_tree()
    assert {"sdm_env.aero.registry", "sdm_env.envs.functional", "agents.train", "benchmarks.bench_env"} <= set(files)
    # a lazy import inside a function and a module named in a string are both found
    pairs = {(e.src, e.dst) for e in edges}
    assert ("sdm_env.aero.registry", "sdm_env.aero.analytic") in pairs
    assert ("sdm_env.cli", "sdm_env.fom.cli") in pairs
    assert all(layer(m) in ALLOWED for m in files)


# -- the rules ----------------------------------------------------------------------------------------------------
def test_envs_and_dynamics_never_import_fom():
    _, edges, _ = analyse_tree()
    bad = [f"{e.where}: {e.src} imports {e.dst}" for e in edges
           if layer(e.src) in ("envs", "dynamics") and layer(e.dst) == "fom"]
    assert not bad, _report("envs/dynamics importing fom", bad)


@pytest.mark.parametrize("src_layer", sorted(ALLOWED))
def test_layers_point_down(src_layer):
    _, edges, _ = analyse_tree()
    bad = [f"{e.where}: {e.src} ({layer(e.src)}) imports {e.dst} ({layer(e.dst)})" for e in edges
           if layer(e.src) == src_layer and layer(e.dst) != src_layer and layer(e.dst) not in ALLOWED[src_layer]]
    assert not bad, _report(f"imports from layer '{src_layer}' to a layer it may not use", bad)


def _cycles(edges: list[Edge]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        graph.setdefault(e.src, set()).add(e.dst)
        graph.setdefault(e.dst, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_cycle_finder():
    e = [Edge("a", "b", ""), Edge("b", "c", ""), Edge("c", "a", ""), Edge("c", "d", ""), Edge("d", "e", "")]
    assert _cycles(e) == [["a", "b", "c"]]
    assert _cycles(e[1:]) == []


def test_no_import_cycles():
    _, edges, _ = analyse_tree()
    lines = []
    for comp in _cycles(edges):
        members = set(comp)
        inner = [f"{e.src} -> {e.dst} ({e.where})" for e in edges if e.src in members and e.dst in members]
        lines.append(" | ".join(sorted(inner)))
    assert not lines, _report("import cycles (each: the imports inside one cycle)", lines)


def test_no_private_names_across_modules():
    _, _, private = analyse_tree()
    bad = [f"{p.where}: {p.src} uses {p.module}.{p.name}" for p in private]
    assert not bad, _report("private names used across modules", bad)


def package_of(module: str, files: dict[str, Path]) -> str:
    """The package a module belongs to at the second level (``sdm_env.aero.kernels`` → ``sdm_env.aero``);
    top-level trees (``agents``, ``benchmarks``) are one package each, as is the package root with its CLI."""
    parts = module.split(".")
    if parts[0] != "sdm_env":
        return parts[0]
    if len(parts) >= 2 and files.get(".".join(parts[:2]), Path()).name == "__init__.py":
        return ".".join(parts[:2])
    return module if layer(module) == "base" else "sdm_env"


def test_no_package_cycles():
    files, edges, _ = analyse_tree()
    pkg_edges = [Edge(package_of(e.src, files), package_of(e.dst, files), f"{e.src} -> {e.dst} ({e.where})")
                 for e in edges if package_of(e.src, files) != package_of(e.dst, files)]
    lines = []
    for comp in _cycles(pkg_edges):
        members = set(comp)
        inner = [f"{e.src} -> {e.dst}: {e.where}" for e in pkg_edges if e.src in members and e.dst in members]
        lines.append(" | ".join(sorted(inner)))
    assert not lines, _report("package cycles (each: the module imports that close it)", lines)
