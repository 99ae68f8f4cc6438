"""A 40-task plan sweep on a LocalCluster of 2 worker processes against 1, in the same run,
and the overhead per task of the Dask path against a plain loop in this process.

Tasks: ``planner.plan.solve`` on the lab map, RRT*, energy objective, one seed each, stopped
by an iteration budget (the same work on every run). Each process (this one and every
worker) runs one throw-away task before the clock starts (cluster start-up is reported apart). Target: speed-up
>= 1.6 on 2 cores; the figure depends on how loaded the machine is, so it is reported as
measured.

Usage: python benchmarks/bench_sweep.py [--tasks 40] [--iterations 60] [--json]
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import _checkout  # noqa: F401  (this checkout, not an installed copy)
from skidsteer.sweeps.sweep import run_sweep
from skidsteer.sweeps.sweep_runners import run_task
from skidsteer.sweeps.sweep_spec import SweepSpec, load_spec
from skidsteer.sweeps.sweep_tasks import expand

TARGET = 1.6


def _spec(tmp: Path, n: int, iterations: int) -> SweepSpec:
    p = tmp / "bench.toml"
    p.write_text(
        "[sweep]\nname = \"bench\"\ntask = \"plan\"\n[set]\nmap = \"lab\"\nplanner = \"rrtstar\"\nobjective = \"energy\"\n"
        f"time_s = 60.0\niterations = {iterations}\n[grid]\nseed = {list(range(1, n + 1))}\n"
    )
    return load_spec(p)


def _warm(task: dict[str, Any]) -> int:
    """Imports and first-call caches of a process: one task run and thrown away."""
    run_task(task)
    return os.getpid()


def _on_cluster(spec: SweepSpec, workers: int, out: Path, warm: dict[str, Any]) -> dict[str, Any]:
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0", silence_logs=logging.ERROR) as lc, Client(lc) as client:
        client.run(_warm, warm)
        start = time.perf_counter() - t0
        t1 = time.perf_counter()
        res = run_sweep(spec, out, client=client)
        wall = time.perf_counter() - t1
    busy = sum(r["timing"]["seconds"] for r in res.records)
    cpu = sum(r["timing"]["cpu_s"] for r in res.records)
    return {"workers": workers, "startup_s": start, "wall_s": wall, "task_s_sum": busy, "task_cpu_s_sum": cpu, "failed": res.failed,
            "workers_used": len({r["worker"] for r in res.records})}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", type=int, default=40)
    ap.add_argument("--iterations", type=int, default=60)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        spec = _spec(tmp, a.tasks, a.iterations)
        tasks = expand(spec)
        warm = expand(_spec(tmp, 1, a.iterations))[0].to_dict()
        _warm(warm)
        t0 = time.perf_counter()
        loop = [run_task(t.to_dict()) for t in tasks]
        loop_s = time.perf_counter() - t0
        print(f"bench_sweep: plain loop {loop_s:.1f} s", file=sys.stderr)
        one = _on_cluster(spec, 1, tmp / "w1", warm)
        print(f"bench_sweep: 1 worker {one['wall_s']:.1f} s", file=sys.stderr)
        two = _on_cluster(spec, 2, tmp / "w2", warm)
        print(f"bench_sweep: 2 workers {two['wall_s']:.1f} s", file=sys.stderr)
    loop_busy = sum(r["timing"]["seconds"] for r in loop)
    out = {
        "tasks": a.tasks, "iterations": a.iterations, "cpu_count": os.cpu_count(), "load_avg_1min": os.getloadavg()[0],
        "plain_loop_s": loop_s, "one_worker": one, "two_workers": two,
        "speedup_2_vs_1": one["wall_s"] / two["wall_s"], "target_speedup": TARGET,
        # the Dask path's cost per task beyond the task itself: 1 worker's wall time against the loop's
        "overhead_per_task_ms": 1e3 * (one["wall_s"] - loop_s) / a.tasks,
        # what Dask adds around the tasks (submit, schedule, ship the record back, write it):
        # 1 worker's wall time less the time its tasks ran
        "dispatch_per_task_ms": 1e3 * (one["wall_s"] - one["task_s_sum"]) / a.tasks,
        # CPU time of a task in a worker against the loop (load-independent)
        "task_cpu_ratio_worker_vs_loop": one["task_cpu_s_sum"] / sum(r["timing"]["cpu_s"] for r in loop),
        "mean_task_s": loop_busy / a.tasks,
        "mean_task_cpu_s": sum(r["timing"]["cpu_s"] for r in loop) / a.tasks,
    }
    out["meets_target"] = out["speedup_2_vs_1"] >= TARGET
    if a.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return 0
    print(f"{a.tasks} plan tasks (lab, RRT*, {a.iterations} iterations), {out['mean_task_s']:.2f} s each in a plain loop; load average {out['load_avg_1min']:.1f} on {out['cpu_count']} cores")
    print(f"  plain loop          {loop_s:6.1f} s")
    print(f"  Dask, 1 worker      {one['wall_s']:6.1f} s  (cluster start {one['startup_s']:.1f} s, not counted)")
    print(f"  Dask, 2 workers     {two['wall_s']:6.1f} s  (cluster start {two['startup_s']:.1f} s, not counted)")
    print(f"  speed-up 2 vs 1 workers: {out['speedup_2_vs_1']:.2f} (target >= {TARGET}: {'met' if out['meets_target'] else 'NOT met'})")
    print(f"  Dask overhead per task against the plain loop: {out['overhead_per_task_ms']:.0f} ms wall "
          f"(dispatch around the tasks {out['dispatch_per_task_ms']:.0f} ms; a task's CPU time in a worker / in the loop {out['task_cpu_ratio_worker_vs_loop']:.3f})")
    print(f"  each task: {out['mean_task_cpu_s']:.2f} s of CPU; wall time above that is the machine's load")
    return 0


if __name__ == "__main__":
    sys.exit(main())
