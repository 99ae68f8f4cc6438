"""Every command's ``--json`` report on the shipped scenarios, of this tree and of an older
checkout, compared key by key: the check that a refactor changed no command, flag, JSON key
or value (issue 26's "identical JSON up to the last float digit").

Each command runs as its own process (``python3 -m skidsteer ...`` from the tree's root, the
tree on ``PYTHONPATH``) in a fresh output folder per tree; later commands read what earlier
ones wrote (a plan's JSON and route.mcap are checked and profiled), as a user chains them.
Before comparing, the tree's root and its output folder are replaced by placeholders in every
string, and wall-clock fields (``--ignore``, default: keys that measure the computer, not the
robot) are dropped. Exit statuses are compared too. Prints one line per command (``same`` or
the differing JSON paths with both values) and exits 1 when any differ.

Usage::

    git archive 3d4ec8a | tar -x -C /tmp/base
    python3 benchmarks/contract_json.py --baseline /tmp/base [--cache DIR] [--only plan,check] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"

# (label, argv); {W} is the tree's output folder, {D} the shared data folder
# (label, argv[, file]): with a file, the job's --json output is also saved as {W}/file for later jobs
JOBS: list[tuple] = [
    ("steady pioneer", ["steady", "--vehicle", "pioneer3at", "--terrain", "vinyl", "--speed", "0.5", "--radius", "2"]),
    ("steady husky grade", ["steady", "--vehicle", "husky-a200", "--terrain", "asphalt", "--speed", "1.0", "--radius", "-3", "--pitch", "0.05"]),
    ("steady coulomb turn", ["steady", "--speed", "0", "--radius", "0", "--yaw-rate", "1.0", "--friction", "coulomb"]),
    ("check arc", ["check", "--speed", "0.6", "--radius", "1.0"]),
    ("check arc infeasible", ["check", "--speed", "1.5", "--radius", "0.3"]),
    ("calibrate", ["calibrate"]),
    ("reproduce", ["reproduce", "--out", "{W}/reproduce"]),
    ("plan outdoor 400 it", ["plan", "outdoor", "--iterations", "400", "--time", "120", "--out", "{W}/plan_outdoor"], "plan_outdoor.json"),
    ("plan lab time 400 it", ["plan", "lab", "--objective", "time", "--iterations", "400", "--time", "120", "--out", "{W}/plan_lab"], "plan_lab.json"),
    ("plan narrow 400 it", ["plan", "narrow", "--iterations", "400", "--time", "120", "--out", "{W}/plan_narrow"]),
    ("plan dead_end 400 it", ["plan", "dead_end", "--iterations", "400", "--time", "120", "--out", "{W}/plan_dead_end"]),
    ("plan compare 400 it", ["plan", "--compare", "--iterations", "400", "--time", "120", "--out", "{W}/plan_compare"]),
    ("plan husky weighted 400 it", ["plan", "outdoor", "--vehicle", "husky-a200", "--objective", "weighted", "--weight", "20", "--iterations", "400", "--time", "120", "--out", "{W}/plan_husky"]),
    ("check plan json", ["check", "{W}/plan_outdoor.json"]),
    ("check route.mcap", ["check", "{W}/plan_outdoor/route.mcap"]),
    ("profile outdoor", ["profile", "outdoor", "--out", "{W}/profile_outdoor"]),
    ("profile plan json energy", ["profile", "{W}/plan_outdoor.json", "--objective", "energy", "--out", "{W}/profile_plan"], "profile_plan.json"),
    ("profile plan lab weighted", ["profile", "{W}/plan_lab.json", "--objective", "weighted", "--time-cost", "20", "--out", "{W}/profile_weighted"]),
    ("check profile json", ["check", "{W}/profile_plan.json"]),
    ("pareto plan lab", ["pareto", "{W}/plan_lab.json", "--points", "4", "--out", "{W}/pareto"]),
    ("simulate mixed viscous", ["simulate", "--program", "mixed-short", "--seed", "3", "--noise", "realistic", "--effect", "viscous", "--out", "{W}/sim.csv"]),
    ("check log", ["check", "{W}/sim.csv"]),
    ("compare sim", ["compare", "{W}/sim.csv"]),
    ("fit sim", ["fit", "{W}/sim.csv", "--free", "mu,c_rr", "--out", "{W}/sim_params.toml"]),
    ("compare fitted", ["compare", "{W}/sim.csv", "--params", "{W}/sim_params.toml"]),
    ("diagnose sim", ["diagnose", "{W}/sim.csv", "--max-effects", "1", "--candidates", "viscous,grade", "--out", "{W}/diag"]),
    ("compare husky", ["compare", "{D}/borealtc/asphalt/run_00.csv", "{D}/borealtc/asphalt/run_01.csv", "--vehicle", "husky-a200"]),
    ("fit husky", ["fit", "{D}/borealtc/asphalt/run_00.csv", "{D}/borealtc/asphalt/run_01.csv", "--vehicle", "husky-a200",
                   "--out", "{W}/husky.toml"]),
    ("plan with fit 400 it", ["plan", "outdoor", "--params", "{W}/husky.toml", "--iterations", "400", "--time", "120", "--out", "{W}/plan_fit"]),
    ("check plan with fit", ["check", "{W}/plan_fit/route.mcap", "--params", "{W}/husky.toml"]),
    ("compare synthetic", ["compare", "{D}/synthetic/practice_viscous.csv", "--vehicle", "pioneer3at", "--terrain", "vinyl"]),
    ("experiment", ["experiment", "--vehicle", "pioneer3at", "--terrain", "vinyl", "--budget-s", "30", "--free", "mu,c_rr", "--out", "{W}/exp"]),
    ("sweep route-uncertainty", ["sweep", "scenarios/sweeps/route-uncertainty.toml", "--workers", "1", "--out", "{W}/sweep"]),
]

JOB_TIMEOUT_S = 900

# keys that measure the computer (wall or CPU time, memory, host), not the robot or the route;
# plans run iteration-bound (``--iterations`` within a generous ``--time``) so that OMPL's
# result does not depend on the machine's load
WALL_CLOCK = ("seconds", "solve_cpu_s", "verify_time_s", "search_s", "local_evaluation_s", "planning_s", "solve_s", "dispatch_s", "compute_s", "wall_s", "elapsed_s", "cpu_s", "solve_time_s", "main_solve_time_s", "build_time_s", "build_s", "t_solve_s",
              "time_s_wall", "memory_mb", "host", "started", "finished", "date")


def run_tree(tree: Path, out: Path, only: set[str] | None, cache: Path | None = None) -> dict[str, dict[str, Any]]:
    """Run the jobs in one tree; label -> {"rc", "json" or "stdout"}.

    With ``cache``, each job's result is saved there as it finishes (``<tree name>.json``)
    and a job already saved is not run again (a baseline is run once for many comparisons).
    """
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    saved = cache / f"{tree.name}.json" if cache else None
    res: dict[str, dict[str, Any]] = json.loads(saved.read_text()) if saved and saved.exists() else {}
    for label, argv, *save in JOBS:
        if (only and label.split()[0] not in only and label not in only) or label in res:
            continue
        args = [a.replace("{W}", str(out)).replace("{D}", str(DATA)) for a in argv] + ["--json"]
        try:
            p = subprocess.run([sys.executable, "-m", "skidsteer", *args], cwd=tree, env=env, capture_output=True, text=True, timeout=JOB_TIMEOUT_S)
            rc, stdout, stderr = p.returncode, p.stdout, p.stderr
        except subprocess.TimeoutExpired:
            rc, stdout, stderr = "timeout", "", f"over {JOB_TIMEOUT_S} s"
        if save and stdout:
            (out / save[0]).write_text(stdout)
        try:
            doc: Any = json.loads(stdout)
        except ValueError:
            doc = {"stdout": stdout[-2000:], "stderr": stderr[-2000:]}
        res[label] = {"rc": rc, "json": _normalise(doc, tree, out)}
        print(f"  {tree.name}: {label} (exit {rc})", file=sys.stderr, flush=True)
        if saved:
            saved.parent.mkdir(parents=True, exist_ok=True)
            saved.write_text(json.dumps(res))
    return res


def _normalise(doc: Any, tree: Path, out: Path) -> Any:
    if isinstance(doc, dict):
        return {k: _normalise(v, tree, out) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_normalise(v, tree, out) for v in doc]
    if isinstance(doc, str):
        doc = doc.replace(str(out), "<OUT>").replace(str(tree.resolve()), "<ROOT>").replace(str(tree), "<ROOT>")
        return re.sub(r"/tmp/[\w./-]*?(?=/|$)", "<TMP>", doc) if "/tmp/" in doc and "<OUT>" not in doc else doc
    return doc


def diff(a: Any, b: Any, ignore: tuple[str, ...], path: str = "") -> list[str]:
    """JSON paths where a and b differ (keys in ``ignore`` skipped), with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k in ignore:
                continue
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'this tree' if k in a else 'baseline'}")
            else:
                out += diff(a[k], b[k], ignore, f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items against {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in diff(x, y, ignore, f"{path}[{i}]")]
    return [] if a == b else [f"{path}: {a!r} against {b!r}"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, required=True, help="an older checkout to compare with")
    ap.add_argument("--only", help="comma-separated commands or job labels")
    ap.add_argument("--ignore", default=",".join(WALL_CLOCK), help="comma-separated JSON keys left out of the comparison")
    ap.add_argument("--cache", type=Path, help="keep each tree's results here as they come (reused: a baseline runs once)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    only = set(a.only.split(",")) if a.only else None
    ignore = tuple(k for k in a.ignore.split(",") if k)
    with tempfile.TemporaryDirectory() as t1, tempfile.TemporaryDirectory() as t2:
        base_out = (a.cache / "out_baseline") if a.cache else Path(t2)
        base_out.mkdir(parents=True, exist_ok=True)
        base = run_tree(a.baseline.resolve(), base_out, only, a.cache)
        mine = run_tree(ROOT, Path(t1), only, None)
    report = {}
    for label in mine:
        if label not in base:
            continue
        d = ([f"exit {mine[label]['rc']} against {base[label]['rc']}"] if mine[label]["rc"] != base[label]["rc"] else [])
        d += diff(mine[label]["json"], base[label]["json"], ignore)
        report[label] = d
    if a.json:
        print(json.dumps(report, indent=1))
    else:
        for label, d in report.items():
            print(f"{label}: {'same' if not d else f'{len(d)} differences'}")
            for line in d[:12]:
                print(f"    {line}")
    return 1 if any(report.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
