"""No import circles inside the package, and no arrow from a lower layer up: every
``import`` of an interfacelab module, at the top of a file or inside a function, is an
edge; the graph must have no cycle, and each module imports only its own layer or lower
ones (:data:`LAYERS`, as docs/architecture.md draws them)."""

from __future__ import annotations

import ast
from pathlib import Path

import interfacelab

ROOT = Path(interfacelab.__file__).parent


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the interfacelab modules it imports (function-local imports included)."""
    files = {module_name(f): f for f in ROOT.rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names: list[str] = []
            if isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from .x import y
                    anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*anchor, base] if base else anchor)
                names = [base] + [f"{base}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for name in names:
                if name in files and name != mod:
                    graph[mod].add(name)
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components with more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_sees_the_imports_it_should():
    graph = import_graph()
    assert len(graph) > 60
    assert "interfacelab.io.hdf5" in graph["interfacelab.io.trajectory"]
    # a function-local import counts: the CLI imports its use cases in the command bodies
    assert "interfacelab.workflows.simulate" in graph["interfacelab.cli.simulate"]


def test_no_import_circles_inside_the_package():
    circles = strongly_connected(import_graph())
    assert circles == [], "import circles: " + "; ".join(" <-> ".join(c) for c in circles)


def test_a_circle_would_be_found():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert strongly_connected(graph) == [["a", "b", "c"]]


#: The layers, lowest first: (name, module prefixes).  A module may import its own layer and
#: the ones below it, never one above.
LAYERS = (
    (
        "foundations",
        (
            "interfacelab._json",
            "interfacelab._version",
            "interfacelab.errors",
            "interfacelab.validation",
            "interfacelab.limits",
            "interfacelab.parameters",
            "interfacelab.choices",
            "interfacelab.data",
            "interfacelab.progress",
            "interfacelab.signals",
            "interfacelab.threads",
        ),
    ),
    ("library", ("interfacelab.models", "interfacelab.analysis", "interfacelab.extract")),
    ("files and figures", ("interfacelab.io", "interfacelab.plot")),
    ("use cases", ("interfacelab.workflows", "interfacelab.sweep")),
    ("public API", ("interfacelab.api", "interfacelab.results")),
    ("command line", ("interfacelab.cli", "interfacelab.__main__")),
)


def layer_of(module: str) -> int:
    if module == "interfacelab":  # the package's lazy __init__ exposes the public API
        return 4
    for i, (_, prefixes) in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    raise AssertionError(f"{module} is in no layer: add it to LAYERS (and docs/architecture.md)")


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    return sorted(
        f"{m} ({LAYERS[layer_of(m)][0]}) -> {d} ({LAYERS[layer_of(d)][0]})"
        for m, deps in graph.items()
        for d in deps
        if layer_of(d) > layer_of(m)
    )


def test_every_module_has_a_layer_and_no_import_points_up():
    found = upward_imports(import_graph())
    assert found == [], "imports from a lower layer up: " + "; ".join(found)


def test_an_upward_import_would_be_found():
    graph = {"interfacelab.models.voronoi": {"interfacelab.io.hdf5"}, "interfacelab.io.hdf5": set()}
    assert upward_imports(graph) == [
        "interfacelab.models.voronoi (library) -> interfacelab.io.hdf5 (files and figures)"
    ]
