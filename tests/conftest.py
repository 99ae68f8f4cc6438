"""Session fixtures: closed-loop simulated measurement logs, made once per test session.

``simulated_log(effects, seed=...)`` runs the 60 s ``mixed-short`` program on
pioneer3at/vinyl with the given effects acting in the plant (``"viscous"``,
``"viscous=0.3"``, ``"viscous,side-asymmetry"``, ... or ``""`` for none), adds the practice
logs' noise levels and writes the log; it returns ``(path, effects, true_values)``. Logs are
cached by their arguments, so tests that share a log share its cost (~1 s each).

``shared_data`` is the project's shared test data (practice logs, BorealTC) at
``../shared/data`` beside the repository root, as CI lays it out (CI clones the repository
and copies ``shared/`` beside it). Every test that reads shared data goes through it.

``cli_run(*args, cwd=None, env=None)`` (``tests/cli_inprocess.py``, importable by a test module's
helpers as ``from cli_inprocess import run_in_process``) runs ``skidsteer ARGS`` in this process
(``skidsteer.cli.main``) and returns a ``subprocess.CompletedProcess`` with its exit status
and what it wrote to file descriptors 1 and 2 (C++ libraries' output too): for tests of what
a command prints and returns, not of the process boundary (signals, the interpreter's exit),
which is the same without a new interpreter's ~1.5 s of imports per call.

Under CI (``CI=true``) no test may be skipped: missing shared data, a missing test
dependency or any other skip is reported as a failure, loudly.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any, Callable

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO_ROOT.parent / "shared" / "data"


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` beside the repository root; missing: a failure in CI, a skip locally."""
    if not SHARED_DATA.is_dir():
        msg = f"shared test data not found at {SHARED_DATA} (CI copies shared/ beside the repository root)"
        if in_ci():
            pytest.fail(msg)
        pytest.skip(msg)
    return SHARED_DATA


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if in_ci() and rep.skipped and not hasattr(rep, "wasxfail"):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        rep.outcome = "failed"
        rep.longrepr = f"skipped under CI=true, which allows no skip: {reason}"


@pytest.fixture(scope="session")
def pioneer():
    from skidsteer.model import params as P

    return P.vehicle("pioneer3at"), P.terrain("vinyl")


@pytest.fixture(scope="session")
def simulated_log(tmp_path_factory, pioneer) -> Callable[..., tuple[Path, list[Any], dict[str, float]]]:
    from skidsteer.model.effects import library, parse_effect_specs
    from skidsteer.model.programs import program
    from skidsteer.model.simulate import Noise, simulate, write_simulated_log

    vehicle, terrain = pioneer
    cache: dict[tuple, tuple[Path, list[Any], dict[str, float]]] = {}
    root = tmp_path_factory.mktemp("simlogs")
    lib = library()

    def make(effects: str = "", seed: int = 3, prog: str = "mixed-short", noise: str = "realistic"):
        key = (effects, seed, prog, noise)
        if key not in cache:
            effs, vals = parse_effect_specs([effects] if effects else [], lib)
            res = simulate(vehicle, terrain, program(prog), effects=effs, values=vals)
            assert res.status == "ok"
            name = (effects or "none").replace(",", "+").replace("=", "_")
            path = root / f"{name}_{seed}_{prog}.csv"
            write_simulated_log(path, res, Noise.parse(noise), seed=seed)
            cache[key] = (path, effs, vals)
        return cache[key]

    return make


@pytest.fixture(scope="session")
def cli_run() -> Callable[..., subprocess.CompletedProcess]:
    """``cli_run(*args, cwd=None, env=None)``: ``skidsteer ARGS`` in this process (see the module docstring)."""
    from cli_inprocess import run_in_process

    return run_in_process
