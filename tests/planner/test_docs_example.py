"""The README's example of the plugin in a user's own OMPL setup runs as printed."""

import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "own_ompl_setup.py"


def test_own_ompl_setup_example_plans_and_exits_clean():
    code = f"import importlib.util as u; s = u.spec_from_file_location('ex', {str(EXAMPLE)!r}); m = u.module_from_spec(s); s.loader.exec_module(m); print(m.plan_energy(1.0))"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    solved, cost = eval(p.stdout.strip().splitlines()[-1])
    assert solved and cost > 0
    assert "leaked" not in p.stderr and "Traceback" not in p.stderr



def test_readme_ompl_block_runs_as_printed(tmp_path):
    """The README's OMPL block, extracted verbatim, runs and plans (a tested doc)."""
    readme = (EXAMPLE.parents[1] / "README.md").read_text(encoding="utf-8")
    start = readme.index("The plugin in your own OMPL setup")
    begin = readme.index("```python\n", start) + len("```python\n")
    block = readme[begin:readme.index("```", begin)]
    assert "..." not in block.replace('"""', ""), "the README block must be complete code, not elided"
    script = tmp_path / "readme_block.py"
    block = block.split('if __name__ == "__main__":')[0]  # run our own, shorter call below
    script.write_text(block + "\nprint(plan_energy(1.0))\n", encoding="utf-8")
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    solved, cost = eval(p.stdout.strip().splitlines()[-1])
    assert solved and cost > 0
