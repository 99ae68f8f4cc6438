"""Every package the code imports is declared in pyproject.toml (issue 25, item 8).

A package that arrives only because another one depends on it (``ruamel.yaml`` through
rasterio's tools, Pillow through matplotlib) disappears the day that package drops it. The
imports are read from the source (``ast``), mapped to their distributions and checked against
``[project] dependencies`` (the library and the command line), plus the ``test`` extra (tests,
benchmarks) and the other extras for imports guarded by ``except ImportError`` (an optional
feature that says how to get it).
"""

from __future__ import annotations

import ast
import importlib.metadata as md
import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ("model", "planner", "skidsteer", "scenarios")
OTHER = ("tests", "benchmarks", "docs")
OWN = {"skidsteer", "model", "planner", "scenarios", "conftest", "chapter_reference", "cli_inprocess", "headless_chromium", "_checkout", "husky_intervals", "run_mutation", "effect_ctx", "world_files", "pose_tables"}
# import name -> distribution, for packages that need not be installed here (optional extras)
KNOWN = {"PIL": "pillow", "ruamel": "ruamel.yaml", "bokeh": "bokeh", "cosmic_ray": "cosmic-ray", "lmfit": "lmfit",
         "mcap": "mcap", "mcap_ros2": "mcap-ros2-support", "geojson": "geojson", "yaml": "pyyaml"}


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _requirement_names(req: str) -> set[str]:
    """The distribution a requirement names, plus those its extras pull in (``dask[distributed]``
    declares ``distributed``: read from the installed package's own metadata)."""
    m = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[([^\]]*)\])?", req)
    names = {_norm(m.group(1))}
    for extra in filter(None, (e.strip() for e in (m.group(2) or "").split(","))):
        try:
            requires = md.requires(m.group(1)) or []
        except md.PackageNotFoundError:
            continue
        names |= {_norm(re.match(r"[A-Za-z0-9][A-Za-z0-9._-]*", r).group(0)) for r in requires
                  if re.search(rf"extra\s*==\s*['\"]{re.escape(extra)}['\"]", r)}
    return names


def _declared() -> tuple[set[str], dict[str, set[str]]]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = {k: set().union(*(_requirement_names(r) for r in v)) for k, v in project.get("optional-dependencies", {}).items()}
    return set().union(*(_requirement_names(r) for r in project["dependencies"])), extras


_PACKAGES = md.packages_distributions()  # import name -> distributions (slow: read once)


def _distribution(top: str) -> str:
    if top in KNOWN:
        return _norm(KNOWN[top])
    dists = _PACKAGES.get(top)
    return _norm(dists[0]) if dists else _norm(top)


def _guarded(tree: ast.Module) -> set[int]:
    """Line numbers of imports inside ``try: ... except ImportError`` (or ModuleNotFoundError)."""
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try):
            caught = {getattr(h.type, "id", None) for h in node.handlers} | {
                getattr(e, "id", None) for h in node.handlers if isinstance(h.type, ast.Tuple) for e in h.type.elts}
            if caught & {"ImportError", "ModuleNotFoundError"}:
                lines |= {n.lineno for b in node.body for n in ast.walk(b) if isinstance(n, (ast.Import, ast.ImportFrom))}
    return lines


def _third_party_imports(dirs) -> list[tuple[str, str, bool]]:
    """(file:line, top-level module, guarded) of every absolute import outside the standard library."""
    out = []
    for d in dirs:
        for path in sorted((ROOT / d).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            guarded = _guarded(tree)
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.split(".")[0]
                    if top in sys.stdlib_module_names or top in OWN:
                        continue
                    out.append((f"{path.relative_to(ROOT)}:{node.lineno}", top, node.lineno in guarded))
    return out


def test_the_scan_sees_the_imports_it_is_about():
    """Not a vacuous pass: the scan finds the transitive-only packages of the issue."""
    tops = {top for _, top, _ in _third_party_imports(LIBRARY)}
    assert {"numpy", "ruamel", "PIL", "rasterio", "rosbags"} <= tops


def test_every_library_import_is_a_dependency():
    required, extras = _declared()
    optional = set().union(*extras.values())
    missing = []
    for where, top, guarded in _third_party_imports(LIBRARY):
        dist = _distribution(top)
        if dist in required or (guarded and dist in optional):
            continue
        missing.append(f"{where}: {top} ({dist}){' guarded but in no extra' if guarded else ''}")
    assert not missing, "imported but not declared in [project] dependencies:\n" + "\n".join(missing)


def test_every_test_benchmark_and_docs_import_is_declared():
    required, extras = _declared()
    allowed = required | extras.get("test", set())
    optional = set().union(*extras.values())
    missing = []
    for where, top, guarded in _third_party_imports(OTHER):
        dist = _distribution(top)
        # tests/mutation and docs/ scripts run outside the suite, with their own extra
        outside = where.startswith(("tests/mutation/", "docs/"))
        if dist in allowed or ((guarded or outside) and dist in optional):
            continue
        missing.append(f"{where}: {top} ({dist})")
    assert not missing, "imported but not declared in pyproject.toml:\n" + "\n".join(missing)
