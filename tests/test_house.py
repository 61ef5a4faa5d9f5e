"""The house (issue 30): modules a reader can take in, and imports that form no cycle."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("wbc", "sim")
MAX_LINES = 400


def modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


def _statements(tree, lazy: bool):
    """The import statements: at import time only, or also those inside functions."""
    todo = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and not lazy:
            continue
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            todo.extend(node.orelse)  # for the type checker only: never imported when run
            continue
        yield node
        todo.extend(ast.iter_child_nodes(node))


def imports(name: str, path: Path, known: set[str], lazy: bool = True) -> set[str]:
    """The modules of ``known`` that ``name`` imports (``lazy``: inside functions too)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in _statements(ast.parse(path.read_text(), str(path)), lazy):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*up, base] if base else up)
            # "from pkg import mod" imports the module pkg.mod where there is one
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
            ]
        else:
            continue
        for target in targets:
            while target and target not in known:  # a name inside a module: that module
                target = target.rpartition(".")[0]
            if target and target != name:
                out.add(target)
    return out


def test_no_module_is_over_400_lines():
    long = {n: len(p.read_text().splitlines()) for n, p in modules().items()}
    assert {n: k for n, k in long.items() if k > MAX_LINES} == {}


def cycles(lazy: bool) -> list[list[str]]:
    """The import cycles between modules (a package's ``__init__`` re-exporting its own
    modules excepted): each strongly connected component of the import graph."""
    found = modules()
    graph = {n: imports(n, p, set(found), lazy) for n, p in found.items()}
    # a package's __init__ importing its own submodules is how it exports them, not a cycle
    for n in graph:
        if found[n].name == "__init__.py":
            graph[n] = {m for m in graph[n] if not m.startswith(n + ".")}
    # importing a package runs its __init__: an edge to the package is an edge to its __init__
    index, low, stack, on, components, counter = {}, {}, [], set(), [], [0]  # Tarjan

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return sorted(components)


def test_no_import_cycle_at_import_time():
    assert cycles(lazy=False) == []


def test_no_import_cycle_through_imports_inside_functions_either():
    """The engine's task rows had one (a task asked wbc.backends.rows for its rows, whose kind
    table imported the task classes): the tasks now declare their engine kind and fields."""
    assert cycles(lazy=True) == []


@pytest.mark.parametrize("module", ["sim.recorder", "sim.hybrid", "sim.toe.phases"])
def test_the_recorder_and_the_phase_machinery_do_not_import_a_scenario(module):
    found = modules()
    assert not {m for m in imports(module, found[module], set(found)) if m.startswith("sim.human")}


def test_the_recorder_knows_no_scenario():
    """Issue 30: the recorder imported the human foot (an import cycle) and built its columns
    and summary keys; a scenario now hands it its own (sim.recorder.Scenario)."""
    text = (ROOT / "sim" / "recorder.py").read_text().lower()
    assert "human" not in text and "heel" not in text
