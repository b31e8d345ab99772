"""The house draws no circle of imports (docs/design.md, "Layers"): every import of fggrl, those inside
functions included, runs downwards, so each module can be read knowing only the ones it imports."""

from __future__ import annotations

import ast
from pathlib import Path

import fggrl

PACKAGE = Path(fggrl.__file__).parent


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def import_graph() -> dict[str, set[str]]:
    """module -> the fggrl modules it imports anywhere in its text. ``from P import m`` where P.m is a module
    is an edge to P.m alone (the package's own __init__ runs, but it is not what the importer reads)."""
    modules = _modules()
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[:len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in modules]
                targets = subs if len(subs) == len(node.names) else [*subs, base]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            graph[name] |= {t for t in targets if t in modules and t != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            v, edges = work[-1]
            for w in edges:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        component.append(w)
                        if w == v:
                            break
                    if len(component) > 1:
                        out.append(sorted(component))
    return out


def test_the_finder_finds_a_circle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_module_of_fggrl_imports_itself_through_others():
    found = cycles(import_graph())
    assert not found, "circles of imports: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_kernel_and_the_model_know_nothing_of_the_machines_the_robots_or_the_log():
    graph = import_graph()
    for name, imports in graph.items():
        if name.startswith(("fggrl.kernel", "fggrl.model")):
            above = {m for m in imports if m.startswith(("fggrl.runtime", "fggrl.commands", "fggrl.backends",
                                                          "fggrl.log", "fggrl.agents", "fggrl.batch.runner"))}
            assert not above, f"{name} imports {sorted(above)}"
