"""Results of a sweep: the table (Parquet via pyarrow, and CSV; one row per task), the
summaries of the three kinds of sweep with their plots, and OMPL Benchmark logs of a plan
sweep (which Planner Arena reads).

Rows: ``key, stage, kind, label, status (done | failed), result (the library's status),
error, worker, seconds``, then ``in_<name>`` for every input and ``fig_<name>`` for every
figure. Files named by an input are shown by their path; a route (route-uncertainty's
second stage) by its candidate's key.
"""

from __future__ import annotations

import csv
import io
import json
import math
import socket
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from skidsteer.model.fileio import atomic_path, write_text_atomic
from skidsteer.sweeps.sweep_tasks import planner_label, sample_parameters

_SKIP_INPUTS = {"route", "values"}  # large inputs kept in the task files only


def rows(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One flat row per record (lists as JSON text, so every column has one type).

    Parameters
    ----------
    records : sequence of dict
        The task records.

    Returns
    -------
    list of dict
    """
    out = []
    for r in records:
        row: dict[str, Any] = {
            "key": r["key"], "stage": r.get("stage", 0), "kind": r["kind"], "label": r.get("label", ""),
            "status": r["status"], "result": r.get("result"), "error": r.get("error"), "worker": r.get("worker"),
            "seconds": (r.get("timing") or {}).get("seconds"),
        }
        for k, v in r.get("inputs", {}).items():
            if k not in _SKIP_INPUTS:
                row[f"in_{k}"] = _cell(v)
        for k, v in (r.get("figures") or {}).items():
            row[f"fig_{k}"] = _cell(v)
        out.append(row)
    return out


def _cell(v: Any) -> Any:
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    if v in ("inf", "-inf", "nan"):
        return float(v)
    return v


def _columns(rs: Sequence[Mapping[str, Any]]) -> list[str]:
    cols: list[str] = []
    for r in rs:
        cols += [c for c in r if c not in cols]
    return cols


def write_table(records: Sequence[Mapping[str, Any]], out: Path, stem: str = "results") -> dict[str, str]:
    """``OUT/STEM.parquet`` and ``OUT/STEM.csv``, each written whole or not at all.

    Parameters
    ----------
    records : sequence of dict
        The task records.
    out : Path
        The folder.
    stem : str
        The file names' stem.

    Returns
    -------
    dict of str to str
        ``{"parquet": ..., "csv": ...}``.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    rs = rows(records)
    cols = _columns(rs)
    arrays = {}
    for c in cols:
        vals = [r.get(c) for r in rs]
        kinds = {type(v) for v in vals if v is not None}
        if kinds <= {int, float} and float in kinds:
            vals = [None if v is None else float(v) for v in vals]
        elif len(kinds) > 1:
            vals = [None if v is None else str(v) for v in vals]
        arrays[c] = pa.array(vals) if any(v is not None for v in vals) else pa.nulls(len(vals), pa.string())
    table = pa.table(arrays)
    pq_path, csv_path = out / f"{stem}.parquet", out / f"{stem}.csv"
    with atomic_path(pq_path) as tmp:
        pq.write_table(table, tmp)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rs:
        w.writerow({c: ("" if r.get(c) is None else r.get(c)) for c in cols})
    write_text_atomic(csv_path, buf.getvalue())
    return {"parquet": str(pq_path), "csv": str(csv_path)}


def _num(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


# ---------------------------------------------------------------------------------------
# route uncertainty


def route_summary(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Energy distribution of each candidate route over the samples and how often each is
    the cheapest; the chosen route is the one cheapest with the fit's nominal values.

    Parameters
    ----------
    records : sequence of dict
        The records of a route-uncertainty sweep.

    Returns
    -------
    dict
    """
    cands = [r for r in records if r.get("stage", 0) == 0]
    prof = [r for r in records if r["kind"] == "route-profile" and r["status"] == "done"]
    by: dict[str, dict[int, float]] = {}
    for r in prof:
        f = r["figures"]
        by.setdefault(f["candidate"], {})[int(f["sample"])] = _num(f["energy_j"])
    out: dict[str, Any] = {"candidates": [], "samples": 0}
    samples = sorted({k for d in by.values() for k in d if k >= 0})
    out["samples"] = len(samples)
    cheapest: dict[str, int] = {}
    for s in samples:
        e = {c: d.get(s, math.nan) for c, d in by.items()}
        fin = {c: v for c, v in e.items() if math.isfinite(v)}
        if fin:
            c = min(fin, key=fin.get)
            cheapest[c] = cheapest.get(c, 0) + 1
    nominal = {c: d.get(-1, math.nan) for c, d in by.items()}
    fin_nom = {c: v for c, v in nominal.items() if math.isfinite(v)}
    chosen = min(fin_nom, key=fin_nom.get) if fin_nom else None
    for r in cands:
        k = r["key"]
        e = np.array([v for s, v in sorted(by.get(k, {}).items()) if s >= 0 and math.isfinite(v)])
        out["candidates"].append({
            "key": k, "label": r.get("label", ""), "plan_result": r.get("result"), "plan_energy_j": (r.get("figures") or {}).get("energy_j"),
            "nominal_energy_j": nominal.get(k), "n": int(e.size),
            "mean_energy_j": float(e.mean()) if e.size else None, "std_energy_j": float(e.std(ddof=1)) if e.size > 1 else None,
            "p5_energy_j": float(np.percentile(e, 5)) if e.size else None, "p95_energy_j": float(np.percentile(e, 95)) if e.size else None,
            "cheapest_share": cheapest.get(k, 0) / len(samples) if samples else None, "chosen": k == chosen,
        })
    out["chosen"] = chosen
    return out


def plot_route(summary: Mapping[str, Any], records: Sequence[Mapping[str, Any]], path: Path) -> str:
    """The energy distribution of each candidate route over the parameter samples.

    Parameters
    ----------
    summary : dict
        ``route_summary``.
    records : sequence of dict
        The records.
    path : Path
        The PNG file.

    Returns
    -------
    str
        The file written.
    """
    from skidsteer.figures.plots import savefig, use_agg

    use_agg()
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.8))
    energies = {}
    for r in records:
        if r["kind"] == "route-profile" and r["status"] == "done" and int(r["figures"]["sample"]) >= 0:
            energies.setdefault(r["figures"]["candidate"], []).append(_num(r["figures"]["energy_j"]))
    allv = [v for vs in energies.values() for v in vs if math.isfinite(v)]
    bins = np.linspace(min(allv), max(allv), 30) if allv and max(allv) > min(allv) else 10
    for k, c in enumerate(summary["candidates"]):
        vs = [v for v in energies.get(c["key"], []) if math.isfinite(v)]
        if not vs:
            continue
        share = c["cheapest_share"] or 0.0
        lab = f"{c['label']}: cheapest in {100 * share:.0f} % of samples" + (" (chosen)" if c["chosen"] else "")
        ax.hist(vs, bins=bins, alpha=0.55, color=f"C{k}", label=lab, edgecolor="k" if c["chosen"] else None, linewidth=1.2 if c["chosen"] else 0)
        if c["chosen"] and c["nominal_energy_j"] is not None:
            ax.axvline(c["nominal_energy_j"], color=f"C{k}", ls="--", lw=2, label="chosen route at the fit's nominal values")
    ax.set_xlabel("route energy [J] (speed profile per sample of the fitted parameters)")
    ax.set_ylabel("samples")
    ax.set_title(f"route energy under the calibration's uncertainty ({summary['samples']} samples)")
    ax.legend(fontsize=8)
    return savefig(fig, path)


# ---------------------------------------------------------------------------------------
# planner benchmark


def planner_summary(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Per map, objective and planner (``sweep.planner_label``: an OMPL planner alone, with
    the lattice check after it, or the lattice): runs, runs with a route, runs where OMPL
    itself found one, median exact energy, time, length and planner cost, and the median
    exact objective over the lattice's (the deterministic reference; ``None`` without a
    lattice run for that map and objective).

    Parameters
    ----------
    records : sequence of dict
        The records of a plan sweep.

    Returns
    -------
    dict
    """
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        if r["kind"] != "plan":
            continue
        i = r["inputs"]
        groups.setdefault((str(i.get("map")), str(i.get("objective", "energy")), planner_label(i)), []).append(r)
    key_of = {"energy": "energy_j", "time": "time_s", "length": "length_m"}
    out = []
    for (m, o, p), rs in sorted(groups.items()):
        ok = [r for r in rs if r["status"] == "done" and r.get("result") == "ok"]

        def med(name: str, runs: Sequence[Mapping[str, Any]] = ok) -> float | None:
            vals = [_num(r["figures"].get(name)) for r in runs]
            vals = [v for v in vals if math.isfinite(v)]
            return float(np.median(vals)) if vals else None

        out.append({"map": m, "objective": o, "planner": p, "runs": len(rs), "solved": len(ok), "failed": sum(r["status"] == "failed" for r in rs),
                    "ompl_solved": sum(bool((r.get("figures") or {}).get("ompl_solved")) for r in rs) if p != "lattice" else None,
                    "median_energy_j": med("energy_j"), "median_time_s": med("time_s"), "median_length_m": med("length_m"),
                    "median_planner_cost": med("planner_cost")})
    ref = {(g["map"], g["objective"]): g for g in out if g["planner"] == "lattice"}
    for g in out:
        k = key_of.get(g["objective"])
        lat = ref.get((g["map"], g["objective"]))
        mine = g.get(f"median_{k}") if k else None
        base = lat.get(f"median_{k}") if lat and k else None
        g["vs_lattice"] = mine / base if mine is not None and base else None
    return {"groups": out}


def plot_planner_cost(records: Sequence[Mapping[str, Any]], path: Path) -> str:
    """The planner's best cost over time, one line per run, one colour per planner, one
    panel per map and objective.

    Parameters
    ----------
    records : sequence of dict
        The records of a plan sweep.
    path : Path
        The PNG file.

    Returns
    -------
    str
        The file written.
    """
    from skidsteer.figures.plots import savefig, use_agg

    use_agg()
    import matplotlib.pyplot as plt

    panels: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        if r["kind"] == "plan" and r["status"] == "done":
            panels.setdefault((str(r["inputs"].get("map")), str(r["inputs"].get("objective", "energy"))), []).append(r)
    maps = sorted({m for m, _ in panels}) or ["none"]
    objs = sorted({o for _, o in panels}) or ["none"]
    fig, axes = plt.subplots(len(maps), len(objs), figsize=(5.0 * len(objs), 3.6 * len(maps)), squeeze=False)
    for ax, key in zip(axes.ravel(), [(m, o) for m in maps for o in objs]):
        colours: dict[str, str] = {}
        for r in panels.get(key, []):
            p = planner_label(r["inputs"])
            col = colours.setdefault(p, f"C{len(colours)}")
            tr = [(t, c) for t, _, c in ((r.get("detail") or {}).get("cost_trace") or []) if math.isfinite(_num(c))]
            if tr:
                ax.step([t for t, _ in tr], [_num(c) for _, c in tr], where="post", color=col, alpha=0.7, lw=1,
                        label=p if p not in [h.get_label() for h in ax.get_lines()] else None)
        ax.set_title(f"{key[0]} / {key[1]}")
        ax.set_xlabel("planning time [s]")
        ax.set_ylabel("best cost [" + ("m" if key[1] == "length" else "s" if key[1] == "time" else "J") + "]")
        ax.grid(alpha=0.3)
        if ax.get_lines():
            ax.legend(fontsize=8)
        else:  # never an empty 0-1 panel without a word: say why there is no line
            runs = panels.get(key, [])
            why = ("no finished plan run for this map and objective" if not runs else
                   "no cost trace: " + ", ".join(sorted({planner_label(r["inputs"]) for r in runs}))
                   + " reported none (the lattice searches once; an OMPL run that found no route has none)")
            ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center", fontsize=8, wrap=True)
    fig.suptitle("planner cost over time (one line per seed)")
    return savefig(fig, path)


def write_ompl_logs(records: Sequence[Mapping[str, Any]], out: Path) -> dict[str, Any]:
    """OMPL Benchmark logs of a plan sweep, one experiment per map and objective, each
    seed one run of its planner (``sweep.planner_label``: OMPL alone, OMPL with the
    lattice check, the lattice), the cost trace as the "best cost" progress property; then
    ``planner_arena.db`` through ``ompl.tools.readBenchmarkLog`` (what
    ``ompl_benchmark_statistics`` does), which Planner Arena opens.

    Every value is the run's own: ``solved`` and the status "Exact solution" only when the
    planner itself found a route (for OMPL alone: OMPL's exact solution; a run without one
    is "Timeout" with cost ``inf``), each run's seed (a run property; the header's seed is
    the first run's), and the memory each run took (the process's resident set after the
    run less before, MB; the header's per-run memory is the largest measured).

    Parameters
    ----------
    records : sequence of dict
        The records of a plan sweep.
    out : Path
        The folder.

    Returns
    -------
    dict
        The log files and the database written.
    """
    from ompl import tools as ot

    from skidsteer.planner.search.ompl_adapter import PLANNERS

    out.mkdir(parents=True, exist_ok=True)
    exps: dict[tuple[str, str], dict[str, list[Mapping[str, Any]]]] = {}
    for r in records:
        if r["kind"] == "plan":
            i = r["inputs"]
            exps.setdefault((str(i.get("map")), str(i.get("objective", "energy"))), {}).setdefault(planner_label(i), []).append(r)
    logs = []
    host = socket.gethostname()
    props = [("best cost", "REAL"), ("correct solution", "BOOLEAN"), ("iterations", "INTEGER"), ("solution length", "REAL"),
             ("solved", "BOOLEAN"), ("status", "ENUM"), ("time", "REAL"), ("memory", "REAL"), ("seed", "INTEGER"),
             ("exact energy", "REAL"), ("exact time", "REAL")]
    for (m, o), planners in sorted(exps.items()):
        n_runs = max(len(v) for v in planners.values())
        max_time = max(_num(r["inputs"].get("time_s", 2.0)) for v in planners.values() for r in v)
        runs_all = [r for v in planners.values() for r in v]
        seeds = [int(r["inputs"]["seed"]) for r in runs_all if r["inputs"].get("seed") is not None]
        mems = [_num((r.get("timing") or {}).get("memory_mb")) for r in runs_all]
        mem_max = max([x for x in mems if math.isfinite(x)], default=0.0)
        L = ["OMPL version 2.0.1", f"Experiment {m}-{o}", "2 experiment properties", f"objective STRING = {o}", "source STRING = skidsteer sweep",
             f"Running on {host}", f"Starting at {time.strftime('%Y-%m-%d %H:%M:%S')}", "<<<|", f"skidsteer sweep: map {m}, objective {o}", "|>>>",
             "<<<|", "|>>>", f"{seeds[0] if seeds else 0} is the random seed", f"{max_time:g} seconds per run", f"{math.ceil(mem_max):d} MB per run",
             f"{n_runs} runs per planner",
             f"{sum(_num(r.get('timing', {}).get('seconds')) for r in runs_all):g} seconds spent to collect the data",
             "1 enum type", "status|Unknown status|Invalid start|Invalid goal|Unrecognized goal type|Timeout|Approximate solution|Exact solution|Crash|Unknown status|Unknown status",
             f"{len(planners)} planners"]
        for p, runs in sorted(planners.items()):
            base, _, plus = p.partition("+")
            name = f"geometric_{PLANNERS.get(base, base)}" + (f"+{plus}" if plus else "")
            L += [name, "1 common properties", "seeds = " + " ".join(str(r["inputs"].get("seed", "-")) for r in runs),
                  f"{len(props)} properties for each run"] + [f"{a} {b}" for a, b in props] + [f"{len(runs)} runs"]
            for r in runs:
                L.append("; ".join(_ompl(v) for v in _run_values(r, alone=not plus and base != "lattice")) + "; ")
            L += ["3 progress properties for each run", "best cost REAL", "iterations INTEGER", "time REAL", f"{len(runs)} runs"]
            for r in runs:
                tr = (r.get("detail") or {}).get("cost_trace") or []
                L.append("".join(f"{_ompl(_num(c))},{int(it)},{_ompl(_num(t))},;" for t, it, c in tr))
            L.append(".")
        path = out / f"{m}_{o}.log"
        write_text_atomic(path, "\n".join(L) + "\n")
        logs.append(str(path))
    db = out / "planner_arena.db"
    import contextlib

    # readBenchmarkLog prints what it parses: keep stdout for our own report (--json)
    with atomic_path(db) as tmp, contextlib.redirect_stdout(io.StringIO()):
        tmp.unlink()
        ot.readBenchmarkLog(str(tmp), logs, False)
        ot.computeViews(str(tmp), False)
    return {"logs": logs, "database": str(db)}


#: the status enum's values (the order of the log's "status" enum line)
_TIMEOUT, _EXACT = 4, 6


def _run_values(r: Mapping[str, Any], alone: bool) -> list[Any]:
    """One run's property values, in the order of ``write_ompl_logs``'s ``props``.

    ``alone``: the run is an OMPL planner without the lattice check, so it is solved when
    OMPL itself found an exact solution and its cost is OMPL's; otherwise (with the lattice
    check, or the lattice) when the run returned a route, at that route's planner cost."""
    f = r.get("figures") or {}
    tm = r.get("timing") or {}
    done = r["status"] == "done" and r.get("result") == "ok"
    if alone:
        cost = _num(f.get("final_trace_cost") if f.get("final_trace_cost") is not None else f.get("ompl_cost"))
        solved = bool(f.get("ompl_solved")) and done and math.isfinite(cost)
    else:
        cost = _num(f.get("planner_cost"))
        solved = done and math.isfinite(cost)
    seed = r["inputs"].get("seed")
    return [cost if solved else math.inf, int(solved and bool(f.get("feasible"))), int(f.get("iterations") or 0),
            _num(f.get("length_m")) if solved else math.inf, int(solved), _EXACT if solved else _TIMEOUT,
            _num(tm.get("planning_s")), _num(tm.get("memory_mb")), int(seed) if seed is not None else -1,
            _num(f.get("energy_j")) if solved else math.inf, _num(f.get("time_s")) if solved else math.inf]


def _ompl(v: float) -> str:
    if isinstance(v, int):
        return str(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(float(v))


# ---------------------------------------------------------------------------------------
# fleet drift


def drift_summary(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The drift table: one row per robot and day with every fitted value and stderr.

    Parameters
    ----------
    records : sequence of dict
        The records of a fleet (fit) sweep.

    Returns
    -------
    dict
    """
    table = []
    names: list[str] = []
    for r in records:
        if r["kind"] != "fit":
            continue
        f = r.get("figures") or {}
        row = {"robot": r["inputs"].get("robot"), "day": r["inputs"].get("day"), "status": r["status"], "result": r.get("result"), "error": r.get("error")}
        for k, v in f.items():
            if k not in ("robot", "day", "logs"):
                row[k] = v
                if not k.endswith("_stderr") and not k.endswith("_pct") and k not in names:
                    names.append(k)
        table.append(row)
    table.sort(key=lambda r: (str(r["robot"]), str(r["day"])))
    drift = {}
    for k in names:
        per = {}
        for robot in sorted({str(r["robot"]) for r in table}):
            vals = [_num(r.get(k)) for r in table if str(r["robot"]) == robot and r["status"] == "done"]
            vals = [v for v in vals if math.isfinite(v)]
            if len(vals) >= 2:
                per[robot] = {"first": vals[0], "last": vals[-1], "change": vals[-1] - vals[0], "change_pct": 100 * (vals[-1] - vals[0]) / vals[0] if vals[0] else None}
        drift[k] = per
    return {"parameters": names, "table": table, "drift": drift}


def write_drift_table(summary: Mapping[str, Any], out: Path) -> dict[str, str]:
    """The drift table as ``OUT/drift.parquet`` and ``OUT/drift.csv``.

    Parameters
    ----------
    summary : dict
        ``drift_summary``.
    out : Path
        The folder.

    Returns
    -------
    dict of str to str
    """
    recs = [{"key": f"{r['robot']}/{r['day']}", "kind": "fit", "status": r["status"], "result": r.get("result"), "error": r.get("error"),
             "inputs": {"robot": r["robot"], "day": r["day"]}, "figures": {k: v for k, v in r.items() if k not in ("robot", "day", "status", "result", "error")}}
            for r in summary["table"]]
    return write_table(recs, out, "drift")


def plot_drift(summary: Mapping[str, Any], path: Path) -> str:
    """Each fitted value over the days, one line per robot, with its standard error.

    Parameters
    ----------
    summary : dict
        ``drift_summary``.
    path : Path
        The PNG file.

    Returns
    -------
    str
        The file written.
    """
    from skidsteer.figures.plots import savefig, use_agg

    use_agg()
    import matplotlib.pyplot as plt

    names = summary["parameters"] or ["none"]
    fig, axes = plt.subplots(len(names), 1, figsize=(7.5, 2.6 * len(names)), sharex=True, squeeze=False)
    days = sorted({str(r["day"]) for r in summary["table"]})
    for ax, k in zip(axes[:, 0], names):
        for j, robot in enumerate(sorted({str(r["robot"]) for r in summary["table"]})):
            rs = [r for r in summary["table"] if str(r["robot"]) == robot and r["status"] == "done" and r.get(k) is not None]
            x = [days.index(str(r["day"])) for r in rs]
            y = [_num(r[k]) for r in rs]
            e = [_num(r.get(f"{k}_stderr")) if r.get(f"{k}_stderr") is not None else 0.0 for r in rs]
            # a stderr larger than the value: the logs do not identify it; marked, no bar
            weak = [not (ei < abs(yi)) for yi, ei in zip(y, e)]
            ax.errorbar(x, y, yerr=[0.0 if w else ei for w, ei in zip(weak, e)], marker="o", capsize=3, color=f"C{j}", label=robot)
            if any(weak):
                ax.plot([xi for xi, w in zip(x, weak) if w], [yi for yi, w in zip(y, weak) if w], "x", color="k", ms=9, label="stderr > value: not identified")
        from skidsteer.model.params import PARAMETER_SPEC

        unit = PARAMETER_SPEC[k][0] if k in PARAMETER_SPEC else ""
        ax.set_ylabel(f"{k} [{unit or '1'}]")  # the symbol's SI unit (an effect's value: as fitted)
        ax.grid(alpha=0.3)
        if ax.get_lines():
            ax.legend(fontsize=8)
        else:
            ax.text(0.5, 0.5, "no finished fit gives this value", transform=ax.transAxes, ha="center", va="center", fontsize=8)
    axes[-1, 0].set_xticks(range(len(days)), days, rotation=30)
    axes[-1, 0].set_xlabel("day")
    fig.suptitle("fitted parameters per robot and day (error bars: one stderr)")
    return savefig(fig, path)


def summarise(result: Any, out: Path, plots: bool = True) -> dict[str, Any]:
    """Table, the kind's summary and its plots under ``out``; the JSON-able report.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    out : Path
        Its folder.
    plots : bool
        Draw the plots.

    Returns
    -------
    dict
    """
    recs = list(result.records)
    report: dict[str, Any] = {"table": write_table(recs, out), "plots": []}
    task = result.spec.task
    if task == "route-uncertainty":
        s = route_summary(recs)
        s["uncertainty"] = sample_parameters(result.spec.fixed["params"], 1, 0)[3]
        report["routes"] = s
        if plots and s["samples"]:
            report["plots"].append(plot_route(s, recs, out / "route_energy.png"))
    elif task == "plan":
        report["planners"] = planner_summary(recs)
        if plots:
            report["plots"].append(plot_planner_cost(recs, out / "planner_cost.png"))
        if result.spec.arena:
            report["arena"] = write_ompl_logs(recs, out / "arena")
    elif task == "fit":
        s = drift_summary(recs)
        report["fleet"] = {"parameters": s["parameters"], "drift": s["drift"], "table": write_drift_table(s, out)}
        if plots:
            report["plots"].append(plot_drift(s, out / "drift.png"))
    return report


__all__ = ["rows", "write_table", "route_summary", "planner_summary", "drift_summary", "write_ompl_logs", "summarise", "plot_route", "plot_planner_cost", "plot_drift"]
