"""Imports point down only: no import circle among the project's modules, with the imports
inside functions counted as edges too (they hide circles otherwise), and at most
``MAX_LATE`` imports of project modules inside functions, each with its reason on its line or
the line above (an optional package or a measured start-up cost, docs/architecture.md).

Edges: every ``import``/``from ... import`` of a project module outside ``if TYPE_CHECKING:``
(those never run), and a string constant that names a project module, ``pkg.mod`` or
``pkg.mod:attr`` (``COMMANDS`` of ``bench.cli`` loads its modules by name, and the method
registry its parameter models)."""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.test_packaging import installed_roots

ROOT = Path(__file__).resolve().parents[1]
MAX_LATE = 10


@dataclass(frozen=True)
class Edge:
    source: str
    target: str
    line: int
    late: bool  # inside a function
    reason: str  # the comment on the import's line or the line above ("" if none)


def project_modules(root: Path) -> dict[str, Path]:
    """Dotted name -> file, for every module under the installed packages."""
    out = {}
    for pkg in installed_roots(root):
        for f in sorted(pkg.rglob("*.py")):
            parts = list(f.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = f
    return out


def _owner(name: str, mods: dict[str, Path]) -> str | None:
    """The project module ``name`` is or lives in (``pkg.mod.attr`` -> ``pkg.mod``)."""
    while name and name not in mods:
        name = name.rpartition(".")[0]
    return name or None


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _targets(node: ast.Import | ast.ImportFrom, package: str) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = node.module or ""
    if node.level:
        up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
        base = ".".join([*up, *([base] if base else [])])
    return [f"{base}.{a.name}" for a in node.names] + [base]


def _reason(lines: list[str], line: int) -> str:
    here = lines[line - 1]
    if "#" in here:
        return here.split("#", 1)[1].strip()
    above = lines[line - 2].strip() if line >= 2 else ""
    return above[1:].strip() if above.startswith("#") else ""


def module_edges(name: str, path: Path, mods: dict[str, Path]) -> list[Edge]:
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    edges: list[Edge] = []

    def add(target: str | None, node: ast.stmt | ast.expr, late: bool) -> None:
        if target and target != name:
            edges.append(Edge(name, target, node.lineno, late, _reason(lines, node.lineno)))

    def visit(node: ast.AST, late: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                for c in child.orelse:
                    visit(c, late)
                continue
            if isinstance(child, ast.Import | ast.ImportFrom):
                owners = {_owner(t, mods) for t in _targets(child, package)} - {None}
                # ``from pkg import mod``: the edge is to mod (pkg only when nothing else)
                deepest = {o for o in owners if not any(p.startswith(f"{o}.") for p in owners)}
                for target in sorted(deepest):
                    add(target, child, late)
            elif isinstance(child, ast.Constant) and isinstance(child.value, str):
                named = child.value.partition(":")[0]  # "pkg.mod" or "pkg.mod:attr"
                if named in mods:
                    add(named, child, late)
            visit(child, late or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef))

    visit(ast.parse(text), False)
    return edges


def all_edges(root: Path) -> list[Edge]:
    mods = project_modules(root)
    return [e for name, path in mods.items() for e in module_edges(name, path, mods)]


def cycles(edges: list[Edge]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        graph.setdefault(e.source, set()).add(e.target)
        graph.setdefault(e.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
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
    return out


def late_imports(edges: list[Edge], mods: dict[str, Path]) -> list[Edge]:
    """Function-level import statements of project modules (one per statement)."""
    seen: dict[tuple[str, int], Edge] = {}
    for e in edges:
        if e.late and e.target in mods and (e.source, e.line) not in seen:
            line = mods[e.source].read_text(encoding="utf-8").splitlines()[e.line - 1]
            if line.lstrip().startswith(("import ", "from ")):
                seen[(e.source, e.line)] = e
    return list(seen.values())


def test_no_import_circle_among_the_project_modules() -> None:
    edges = all_edges(ROOT)
    assert len({e.source for e in edges}) > 100  # the walk saw the project
    assert cycles(edges) == []


@pytest.mark.xfail(
    strict=True, reason="function-level imports of the modules issue 26 C/E rewrite: next"
)
def test_few_function_level_imports_each_with_its_reason() -> None:
    mods = project_modules(ROOT)
    late = late_imports(all_edges(ROOT), mods)
    where = [f"{mods[e.source].relative_to(ROOT)}:{e.line} -> {e.target}" for e in late]
    assert len(late) <= MAX_LATE, "\n".join(where)
    assert [w for w, e in zip(where, late, strict=True) if len(e.reason.split()) < 3] == []


def test_the_walk_sees_late_imports_and_circles(tmp_path: Path) -> None:
    (tmp_path / "pyproject.toml").write_text(
        '[tool.setuptools.packages.find]\ninclude = ["pkg*"]\n', encoding="utf-8"
    )
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg.b import x\n")
    (pkg / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.c import T\n"
        "def f():\n    # optional: costs a second\n    from pkg import c\n    return c\n"
    )
    (pkg / "c.py").write_text("MODULES = ('pkg.a:main',)\n")  # loaded by name: an edge to pkg.a
    edges = all_edges(tmp_path)
    assert cycles(edges) == [["pkg.a", "pkg.b", "pkg.c"]]
    mods = project_modules(tmp_path)
    (late,) = late_imports(edges, mods)
    assert (late.source, late.target, late.reason) == ("pkg.b", "pkg.c", "optional: costs a second")
    (pkg / "c.py").write_text("MODULES = ()\n")
    assert cycles(all_edges(tmp_path)) == []
