"""Mutation testing of the physics core with cosmic-ray, OUTSIDE the CI suite.

Each target is one module (optionally only some of its top-level functions) and a fast
selection of tests (a few seconds): a mutant is killed when that selection fails. The run
works on a copy of the working tree (cosmic-ray mutates files in place), one copy per
parallel job, so the developer's tree is never touched.

    pip install cosmic-ray
    python3 tests/mutation/run_mutation.py --out /tmp/skidsteer-mutation --jobs 2

writes ``report.json`` (counts per target, score) and ``survivors.md`` (the diff of every
surviving mutant) in ``--out``. ``--targets limits,power`` runs a subset; ``--report`` only
re-reads finished sessions. Operators: arithmetic swaps that are plausible typos in physics
code (+ <-> -, * <-> /, ** -> *), comparison boundary and direction swaps, unary sign, numbers
(cosmic-ray's NumberReplacer, one of its two offsets per literal), booleans, and/or, not,
zero-iteration loops. ``--sample N`` keeps a seeded random N mutants per target. The
bitwise/modulo/floor-division replacements of floats (type errors, killed by any test) and
decorator/exception/variable operators are left out to keep the run within ~45 minutes
on 2 shared cores.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PYTEST = "python3 -m pytest -x -q -p no:cacheprovider -p no:randomly"
FAST_FRICTION = "tests/model/test_friction.py -k not_quadrature"

# name: (module, top-level functions or None for the whole module, tests)
TARGETS: dict[str, tuple[str, list[str] | None, str]] = {  # in the order they run
    "power": ("model/power.py", None, "tests/model/test_power.py tests/model/test_power_functions.py tests/model/test_limits_regen.py tests/model/test_dynamics.py"),
    "limits": ("model/limits.py", None, "tests/model/test_limits.py tests/model/test_limits_regen.py tests/model/test_power_functions.py tests/planner/test_limits_variants.py tests/planner/checks/test_check.py tests/planner/search/test_arcs_local.py -k not_profile"),
    "fitting": ("model/measurement/fitting.py", ["fit"], "tests/model/measurement/test_fitting_statistics.py tests/model/measurement/test_fitting_diagnostics.py"),
    "profile_nlp": (
        "planner/profiles/profile_nlp.py",
        ["_build", "_bounds", "_limit_rows"],  # the objective and the constraints
        "tests/planner/profiles/test_profile_definitions.py tests/planner/test_limits_variants.py tests/planner/profiles/test_profile.py -k profile_or_weighted_or_pareto",
    ),
    "profile": (
        "planner/profiles/profile.py",
        ["_solve_once"],  # the objective's weights, the formulation chosen
        "tests/planner/profiles/test_profile_definitions.py tests/planner/test_limits_variants.py tests/planner/profiles/test_profile.py -k profile_or_weighted_or_pareto",
    ),
    "dynamics": ("model/dynamics.py", None, "tests/model/test_dynamics.py tests/model/test_patch_loads.py"),
    "kinematics": ("model/kinematics.py", None, "tests/model/test_kinematics.py tests/model/test_kinematics_limits.py tests/model/test_patch_loads.py"),
    "friction": ("model/friction.py", None, "tests/model/test_friction.py tests/model/test_patch_loads.py tests/model/test_backends_and_fastpath.py --deselect tests/model/test_friction.py::test_quadrature_converges_over_the_envelope"),
    "feasibility": ("model/feasibility.py", ["arc_speed_interval"], "tests/planner/test_limits_variants.py tests/planner/checks/test_check.py -k not_profile"),
}

KEEP = [
    r"core/ReplaceBinaryOperator_(Add_Sub|Sub_Add|Mul_Div|Div_Mul|Pow_Mul)$",
    r"core/ReplaceComparisonOperator_(Lt_LtE|Lt_Gt|LtE_Lt|LtE_GtE|Gt_GtE|Gt_Lt|GtE_Gt|GtE_LtE|Eq_NotEq|NotEq_Eq|Is_IsNot|IsNot_Is)$",
    r"core/ReplaceUnaryOperator_(USub_UAdd|Delete_Not)$",
    r"core/(NumberReplacer|ReplaceTrueWithFalse|ReplaceFalseWithTrue|ReplaceAndWithOr|ReplaceOrWithAnd|AddNot|ZeroIterationForLoop)$",
]


def _k(expr: str) -> str:
    """-k expressions are written with _or_/_not_ placeholders (no spaces for shlex)."""
    return expr.replace("not_", "not ").replace("_or_", " or ")


def test_command(tests: str) -> str:
    parts = tests.split(" -k ")
    cmd = f"{PYTEST} {parts[0]}"
    if len(parts) > 1:
        cmd += f" -k '{_k(parts[1])}'"
    return cmd


def line_ranges(path: Path, functions: list[str] | None) -> list[tuple[int, int]] | None:
    if functions is None:
        return None
    tree = ast.parse(path.read_text())
    out = [(n.lineno, n.end_lineno) for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.name in functions]
    missing = set(functions) - {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    if missing:
        raise SystemExit(f"{path}: no top-level function(s) {sorted(missing)}")
    return out


def head_commit() -> str:
    return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()


def copy_tree(dest: Path, commit: str) -> None:
    """The committed tree at ``commit`` (not the working tree: a half-edited test would make
    the unmutated baseline fail, and the score must name the commit it measured)."""
    archive = subprocess.run(["git", "archive", "--format=tar", commit], cwd=ROOT, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)


def prepare(name: str, out: Path, sample: int | None = None, commit: str = "HEAD") -> tuple[Path, Path, Path]:
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    module, functions, tests = TARGETS[name]
    work = out / f"tree-{name}"
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    copy_tree(work, commit)
    # byte-compile the unmutated tree once (cosmic-ray's tests run with PYTHONDONTWRITEBYTECODE:
    # a mutated file, newer than its .pyc, is always recompiled in memory)
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(work)], check=True)
    cfg = out / f"{name}.toml"
    cfg.write_text(
        "[cosmic-ray]\n"
        f'module-path = "{module}"\n'
        "timeout = 120.0\n"
        "excluded-modules = []\n"
        f"test-command = {json.dumps(test_command(tests))}\n"
        '[cosmic-ray.distributor]\nname = "local"\n'
    )
    db = out / f"{name}.sqlite"
    if db.exists():
        db.unlink()
    subprocess.run(["cosmic-ray", "init", str(cfg), str(db)], cwd=work, check=True)
    keep = re.compile("|".join(KEEP))
    ranges = line_ranges(work / module, functions)
    with use_db(str(db), WorkDB.Mode.open) as wdb:
        chosen, skipped = [], []
        for item in list(wdb.pending_work_items):
            m = item.mutations[0]
            line = m.start_pos[0]
            inside = ranges is None or any(a <= line <= b for a, b in ranges)
            # NumberReplacer makes two mutants (+1, -1) per literal, consecutive occurrences
            second = m.operator_name == "core/NumberReplacer" and m.occurrence % 2 == 1
            (skipped if not keep.match(m.operator_name) or not inside or second else chosen).append(item)
        if sample is not None and len(chosen) > sample:
            import random

            chosen.sort(key=lambda it: (str(it.mutations[0].operator_name), it.mutations[0].occurrence))
            keep_ids = {it.job_id for it in random.Random(name).sample(chosen, sample)}
            skipped += [it for it in chosen if it.job_id not in keep_ids]
        if skipped:
            wdb.set_multiple_results([it.job_id for it in skipped], WorkResult(output="not selected", worker_outcome=WorkerOutcome.SKIPPED))
    return work, cfg, db


def run_target(name: str, out: Path, sample: int | None = None, commit: str = "HEAD") -> None:
    work, cfg, db = prepare(name, out, sample, commit)
    t0 = time.time()
    env = dict(os.environ, PYTHONPATH=str(work))  # the tests import the mutated copy
    base = subprocess.run(["cosmic-ray", "baseline", str(cfg)], cwd=work, capture_output=True, text=True, env=env)
    if base.returncode != 0:  # say so and go on with the other targets
        (out / f"{name}.baseline-failed").write_text(base.stdout[-4000:] + base.stderr[-4000:])
        print(f"[mutation] {name}: the unmutated tests fail, target not run (see {name}.baseline-failed)", file=sys.stderr, flush=True)
        return
    subprocess.run(["cosmic-ray", "exec", str(cfg), str(db)], cwd=work, check=True, env=env)
    (out / f"{name}.time").write_text(f"{time.time() - t0:.0f}")
    print(f"[mutation] {name} done in {time.time() - t0:.0f} s", file=sys.stderr, flush=True)


def summarise(out: Path, names: list[str]) -> dict:
    from cosmic_ray.work_db import WorkDB, use_db

    report = {"targets": {}, "survivors": []}
    tot = {"killed": 0, "survived": 0, "incompetent": 0, "pending": 0}
    for name in names:
        db = out / f"{name}.sqlite"
        if not db.exists():
            continue
        c = {"killed": 0, "survived": 0, "incompetent": 0, "pending": 0}
        with use_db(str(db), WorkDB.Mode.open) as wdb:
            results = dict(wdb.results)
            for item in wdb.work_items:
                r = results.get(item.job_id)
                if r is None:
                    c["pending"] += 1
                    continue
                if r.worker_outcome == "skipped":
                    continue
                if r.worker_outcome != "normal" or r.test_outcome == "incompetent":
                    c["incompetent"] += 1
                elif r.test_outcome == "killed":
                    c["killed"] += 1
                else:
                    c["survived"] += 1
                    m = item.mutations[0]
                    report["survivors"].append({"target": name, "module": str(m.module_path), "line": m.start_pos[0], "operator": m.operator_name, "function": m.definition_name, "diff": r.diff})
        t = out / f"{name}.time"
        c["wall_s"] = float(t.read_text()) if t.exists() else None
        run = c["killed"] + c["survived"]
        c["score"] = c["killed"] / run if run else None
        report["targets"][name] = c
        for k in tot:
            tot[k] += c[k]
    run = tot["killed"] + tot["survived"]
    tot["score"] = tot["killed"] / run if run else None
    report["total"] = tot
    return report


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/skidsteer-mutation")
    ap.add_argument("--targets", default=",".join(TARGETS))
    ap.add_argument("--jobs", type=int, default=1, help="targets run in parallel (each on its own copy)")
    ap.add_argument("--report", action="store_true", help="only summarise finished sessions")
    ap.add_argument("--sample", type=int, default=None, help="at most this many mutants per target (seeded)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    names = [n for n in a.targets.split(",") if n]
    for n in names:
        if n not in TARGETS:
            raise SystemExit(f"--targets: unknown target {n!r}; choose from {', '.join(TARGETS)}")
    if not a.report:
        commit = head_commit()
        (out / "commit").write_text(commit)
        with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
            list(ex.map(lambda n: run_target(n, out, a.sample, commit), names))
    rep = summarise(out, names)
    rep["commit"] = (out / "commit").read_text() if (out / "commit").exists() else None
    (out / "report.json").write_text(json.dumps(rep, indent=1, default=str))
    lines = [f"# surviving mutants ({len(rep['survivors'])})", ""]
    for s in rep["survivors"]:
        lines += [f"## {s['module']}:{s['line']} {s['function']} {s['operator']}", "```diff", (s["diff"] or "").strip(), "```", ""]
    (out / "survivors.md").write_text("\n".join(lines))
    for n, c in rep["targets"].items():
        print(f"{n:11s} killed {c['killed']:4d} survived {c['survived']:3d} incompetent {c['incompetent']:3d} pending {c['pending']:3d} score {c['score'] if c['score'] is None else round(100 * c['score'], 1)} %")
    t = rep["total"]
    print(f"total       killed {t['killed']:4d} survived {t['survived']:3d} score {None if t['score'] is None else round(100 * t['score'], 1)} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
