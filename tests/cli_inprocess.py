"""``skidsteer ARGS`` run in this process, with what a subprocess would give back.

``run_in_process(*args, cwd=None, env=None)`` calls ``skidsteer.cli.main`` and returns a
``subprocess.CompletedProcess``: the exit status and what the command wrote to file
descriptors 1 and 2, the C++ libraries' output included. For tests of what a command prints
and returns; a test of the process boundary (a signal, the interpreter's exit) starts a
real process. The fixture ``cli_run`` (``tests/conftest.py``) is this function.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any, Mapping


def run_in_process(*args: Any, cwd: str | Path | None = None, env: Mapping[str, str] | None = None) -> subprocess.CompletedProcess:
    from skidsteer.cli import main

    argv = [str(a) for a in args]
    old_cwd, old_env = os.getcwd(), {k: os.environ.get(k) for k in (env or {})}
    py_out, py_err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(fo.fileno(), 1)
        os.dup2(fe.fileno(), 2)
        try:
            os.environ.update(env or {})
            if cwd is not None:
                os.chdir(cwd)
            with contextlib.redirect_stdout(py_out), contextlib.redirect_stderr(py_err):
                code = main(argv)
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            os.chdir(old_cwd)
            for k, v in old_env.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        fo.seek(0)
        fe.seek(0)
        out = py_out.getvalue() + fo.read().decode("utf-8", "replace")
        err = py_err.getvalue() + fe.read().decode("utf-8", "replace")
    return subprocess.CompletedProcess(["skidsteer", *argv], code, out, err)
