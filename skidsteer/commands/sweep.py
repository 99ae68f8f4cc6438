"""``skidsteer sweep SPEC.toml``: a table of tasks (plan, profile, check, fit, compare) run on
Dask distributed, with a results table (Parquet and CSV), a summary and plots."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from skidsteer.model.errors import InputError

from ._common import Progress, emit, out_dir
from ._io import check_io

#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": ("tasks/*.json", "results.parquet", "results.csv", "drift.parquet", "drift.csv", "route_energy.png", "planner_cost.png", "drift.png", "arena/*")}  # skidsteer.sweeps.sweep.OUTPUT_NAMES
READS = {"spec": "spec"}
NAME = "sweep"
HELP = "run a sweep of tasks (plan, profile, check, fit, compare) from a spec on Dask distributed; results as Parquet/CSV and plots"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    from skidsteer.sweeps.sweep_spec import available_specs

    p.add_argument("spec", metavar="SPEC.toml", help=f"sweep spec: a TOML file or an embedded name ({', '.join(available_specs())})")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on an existing Dask cluster (e.g. tcp://host:8786) instead of a local one")
    p.add_argument("--workers", type=int, default=None, metavar="N", help="worker processes of the local cluster (default: one per core); 0 runs the tasks in this process without Dask")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder: tasks/KEY.json per task, results.parquet/.csv, summary plots (default sweep-NAME)")
    p.add_argument("--resume", action="store_true", help="keep the tasks already done in --out (same inputs, same file contents) and run the rest")
    p.add_argument("--json", action="store_true", help="print one JSON summary object instead of text")


class _Printer:
    """Progress on stderr, one bar (``_common.Progress``) per stage of the sweep."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.stage: int | None = None
        self.bar: Progress | None = None

    def __call__(self, st: Any) -> None:
        if st.stage != self.stage:
            self.close()
            self.stage, self.bar = st.stage, Progress(f"sweep {self.name} stage {st.stage + 1}", st.total, every_s=None if sys.stderr.isatty() else 10.0)
        assert self.bar is not None
        self.bar.update(st.done, f"done ({st.skipped} kept from before), {st.running} running, {st.failed} failed")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.done()
            self.bar = None


def run(args: argparse.Namespace) -> int:
    """Run the command on its parsed flags and print the report (text, or JSON with ``--json``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    int
        The exit status: 0 done, 1 a negative answer (infeasible, no route, failed), 2 bad input.
    """
    from skidsteer.sweeps.sweep import run_sweep
    from skidsteer.sweeps.sweep_cluster import check_scheduler_address, dashboard_of, dask_client, max_local_workers
    from skidsteer.sweeps.sweep_report import summarise
    from skidsteer.sweeps.sweep_spec import load_spec

    spec = load_spec(args.spec)  # every check before anything runs
    if args.workers is not None and args.workers < 0:
        raise InputError(f"--workers {args.workers}: must be >= 0")
    if args.scheduler and args.workers is not None:
        raise InputError("give --scheduler or --workers, not both (an existing cluster has its own workers)")
    if args.workers is not None and args.workers > max_local_workers():
        raise InputError(f"--workers {args.workers}: more worker processes than this machine runs at once (at most {max_local_workers()}, one per core): "
                         "each is a Python process with the model loaded, and more only wait for each other; give at most that, or --scheduler for a cluster")
    if args.scheduler:
        check_scheduler_address(args.scheduler)
    if not args.out:
        args.out = f"sweep-{spec.name}"
        check_io(args)  # the default folder, checked as a given one was
    d = out_dir(args)
    assert d is not None
    printer = _Printer(spec.name)
    grid = Progress(f"sweep {spec.name} expanding the spec", None, every_s=None if sys.stderr.isatty() else 10.0, unit="combinations")

    def expanding(done: int, total: int) -> None:
        grid.total = total
        grid.update(done)
        if done >= total:
            grid.done()

    t0 = time.monotonic()
    if args.workers == 0:
        res = run_sweep(spec, d, client=None, resume=args.resume, progress=printer, expanding=expanding)
        where = "this process"
    else:
        sys.stderr.write(f"sweep {spec.name}: " + (f"connecting to {args.scheduler}" if args.scheduler else f"starting a local cluster of {args.workers or 'one per core'} worker processes") + "\n")
        with dask_client(args.scheduler, args.workers) as client:
            dash = dashboard_of(client)
            where = args.scheduler or f"local cluster of {len(client.scheduler_info().get('workers', {}))} worker processes"
            sys.stderr.write(f"sweep {spec.name}: {where}" + (f", dashboard {dash}" if dash else ", no dashboard (pip install bokeh for one)") + "\n")
            res = run_sweep(spec, d, client=client, resume=args.resume, progress=printer, expanding=expanding)
    printer.close()
    wall = time.monotonic() - t0
    rep = summarise(res, d)
    report: dict[str, Any] = {
        "status": "ok" if res.failed == 0 else "some tasks failed",
        "name": spec.name, "task": spec.task, "spec": spec.source, "ran_on": where, "dashboard": res.dashboard,
        "tasks": len(res.records), "ran": res.ran, "kept": res.skipped, "failed": res.failed, "wall_s": wall, "out": str(d), **rep,
        "errors": [{"key": r["key"], "label": r.get("label"), "error": r["error"]} for r in res.records if r["status"] == "failed"][:20],
    }
    emit(args, report, lambda: _text(report))
    return 0 if res.failed == 0 else 1


def _text(rep: dict[str, Any]) -> str:
    L = [f"sweep {rep['name']} ({rep['task']}): {rep['tasks']} tasks, {rep['ran']} run on {rep['ran_on']}, {rep['kept']} kept from before, "
         f"{rep['failed']} failed, {rep['wall_s']:.1f} s"]
    for e in rep["errors"]:
        L.append(f"  failed {e['label'] or e['key']}: {e['error']}")
    if "routes" in rep:
        s = rep["routes"]
        L.append(f"route energy over {s['samples']} samples of the fit's parameters ({s['uncertainty']}):")
        for c in s["candidates"]:
            if c["n"]:
                L.append(f"  {c['label']:28s} nominal {c['nominal_energy_j']:.1f} J, mean {c['mean_energy_j']:.1f} J, 5-95 % {c['p5_energy_j']:.1f}..{c['p95_energy_j']:.1f} J, "
                         f"cheapest in {100 * (c['cheapest_share'] or 0):.0f} %" + ("  <- chosen" if c["chosen"] else ""))
            else:
                L.append(f"  {c['label']:28s} no profile ({c['plan_result']})")
    if "planners" in rep:
        L.append("planners (median over seeds):")
        for g in rep["planners"]["groups"]:
            e = f"{g['median_energy_j']:.1f} J" if g["median_energy_j"] is not None else "-"
            L.append(f"  {g['map']:10s} {g['objective']:8s} {g['planner']:8s} solved {g['solved']}/{g['runs']}, energy {e}")
    if "arena" in rep:
        L.append(f"OMPL Benchmark logs: {', '.join(rep['arena']['logs'])}; Planner Arena database {rep['arena']['database']}")
    if "fleet" in rep:
        f = rep["fleet"]
        L.append(f"fleet drift of {', '.join(f['parameters'])} (first to last day): ")
        for k, per in f["drift"].items():
            for robot, d in per.items():
                L.append(f"  {robot:10s} {k:6s} {d['first']:.4g} -> {d['last']:.4g}" + (f" ({d['change_pct']:+.1f} %)" if d["change_pct"] is not None else ""))
        L.append(f"drift table: {f['table']['csv']}")
    L.append(f"table: {rep['table']['parquet']}, {rep['table']['csv']}")
    for p in rep["plots"]:
        L.append(f"plot: {p}")
    return "\n".join(L)
