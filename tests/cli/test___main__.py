"""``python -m skidsteer`` (skidsteer/__main__.py): the process exits with the command line's
status, the version and the usage go where a shell expects them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(*argv):
    return subprocess.run([sys.executable, "-m", "skidsteer", *argv], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_the_process_exits_with_the_commands_status():
    import skidsteer

    v = _run("--version")
    assert v.returncode == 0 and v.stdout.strip() == f"skidsteer {skidsteer.__version__}"
    none = _run()  # no command: the usage, status 2
    assert none.returncode == 2 and none.stdout.startswith("usage: skidsteer")
    bad = _run("no-such-command")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "invalid choice" in bad.stderr and "Traceback" not in bad.stderr
