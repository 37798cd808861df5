"""The package's import structure: no import cycle between seqopt's modules or between its
parts (the subpackages and the top-level modules).

The graph is built from the source with :mod:`ast`, so it holds every import a module
makes, at its top or inside a function, whether or not a test happens to run it. The
package's own ``seqopt/__init__.py`` is the public facade that imports the parts; a part
that imported it back would close a cycle, so edges into it count like any other.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "seqopt"


def _modules(package: Path) -> dict[str, tuple[Path, bool]]:
    """Dotted module name -> (file, whether it is a package's ``__init__``)."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        out[".".join(parts)] = (path, is_package)
    return out


def _imported(module: str, is_package: bool, node, modules) -> list[str]:
    """The package's modules an import statement of ``module`` loads."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        if node.level:
            base = module.split(".") if is_package else module.split(".")[:-1]
            base = base[:len(base) - node.level + 1]
            target = ".".join(base + ([node.module] if node.module else []))
        else:
            target = node.module
        # ``from pkg import name`` loads pkg.name when that is a module, else pkg
        names = [f"{target}.{a.name}" if f"{target}.{a.name}" in modules else target
                 for a in node.names]
    out = []
    for name in names:
        if name.split(".")[0] != module.split(".")[0]:
            continue
        while name not in modules:
            name = name.rsplit(".", 1)[0]
        out.append(name)
    return out


def import_graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (anywhere in its source)."""
    modules = _modules(package)
    graph = {name: set() for name in modules}
    for name, (path, is_package) in modules.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[name].update(t for t in _imported(name, is_package, node, modules)
                                   if t != name)
    return graph


def part_of(module: str) -> str:
    """The part a module belongs to: its subpackage (``seqopt.model``) or itself
    (``seqopt.statics``)."""
    parts = module.split(".")
    return ".".join(parts[:2])


def part_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The module graph folded onto the parts, the root package left out (it is the facade
    that imports the parts)."""
    out: dict[str, set[str]] = {}
    for module, targets in graph.items():
        if "." not in module:
            continue
        src = part_of(module)
        out.setdefault(src, set())
        out[src].update(part_of(t) for t in targets if part_of(t) != src)
    return out


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes (first == last), or None."""
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if colour.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if colour.get(nxt) is None:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        colour[node] = 2
        return None

    for node in sorted(graph):
        if colour.get(node) is None:
            found = visit(node)
            if found:
                return found
    return None


def test_cycle_finder_finds_a_cycle_and_accepts_a_tree():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_a_cycle_through_an_import_inside_a_function_is_found(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "top.py").write_text("from pkg.sub import low\n")
    (pkg / "sub" / "low.py").write_text("def f():\n    from pkg import top\n    return top\n")
    graph = import_graph(pkg)
    assert graph["pkg.top"] == {"pkg.sub.low"} and graph["pkg.sub.low"] == {"pkg.top"}
    assert find_cycle(graph) == ["pkg.sub.low", "pkg.top", "pkg.sub.low"]
    assert find_cycle(part_graph(graph)) == ["pkg.sub", "pkg.top", "pkg.sub"]


def test_graph_holds_the_packages_imports():
    graph = import_graph()
    assert "seqopt.model.mesh" in graph["seqopt.statics"]
    assert "seqopt.model.rest" in graph["seqopt.model.dynamics"]
    assert "seqopt.statics" not in graph["seqopt.model.dynamics"]


def test_modules_import_no_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_parts_import_no_cycle():
    cycle = find_cycle(part_graph(import_graph()))
    assert cycle is None, "import cycle between parts: " + " -> ".join(cycle)


@pytest.mark.parametrize("part", ["seqopt.physics", "seqopt.schema"])
def test_physics_and_schema_sit_below_the_model(part):
    # the physics functions and the file schemas know nothing of meshes, runs or outputs
    below = {"seqopt.physics", "seqopt.schema", "seqopt.errors"}
    reached = part_graph(import_graph())[part]
    assert reached <= below, f"{part} imports {sorted(reached - below)}"
