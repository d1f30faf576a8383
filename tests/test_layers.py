"""The package's layers (DESIGN.md section 1): no import cycle, no layer importing a higher one, nothing the root.

For the layers every ``import`` counts, at module level, inside functions and under
``TYPE_CHECKING`` alike: a deferred or type-only import still ties the lower module to the higher
one. For cycles, in the body schema's layers (base, network, robots, schema) every import counts
too; above them, the imports that run when a module is imported (a method that imports a sibling
when called, such as ``ConceptNetwork.save``, and a type named both ways are not import cycles).
The implicit import of a package's ``__init__`` by its submodules counts for neither.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "pmp_schema"

#: Each layer, and the layers it may import besides itself. ``concepts`` knows nothing of bodies;
#: ``network`` knows nothing of robots; the body schema's modules (``schema``) sit on both.
BASE = {"errors", "checks", "files", "jit", "pinocchio_data", "progress"}
SCHEMA = {"schema", "batch", "attempts", "arguments", "modes", "poses", "fields", "kinematics_check", "urdf_report",
          "testing", "recalibration", "continuation", "closest"}
LAYERS: dict[str, set[str]] = {
    "base": set(),
    "network": {"base"},
    "robots": {"base", "network"},
    "schema": {"base", "network", "robots"},
    "maps": {"base", "network", "robots", "schema"},
    "concepts": {"base"},
    "world": {"base", "network", "robots", "schema", "concepts"},
    "actions": {"base", "network", "robots", "schema", "concepts", "world"},
    "reasoning": {"base", "network", "robots", "schema", "maps", "concepts", "world", "actions"},
    "viz": {"base", "network", "robots", "schema", "maps", "concepts", "world", "actions", "reasoning"},
    "top": {"base", "network", "robots", "schema", "maps", "concepts", "world", "actions", "reasoning", "viz"},
}
#: Upward imports made on purpose, each with its reason.
ALLOWED_UP = {
    # ReachabilityMap.page() draws the map with the pictures' page writer, imported only when called.
    ("pmp_schema.maps.page", "pmp_schema.viz"),
}


def _layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "top"  # the root package: its lazy attributes name every layer
    name = parts[1]
    if name in BASE:
        return "base"
    if name in SCHEMA:
        return "schema"
    if name in ("cli", "demos"):
        return "top"
    return name


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _exists(module: str) -> bool:
    p = ROOT.parent.joinpath(*module.split("."))
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def _type_only(tree: ast.Module) -> set[int]:
    """The ids of the import nodes under ``if TYPE_CHECKING:``."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return out


def _imports(path: Path, *, every: bool = True) -> set[str]:
    """The pmp_schema modules that ``path`` imports (the most specific module each import names).

    With ``every`` False, only the imports that run when the module is imported.
    """
    out = set()
    tree = ast.parse(path.read_text(), str(path))
    if every:
        nodes = list(ast.walk(tree))
    else:
        skip = _type_only(tree)
        nodes = [n for n in tree.body if id(n) not in skip]
    for node in nodes:
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "pmp_schema")
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] == "pmp_schema":
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                out.add(sub if _exists(sub) else node.module)
    return out


def _graph(*, every: bool = True) -> dict[str, set[str]]:
    return {_module_name(p): _imports(p, every=every) for p in sorted(ROOT.rglob("*.py"))}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan's algorithm)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _without_root(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    return {k: v for k, v in graph.items() if k != "pmp_schema"}


def test_no_import_cycle() -> None:
    graph = _without_root(_graph(every=False))
    assert len(graph) > 100  # every module was read
    assert _cycles(graph) == []


def test_no_cycle_of_any_import_in_the_body_schema() -> None:
    lower = {"base", "network", "robots", "schema"}
    graph = {m: {i for i in imported if _layer(i) in lower}
             for m, imported in _without_root(_graph()).items() if _layer(m) in lower}
    assert len(graph) > 40
    assert _cycles(graph) == []


def test_no_layer_imports_a_higher_one() -> None:
    bad = []
    for module, imported in _without_root(_graph()).items():
        mine = _layer(module)
        for other in imported:
            theirs = _layer(other)
            if theirs != mine and theirs not in LAYERS[mine] and (module, other) not in ALLOWED_UP:
                bad.append(f"{module} ({mine}) imports {other} ({theirs})")
    assert bad == []


def test_no_module_imports_the_root_package() -> None:
    """``import pmp_schema`` inside the package would load its lazy layers (reasoning, MuJoCo) with it."""
    graph = _without_root(_graph())
    assert sorted(m for m, imported in graph.items() if "pmp_schema" in imported) == []


def test_generic_checks_import_numpy_and_the_errors_only() -> None:
    tree = ast.parse((ROOT / "checks.py").read_text())
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert names <= {"__future__", "math", "numbers", "os", "collections.abc", "pathlib", "numpy", "pmp_schema.errors"}


@pytest.mark.parametrize(("graph", "expected"), [
    ({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}, [["a", "b", "c"]]),
    ({"a": {"b"}, "b": set(), "c": {"b"}}, []),
])
def test_cycle_finder_on_known_graphs(graph: dict[str, set[str]], expected: list[list[str]]) -> None:
    assert _cycles(graph) == expected


def test_layer_rule_catches_an_upward_import(tmp_path: Path) -> None:
    """The rule reads a real module's source: a network module that imports robots is refused."""
    bad = tmp_path / "bad.py"
    bad.write_text("from typing import TYPE_CHECKING\nfrom pmp_schema.robots.body import Body\nimport pmp_schema\n"
                   "if TYPE_CHECKING:\n    from pmp_schema.viz import animate\n")
    imported = _imports(bad)
    assert imported == {"pmp_schema.robots.body", "pmp_schema", "pmp_schema.viz"}
    assert _imports(bad, every=False) == {"pmp_schema.robots.body", "pmp_schema"}
    assert _layer("pmp_schema.robots.body") not in LAYERS[_layer("pmp_schema.network.engine.bound")]
