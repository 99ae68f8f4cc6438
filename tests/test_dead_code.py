"""No dead code in the library (issue 26): vulture finds no function, method, class,
property, import or variable of ``model/``, ``planner/``, ``skidsteer/`` or ``scenarios/``
that nothing uses, except the names ``tests/dead_code_whitelist.py`` lists with their
reason (called by OMPL or Dask, fixed by a protocol, public fields of results)."""

from __future__ import annotations

import ast
from pathlib import Path

import vulture

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ("model", "planner", "skidsteer", "scenarios")
WHITELIST = Path(__file__).with_name("dead_code_whitelist.py")


def _unused(paths: list[str]) -> list[str]:
    v = vulture.Vulture()
    v.scavenge(paths)
    return [f"{Path(i.filename).relative_to(ROOT) if Path(i.filename).is_relative_to(ROOT) else i.filename}:{i.first_lineno} {i.message}"
            for i in v.get_unused_code(min_confidence=60)]


def test_no_dead_code():
    found = _unused([str(ROOT / d) for d in LIBRARY] + [str(WHITELIST)])
    assert not found, "unused code (remove it, or list it with a reason in tests/dead_code_whitelist.py):\n" + "\n".join(found)


def test_every_whitelisted_name_still_exists():
    """A whitelist entry for a name the library no longer has would hide nothing but rot."""
    names = {n.attr for n in ast.walk(ast.parse(WHITELIST.read_text())) if isinstance(n, ast.Attribute)}
    source = "\n".join(p.read_text(encoding="utf-8") for d in LIBRARY for p in (ROOT / d).rglob("*.py"))
    gone = sorted(n for n in names if n not in source)
    assert not gone, f"whitelisted but not in the library: {gone}"


def test_the_check_finds_a_dead_function(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("def used():\n    return 1\n\n\ndef never_called():\n    return 2\n\n\nprint(used())\n")
    found = _unused([str(src)])
    assert len(found) == 1 and "never_called" in found[0]
