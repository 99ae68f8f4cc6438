"""Wall and CPU time of the main job, `skidsteer plan --compare` (plan the energy and the time
route, profile both) and `skidsteer profile outdoor` (plan the energy route, profile it), of
this tree and, with ``--baseline PATH``, of an older checkout in the same run.

Each command runs as its own process (``python3 -m skidsteer ...`` from the tree's root, the
tree on ``PYTHONPATH``), so start-up counts as a user sees it. The runs of the two trees
alternate (``--repeat`` rounds; the best of each is kept), so both see the same load.
Reported per command and tree: wall time, CPU time (user + system of the process: the work
done, robust to other processes sharing the cores), the stages as the command's progress
lines mark them (start-up: until the first line; planning; profiling: from the first
"profiling" line, or for `profile` from the last planning line, to the end), the profiles'
Ipopt and build times from the JSON, and the results (energy, time), which must agree between
the trees to the solver's tolerance. Ratios are baseline / this tree. The load average before
and after is printed with the figures.

Usage::

    git worktree add /tmp/base eeac85c        # or: git archive eeac85c | tar -x -C /tmp/base
    python3 benchmarks/bench_main_job.py --baseline /tmp/base [--repeat 2] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]

JOBS = {
    "plan --compare": ["plan", "--compare", "--json"],
    "profile outdoor": ["profile", "outdoor", "--json"],
}


def run_once(tree: Path, argv: list[str]) -> dict[str, Any]:
    """One command of one tree: wall and CPU time, stage times, the JSON report."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "skidsteer", *argv], cwd=tree, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    marks: list[tuple[float, str]] = []

    def read_err() -> None:
        for line in p.stderr:  # type: ignore[union-attr]
            marks.append((time.perf_counter() - t0, line.rstrip()))

    reader = threading.Thread(target=read_err)
    reader.start()
    out = p.stdout.read()  # type: ignore[union-attr]
    p.wait()
    reader.join()
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    try:
        report = json.loads(out)
    except json.JSONDecodeError:
        report = {}
    first = marks[0][0] if marks else wall
    prof = [t for t, s in marks if "profiling" in s]
    plan_lines = [t for t, s in marks if "planning" in s or "lattice" in s or "re-evaluating" in s]
    if argv[0] == "profile":  # planning lines, then the profile until the end
        prof_start = plan_lines[-1] if plan_lines else first
    else:
        prof_start = prof[0] if prof else wall
    return {"exit": p.returncode, "wall_s": wall, "cpu_s": cpu, "startup_s": first, "planning_s": prof_start - first, "profiling_s": wall - prof_start,
            "report": report, "stderr": [s for _, s in marks]}


def summary(job: str, r: dict[str, Any]) -> dict[str, Any]:
    """The figures of one run that are compared: results and the profiles' own times."""
    rep = r["report"]
    out: dict[str, Any] = {k: r[k] for k in ("exit", "wall_s", "cpu_s", "startup_s", "planning_s", "profiling_s")}
    if job == "plan --compare":
        routes = rep.get("routes", {})
        for name in ("energy", "time"):
            rr = routes.get(name, {})
            pf = rr.get("profiled", {})
            out[f"{name}_route_energy_j"] = rr.get("energy_j")
            out[f"{name}_profiled_energy_j"] = pf.get("energy_j")
            out[f"{name}_profiled_time_s"] = pf.get("time_s")
    else:
        out["profiled_energy_j"] = rep.get("energy_j")
        out["profiled_time_s"] = rep.get("time_s")
        runs = [leg["profile"] for leg in rep.get("legs", []) if leg.get("kind") == "run"]
        out["nodes"] = sum(int(x.get("nodes", 0)) for x in runs)
        out["ipopt_s"] = sum(float(x.get("solve_time_s", 0.0)) for x in runs)
        out["build_s"] = sum(float(x.get("build_time_s", 0.0)) for x in runs)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=None, help="a checkout of older code (its root, with pyproject.toml)")
    ap.add_argument("--repeat", type=int, default=1, help="rounds (the best wall time of each is kept; default 1)")
    ap.add_argument("--jobs", default=",".join(JOBS), help=f"comma-separated, of: {', '.join(JOBS)}")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    trees = {"this": ROOT}
    if args.baseline:
        base = Path(args.baseline).resolve()
        if not (base / "pyproject.toml").is_file() or not (base / "skidsteer").is_dir():
            print(f"bench_main_job: --baseline {base}: not a checkout of this project (no pyproject.toml and skidsteer/)", file=sys.stderr)
            return 2
        trees["baseline"] = base
    jobs = [j.strip() for j in args.jobs.split(",") if j.strip()]
    for j in jobs:
        if j not in JOBS:
            print(f"bench_main_job: --jobs {j!r}: choose from {', '.join(JOBS)}", file=sys.stderr)
            return 2
    load_before = os.getloadavg()
    best: dict[str, dict[str, dict[str, Any]]] = {j: {} for j in jobs}
    for k in range(args.repeat):
        for j in jobs:
            for name, tree in (trees.items() if k % 2 == 0 else reversed(list(trees.items()))):  # alternate who goes first
                sys.stderr.write(f"round {k + 1}/{args.repeat}: {j} ({name}) ...\n")
                r = run_once(tree, JOBS[j])
                if r["exit"] != 0:
                    sys.stderr.write("\n".join(r["stderr"][-5:]) + "\n")
                s = summary(j, r)
                if name not in best[j] or s["wall_s"] < best[j][name]["wall_s"]:
                    best[j][name] = s
    load_after = os.getloadavg()
    out: dict[str, Any] = {"benchmark": "main_job", "cores": os.cpu_count(), "load_before": load_before, "load_after": load_after,
                           "repeat": args.repeat, "trees": {k: str(v) for k, v in trees.items()}, "jobs": best}
    for j in jobs:
        if "baseline" in best[j]:
            b, t = best[j]["baseline"], best[j]["this"]
            out.setdefault("ratios", {})[j] = {k: b[k] / t[k] for k in ("wall_s", "cpu_s") if t[k] > 0}
            out.setdefault("ratios", {})[j].update({f"{k}": b[k] / t[k] for k in ("profiling_s", "startup_s") if t[k] > 0})
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(f"{os.cpu_count()} cores, load average {load_before[0]:.1f} before, {load_after[0]:.1f} after (1-minute)")
    print(f"{'job':<16} {'tree':<9} {'exit':>4} {'wall s':>7} {'CPU s':>7} {'start s':>7} {'plan s':>7} {'prof s':>7}  results")
    for j in jobs:
        for name, s in best[j].items():
            res = (f"energy route {s['energy_profiled_energy_j']:.1f} J / {s['energy_profiled_time_s']:.2f} s, time route {s['time_profiled_energy_j']:.1f} J / "
                   f"{s['time_profiled_time_s']:.2f} s" if j == "plan --compare" and s.get("energy_profiled_energy_j") is not None else
                   f"{s['profiled_energy_j']:.3f} J / {s['profiled_time_s']:.3f} s, {s['nodes']} nodes, build {s['build_s']:.2f} s, Ipopt {s['ipopt_s']:.2f} s"
                   if s.get("profiled_energy_j") is not None else "-")
            print(f"{j:<16} {name:<9} {s['exit']:>4} {s['wall_s']:7.2f} {s['cpu_s']:7.2f} {s['startup_s']:7.2f} {s['planning_s']:7.2f} {s['profiling_s']:7.2f}  {res}")
        if j in out.get("ratios", {}):
            r = out["ratios"][j]
            print(f"{'':<16} baseline / this: wall {r['wall_s']:.2f}, CPU {r['cpu_s']:.2f}, start-up {r.get('startup_s', float('nan')):.2f}, "
                  f"profiling {r.get('profiling_s', float('nan')):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
