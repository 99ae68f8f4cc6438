"""The README's example of the plugin in a user's own OMPL setup runs as printed, uses only
the public API, and is the same code as docs/own_ompl_setup.py (a tested doc)."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import skidsteer

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "own_ompl_setup.py"


def _readme_block() -> str:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    start = readme.index("The plugin in your own OMPL setup")
    begin = readme.index("```python\n", start) + len("```python\n")
    return readme[begin:readme.index("```", begin)]


def test_readme_ompl_block_runs_as_printed(tmp_path):
    """The README's OMPL block, extracted verbatim, runs and plans."""
    block = _readme_block()
    assert "..." not in block.replace('"""', ""), "the README block must be complete code, not elided"
    script = tmp_path / "readme_block.py"
    block = block.split('if __name__ == "__main__":')[0]  # run our own, shorter call below
    script.write_text(block + "\nprint(plan_energy(1.0))\n", encoding="utf-8")
    # the checkout's package, not an installed copy (the script runs from a temporary folder)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(x for x in (str(ROOT), os.environ.get("PYTHONPATH", "")) if x)}
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 0, p.stderr
    solved, cost, refined = eval(p.stdout.strip().splitlines()[-1])
    assert solved and cost > 0 and 0 < refined <= cost  # the descent never returns a dearer route
    assert "leaked" not in p.stderr and "Traceback" not in p.stderr


def test_readme_block_is_the_docs_example_file():
    text = EXAMPLE.read_text(encoding="utf-8")
    docstring_end = text.index('"""', 3) + 3
    assert text[docstring_end:].lstrip("\n") == _readme_block()


def test_readme_block_uses_only_the_public_api():
    """Every name the block takes from skidsteer is in the package's ``__all__``."""
    tree = ast.parse(_readme_block())
    used = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("skidsteer"):
            pkg = __import__(node.module, fromlist=["__all__"])
            assert node.module in ("skidsteer", "skidsteer.model", "skidsteer.planner"), node.module
            used |= {a.name for a in node.names if a.name not in pkg.__all__}
        elif isinstance(node, ast.Import):
            assert all(a.name in ("skidsteer", "ompl") or not a.name.startswith("skidsteer") for a in node.names)
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "ss":
            if node.attr not in skidsteer.__all__:
                used.add(node.attr)
    assert not used, f"names outside the public API: {sorted(used)}"
