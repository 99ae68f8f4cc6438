"""Sweeps on Dask distributed (skidsteer/sweeps/sweep.py, skidsteer/commands/sweep.py).

Every row of a sweep on a 2-worker LocalCluster equals the same task run in this process;
a worker killed mid-task and an interrupted-then-resumed sweep both end with a complete,
duplicate-free table; a task that raises is a failed row with its message. Tasks are tiny (arc checks, plans of a
few hundred iterations on the lab map)."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from skidsteer import cli  # noqa: E402
from skidsteer.sweeps import sweep as S  # noqa: E402
from skidsteer.sweeps.sweep_runners import run_task  # noqa: E402
from skidsteer.sweeps.sweep_spec import load_spec  # noqa: E402
from skidsteer.sweeps.sweep_tasks import expand  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

CHECK_SPEC = """
[sweep]
name = "arcs"
task = "check"
[set]
vehicle = "pioneer3at"
[grid]
terrain = ["vinyl", "asphalt"]
speed = [-1.0, 0.2, 0.6]
radius = [0.3, 1.0, inf]
"""

PLAN_SPEC = """
[sweep]
name = "plans"
task = "plan"
{extra}
[set]
map = "lab"
planner = "rrtstar"
time_s = 60.0
iterations = {iterations}
{set_extra}
[grid]
seed = {seeds}
objective = {objectives}
"""


def _write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(text)
    return p


def _plan_spec(tmp: Path, seeds=(1, 2), objectives=("energy",), iterations=60, extra="", set_extra="", name="plans.toml") -> Path:
    return _write(tmp, name, PLAN_SPEC.format(extra=extra, set_extra=set_extra, iterations=iterations, seeds=json.dumps(list(seeds)), objectives=json.dumps(list(objectives))))


def _table(out: Path) -> list[dict]:
    import pyarrow.parquet as pq

    return pq.read_table(out / "results.parquet").to_pylist()


@pytest.fixture(scope="module")
def cluster():
    """One 2-worker LocalCluster of processes for the tests that pass --scheduler."""
    import logging

    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0", silence_logs=logging.ERROR) as lc:
        with Client(lc) as client:
            yield lc, client


def test_local_cluster_rows_equal_in_process_runs(tmp_path, capsys):
    """The default path (a new LocalCluster of 2 worker processes): every record equals
    run_task of the same task in this process; the task that raises is a failed row."""
    spec_path = _write(tmp_path, "arcs.toml", CHECK_SPEC)
    out = tmp_path / "out"
    code = cli.main(["sweep", str(spec_path), "--workers", "2", "--out", str(out), "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 1  # the speed -1 tasks raise: recorded as failed, the sweep went on
    tasks = expand(load_spec(spec_path))
    assert rep["tasks"] == len(tasks) == 18 and rep["ran"] == 18 and rep["failed"] == 6
    rows = {r["key"]: r for r in _table(out)}
    assert len(rows) == 18
    workers = set()
    for t in tasks:
        rec = S.read_record(out, t.key)
        ref = run_task(t.to_dict())
        assert rec["status"] == ref["status"] and rec["result"] == ref["result"] and rec["error"] == ref["error"]
        assert rec["figures"] == ref["figures"]  # identical figures, not just close
        assert rows[t.key]["status"] == rec["status"]
        if t.inputs["speed"] < 0:
            assert rec["status"] == "failed" and "forward speed" in rec["error"]
            assert rows[t.key]["error"] == rec["error"]
        else:
            assert rows[t.key]["fig_P_l_w"] == rec["figures"]["P_l_w"]
        workers.add(rec["worker"])
    assert len(workers) == 2  # both worker processes ran tasks
    # CSV: the same rows
    import csv

    with open(out / "results.csv") as fh:
        assert sorted(r["key"] for r in csv.DictReader(fh)) == sorted(rows)


def test_plan_rows_on_cluster_equal_in_process(tmp_path, cluster):
    lc, client = cluster
    spec = load_spec(_plan_spec(tmp_path, seeds=(1, 2), objectives=("energy", "time")))
    res = S.run_sweep(spec, tmp_path / "o", client=client)
    assert len(res.records) == 4 and res.failed == 0
    for rec in res.records:
        ref = run_task({k: rec[k] for k in ("kind", "inputs", "key", "stage", "label")})
        assert rec["result"] == ref["result"] == "ok"
        assert rec["figures"] == ref["figures"]
        assert rec["figures"]["stopped_by"] == "iterations"  # reproducible: stopped by the budget


def test_killed_worker_task_is_retried_and_table_complete(tmp_path, cluster):
    lc, client = cluster
    spec = load_spec(_plan_spec(tmp_path, seeds=(1, 2, 3, 4, 5), objectives=("energy",), iterations=80))
    killed: list[int] = []

    def kill_one(st):
        if killed or st.stage != 0:
            return
        busy = [w for w, keys in client.processing().items() if keys]
        if not busy:
            return
        pids = client.run(os.getpid)
        pid = pids[busy[0]]
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    res = S.run_sweep(spec, tmp_path / "o", client=client, progress=kill_one)
    assert killed, "no worker was busy to kill"
    assert res.failed == 0 and len(res.records) == 5
    assert len({r["key"] for r in res.records}) == 5
    assert all(r["status"] == "done" and r["result"] == "ok" for r in res.records)
    rows = expand(spec)
    from skidsteer.sweeps.sweep_report import write_table

    write_table(res.records, tmp_path / "o")
    keys = [r["key"] for r in _table(tmp_path / "o")]
    assert sorted(keys) == sorted(t.key for t in rows)
    assert killed[0] not in {int(r["worker"].split(":")[1]) for r in res.records}  # nothing came from the dead process
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it


def test_resume_after_interrupted_sweep(tmp_path, cluster, capsys):
    lc, client = cluster
    spec_path = _plan_spec(tmp_path, seeds=(1, 2, 3, 4, 5, 6), objectives=("energy",), iterations=40)
    spec = load_spec(spec_path)
    out = tmp_path / "o"

    def interrupt(st):
        if st.done >= 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        S.run_sweep(spec, out, client=client, progress=interrupt)
    first = sorted(p.stem for p in (out / "tasks").glob("*.json"))
    assert 2 <= len(first) < 6
    assert not list((out / "tasks").glob("*.part"))  # nothing half-written
    addr = lc.scheduler_address
    code = cli.main(["sweep", str(spec_path), "--scheduler", addr, "--out", str(out), "--resume", "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0
    assert rep["kept"] == len(first) and rep["ran"] == 6 - len(first) and rep["tasks"] == 6
    keys = [r["key"] for r in _table(out)]
    assert len(keys) == len(set(keys)) == 6
    assert set(first) <= set(keys)
    # the kept records are the files of the first run, untouched
    assert all(S.read_record(out, k)["status"] == "done" for k in keys)


def test_planner_benchmark_arena_logs(tmp_path, cluster, capsys):
    lc, client = cluster
    spec_path = _plan_spec(tmp_path, seeds=(1, 2), objectives=("energy", "length"), iterations=100000, extra="arena = true", set_extra="trace_dt = 0.1")
    spec_path.write_text(spec_path.read_text().replace("time_s = 60.0", "time_s = 0.5"))
    out = tmp_path / "o"
    code = cli.main(["sweep", str(spec_path), "--scheduler", lc.scheduler_address, "--out", str(out), "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0, rep["errors"]
    db = Path(rep["arena"]["database"])
    assert db.is_file() and len(rep["arena"]["logs"]) == 2
    con = sqlite3.connect(db)
    try:
        assert con.execute("select count(*) from experiments").fetchone()[0] == 2
        assert con.execute("select count(*) from runs").fetchone()[0] == 4
        n_prog = con.execute("select count(*) from progress").fetchone()[0]
    finally:
        con.close()
    assert n_prog >= 4  # the cost traces became progress rows
    assert Path(out / "planner_cost.png").is_file()
    groups = rep["planners"]["groups"]
    assert {(g["objective"], g["runs"]) for g in groups} == {("energy", 2), ("length", 2)}


def _make_fleet(root: Path, truth: dict, duration: float = 20.0) -> None:
    """Simulated logs ROOT/ROBOT/DAY/run.csv of pioneer3at on vinyl with the given mu, K
    and no-load current acting in the plant (realistic noise)."""
    from skidsteer.model import params as P
    from skidsteer.model.effects import library, parse_effect_specs
    from skidsteer.model.programs import program
    from skidsteer.model.simulate import Noise, simulate, write_simulated_log

    v = P.vehicle("pioneer3at")
    lib = library()
    for k, ((robot, day), (mu, K, i0)) in enumerate(sorted(truth.items())):
        t = P.with_values(v, P.terrain("vinyl"), {"mu": mu, "K": K})[1]
        effs, vals = parse_effect_specs([f"no-load-current={i0}"], lib)
        res = simulate(v, t, program("mixed-short"), effects=effs, values=vals, duration=duration)
        d = root / robot / day
        d.mkdir(parents=True, exist_ok=True)
        write_simulated_log(d / "run.csv", res, Noise.parse("realistic"), seed=k)


def test_fleet_fit_drift(tmp_path, cluster, capsys, monkeypatch):
    """The embedded fleet-fit spec on a simulated fleet whose mu falls and K and the no-load
    current rise from day to day: the fits recover each day's values (the plant's truth,
    not the code's output)."""
    lc, client = cluster
    truth = {("r1", "2026-12-01"): (0.50, 0.010, 0.3), ("r1", "2026-12-02"): (0.44, 0.013, 0.5),
             ("r2", "2026-12-01"): (0.55, 0.008, 0.3), ("r2", "2026-12-02"): (0.52, 0.009, 0.3)}
    _make_fleet(tmp_path / "fleet-logs", truth)
    monkeypatch.chdir(tmp_path)
    code = cli.main(["sweep", "fleet-fit", "--scheduler", lc.scheduler_address, "--out", "out", "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0, rep["errors"]
    assert rep["tasks"] == 4
    import pyarrow.parquet as pq

    drift = pq.read_table(tmp_path / "out" / "drift.parquet").to_pylist()
    assert len(drift) == 4
    for row in drift:
        mu, K, i0 = truth[(row["in_robot"], row["in_day"])]
        assert row["fig_mu"] == pytest.approx(mu, rel=0.05)
        assert row["fig_K"] == pytest.approx(K, rel=0.10)
        assert row["fig_i_0"] == pytest.approx(i0, rel=0.10)
    dr = rep["fleet"]["drift"]
    assert dr["mu"]["r1"]["change"] < 0 and dr["K"]["r1"]["change"] > 0 and dr["i_0"]["r1"]["change"] == pytest.approx(0.2, abs=0.04)
    assert (tmp_path / "out" / "drift.png").is_file()


def test_route_uncertainty_small(tmp_path, cluster):
    lc, client = cluster
    params = REPO / "scenarios" / "sweeps" / "data" / "outdoor-asphalt-fit.toml"
    spec_path = _write(tmp_path, "ru.toml", f"""
[sweep]
name = "ru"
task = "route-uncertainty"
[set]
map = "lab"
params = "{params}"
params_terrain = "vinyl"
planner = "rrtstar"
iterations = 60
time_s = 60.0
[grid]
objective = ["energy", "time"]
[samples]
n = 4
seed = 3
""")
    spec = load_spec(spec_path)
    res = S.run_sweep(spec, tmp_path / "o", client=client)
    assert len(res.records) == 2 + 2 * 5 and res.failed == 0
    from skidsteer.sweeps.sweep_report import route_summary, summarise

    s = route_summary(res.records)
    assert s["samples"] == 4
    assert sum(c["cheapest_share"] for c in s["candidates"]) == pytest.approx(1.0)
    assert sum(c["chosen"] for c in s["candidates"]) == 1
    # each candidate's energy at sample k re-computed in this process
    rec = next(r for r in res.records if r["kind"] == "route-profile" and r["figures"]["sample"] == 2)
    assert run_task({k: rec[k] for k in ("kind", "inputs", "key", "stage", "label")})["figures"] == rec["figures"]
    rep = summarise(res, tmp_path / "o")
    assert Path(rep["plots"][0]).is_file()
