"""The layout the project promises a maintainer: layers that import only downwards, modules
and functions short enough to hold in mind, no import cycle, every module with its own test
file, command modules that only print.

These read the source as text (``ast``): they fail the moment a change breaks the rule.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ("model", "planner", "skidsteer")
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 600
MAX_COMMAND_MODULE_LINES = 200


def _modules(*dirs: str) -> list[Path]:
    return sorted(p for d in dirs for p in (ROOT / d).rglob("*.py"))


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _imports(tree: ast.Module, path: Path) -> list[tuple[str, list[str]]]:
    """(absolute module, imported names) of every import in a module, relative ones resolved."""
    pkg = {"model": "skidsteer.model", "planner": "skidsteer.planner"}.get(path.relative_to(ROOT).parts[0], "skidsteer")
    sub = path.relative_to(ROOT).parts[1:-1]
    base = ".".join([pkg, *sub])
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:
                parts = base.split(".")
                parts = parts[: len(parts) - node.level + 1]
                mod = ".".join(parts + ([mod] if mod else []))
            out.append((mod, [a.name for a in node.names]))
    return out


def test_no_function_is_longer_than_80_lines():
    long = []
    for p in _modules(*LIBRARY):
        for node in ast.walk(_tree(p)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines:\n" + "\n".join(long)


def test_no_module_is_longer_than_600_lines():
    big = [f"{p.relative_to(ROOT)} ({n} lines)" for p in _modules(*LIBRARY)
           if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES]
    assert not big, f"modules over {MAX_MODULE_LINES} lines:\n" + "\n".join(big)


# where a module's tests live: tests/model mirrors model/, tests/planner mirrors planner/, and
# tests/cli holds the command line's package skidsteer/ (its commands and library modules)
TEST_MIRROR = {"model": "tests/model", "planner": "tests/planner", "skidsteer": "tests/cli"}


def _test_files_of(path: Path) -> list[Path]:
    rel = path.relative_to(ROOT)
    top = ROOT / TEST_MIRROR[rel.parts[0]]
    where = top.joinpath(*rel.parts[1:-1]) if rel.parts[0] != "skidsteer" else top
    return sorted(where.rglob(f"test_{path.stem}.py")) + sorted(where.rglob(f"test_{path.stem}_*.py"))


def test_every_module_has_its_own_test_file():
    """``model/x/y.py`` is tested in ``tests/model/x/test_y.py`` (or ``test_y_<aspect>.py``);
    the command line's modules anywhere under ``tests/cli``. Private modules (``_name.py``)
    are tested through the modules that use them."""
    missing = [f"{p.relative_to(ROOT)} (expected {TEST_MIRROR[p.relative_to(ROOT).parts[0]]}/.../test_{p.stem}.py)"
               for p in _modules(*LIBRARY) if not p.stem.startswith("_") and not _test_files_of(p)]
    assert not missing, "modules without a test file of their own name:\n" + "\n".join(missing)


def test_command_modules_are_short_printers():
    big = [f"{p.relative_to(ROOT)} ({n} lines)" for p in _modules("skidsteer/commands")
           if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_COMMAND_MODULE_LINES]
    assert not big, "command modules over 200 lines:\n" + "\n".join(big)


def test_library_never_imports_the_command_line():
    bad = []
    for p in _modules(*LIBRARY):
        rel = p.relative_to(ROOT)
        if rel.parts[:2] == ("skidsteer", "commands") or rel.as_posix() in ("skidsteer/cli.py", "skidsteer/__main__.py"):
            continue
        for mod, names in _imports(_tree(p), p):
            if mod == "skidsteer.cli" or mod.startswith("skidsteer.commands") or (mod == "skidsteer" and {"cli", "commands"} & set(names)):
                bad.append(f"{rel} imports {mod} {names}")
    assert not bad, "\n".join(bad)


def test_no_command_imports_a_private_name_of_another_command():
    bad = []
    for p in _modules("skidsteer/commands"):
        for mod, names in _imports(_tree(p), p):
            if mod.startswith("skidsteer.commands.") and not mod.endswith("._common"):
                bad += [f"{p.name} imports {mod}.{n}" for n in names if n.startswith("_")]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("layer, forbidden", [("model", ("skidsteer.planner", "skidsteer.commands", "skidsteer.cli"))])
def test_model_does_not_import_the_planner(layer, forbidden):
    bad = []
    for p in _modules(layer):
        for mod, _ in _imports(_tree(p), p):
            if mod.startswith(forbidden):
                bad.append(f"{p.relative_to(ROOT)} imports {mod}")
    assert not bad, "\n".join(bad)


def test_the_checks_above_can_fail(tmp_path):
    """The import resolver sees a relative import of the command line from the library."""
    src = tmp_path / "x.py"
    src.write_text("from ..commands import compare\nfrom .._x import y\n")
    fake = ROOT / "skidsteer" / "sub" / "x.py"
    mods = _imports(ast.parse(src.read_text()), fake)
    assert ("skidsteer.commands", ["compare"]) in mods


PACKAGES = {"model": "skidsteer.model", "planner": "skidsteer.planner", "scenarios": "skidsteer.scenarios", "skidsteer": "skidsteer"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT)
    parts = [PACKAGES[rel.parts[0]], *rel.parts[1:-1]]
    if rel.name != "__init__.py":
        parts.append(rel.stem)
    return ".".join(parts)


def _import_graph() -> dict[str, set[str]]:
    """Module -> the project's modules it imports, anywhere in it (inside functions too).

    ``from pkg import name`` imports ``pkg`` and, where ``pkg.name`` is a module, that module;
    ``import a.b.c`` imports ``a``, ``a.b`` and ``a.b.c``.
    """
    paths = _modules(*PACKAGES)
    names = {_module_name(p) for p in paths}
    graph: dict[str, set[str]] = {}
    for p in paths:
        me = _module_name(p)
        deps: set[str] = set()
        for mod, imported in _imports(_tree(p), p):
            parts = mod.split(".")
            deps |= {".".join(parts[:k]) for k in range(1, len(parts) + 1)}
            deps |= {f"{mod}.{n}" for n in imported}
        graph[me] = {d for d in deps if d in names and d != me and not me.startswith(d + ".")}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        x = stack.pop()
                        on.discard(x)
                        comp.append(x)
                        if x == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
            elif w not in index:
                index[w] = low[w] = len(index)
                stack.append(w)
                on.add(w)
                work.append((w, iter(sorted(graph.get(w, ())))))
            elif w in on:
                low[v] = min(low[v], index[w])
    return out


def test_no_import_cycles():
    """No two modules of the project import each other, directly or through others, counting
    the imports inside functions (which hide a cycle from the interpreter, not from a reader)."""
    cycles = _cycles(_import_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_the_cycle_finder_finds_cycles():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": {"e"}, "f": {"g"}, "g": {"f"}}
    assert sorted(_cycles(g)) == [["a", "b", "c"], ["f", "g"]]
    graph = _import_graph()
    assert "skidsteer.model.params" in graph["skidsteer.model.params_file"]  # a function-level import is seen too
