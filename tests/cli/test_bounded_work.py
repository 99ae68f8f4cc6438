"""Bounded work (issue 21): sizes that would run for hours or exhaust memory are refused
with one line (exit 2) before anything runs: ``profile``/``pareto --nodes``, ``experiment
--budget-s``, ``sweep --workers`` beyond the cores, a grid of too many tasks, a scheduler
address that is none."""

from __future__ import annotations

from pathlib import Path

import pytest

from skidsteer.cli import main


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err: str) -> bool:
    return len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.fixture()
def wp(tmp_path):
    f = tmp_path / "wp.csv"
    f.write_text("x,y\n0,0\n1,0\n2,0.5\n3,1.5\n")
    return f


@pytest.mark.parametrize("cmd", ["profile", "pareto"])
def test_nodes_beyond_the_bound_are_refused(capsys, wp, cmd):
    from skidsteer.commands._limits import MAX_NODES

    code, _, err = run(capsys, cmd, wp, "--nodes", 100000)
    assert code == 2 and one_line(err) and "--nodes 100000" in err and str(MAX_NODES) in err, err


@pytest.mark.parametrize("budget", ["1e7", "1801", "inf"])
def test_experiment_budget_beyond_half_an_hour_is_refused(capsys, tmp_path, budget):
    code, _, err = run(capsys, "experiment", "--budget-s", budget, "--out", tmp_path / "o")
    assert code == 2 and one_line(err) and "--budget-s" in err, err
    assert not (tmp_path / "o").exists()


SPEC = '[sweep]\nname = "s"\ntask = "check"\n\n[set]\nvehicle = "pioneer3at"\nterrain = "vinyl"\n\n[grid]\n{grid}\n'


@pytest.fixture()
def spec(tmp_path):
    f = tmp_path / "spec.toml"
    f.write_text(SPEC.format(grid="speed = [0.1, 0.2]\nradius = [1.0, 2.0]"))
    return f


def test_sweep_workers_beyond_the_cores_are_refused_before_anything_starts(capsys, tmp_path, spec):
    from skidsteer.sweeps.sweep_cluster import max_local_workers

    n = max_local_workers() + 1
    code, _, err = run(capsys, "sweep", spec, "--workers", n, "--out", tmp_path / "o")
    assert code == 2 and one_line(err) and f"--workers {n}" in err and f"at most {max_local_workers()}" in err, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("address,match", [("not an address", "not a scheduler address"), ("notanaddress", "missing port"),
                                           ("tcp://host:0", "outside 1..65535"), ("tcp://host:99999", "outside 1..65535"),
                                           ("foo://host:1", "unknown protocol")])
def test_sweep_scheduler_that_is_not_an_address(capsys, tmp_path, spec, address, match):
    code, _, err = run(capsys, "sweep", spec, "--scheduler", address, "--out", tmp_path / "o")
    assert code == 2 and one_line(err) and match in err and "--scheduler" in err, err
    assert not (tmp_path / "o").exists()


def test_a_grid_of_too_many_tasks_is_refused(capsys, tmp_path):
    from skidsteer.sweeps.sweep_spec import MAX_TASKS

    f = tmp_path / "big.toml"
    vals = ", ".join(f"{0.01 * (k + 1):.2f}" for k in range(400))
    f.write_text(SPEC.format(grid=f"speed = [{vals}]\nradius = [{vals}]"))
    code, _, err = run(capsys, "sweep", f, "--workers", "0", "--out", tmp_path / "o")
    assert code == 2 and one_line(err) and "160,000 tasks" in err and f"{MAX_TASKS:,}" in err, err
    assert not (tmp_path / "o").exists()


def test_sweep_expansion_reports_progress_and_reads_each_file_once(tmp_path, monkeypatch):
    from skidsteer.sweeps import sweep_tasks as T
    from skidsteer.sweeps.sweep_spec import load_spec

    f = tmp_path / "p.toml"
    (tmp_path / "params.toml").write_text('[fit]\nvehicle = "pioneer3at"\nterrain = "vinyl"\n\n[parameters]\nmu = { value = 0.5, unit = "1" }\n')
    f.write_text(SPEC.format(grid="speed = [0.1, 0.2, 0.3]\nradius = [1.0, 2.0]").replace('terrain = "vinyl"\n', 'terrain = "vinyl"\nparams = "params.toml"\n', 1))
    spec = load_spec(f)
    opened = []
    real_open = open

    def counting_open(p, *a, **k):
        if str(p).endswith("params.toml"):
            opened.append(p)
        return real_open(p, *a, **k)

    T._DIGESTS.clear()
    monkeypatch.setattr("builtins.open", counting_open)
    seen = []
    tasks = T.expand(spec, lambda done, total: seen.append((done, total)))
    assert len(tasks) == 6 and seen[-1] == (6, 6) and len(seen) == 6
    assert len(opened) == 1  # the parameter file every task names is hashed once
    assert len({t.key for t in tasks}) == 6


def test_sweep_command_declares_what_the_library_writes():
    import skidsteer.commands.sweep as cmd
    from skidsteer.sweeps import sweep as S

    assert cmd.WRITES["out"] == S.OUTPUT_NAMES
    assert Path(S.__file__).name == "sweep.py"


def test_fit_reports_progress_on_every_long_step(simulated_log, pioneer, capsys, monkeypatch):
    """`fit` of a 1e6-row log showed one start line for minutes: reading (per cent of the
    rows, the columns, the checks), the data checks and preparing, the solver's evaluations,
    and each step after it (the scores, the uncertainty) are told, each bar ending at its end."""
    from skidsteer.model.measurement.logfit import fit_logs
    from skidsteer.model.measurement.logs import read_log

    v, t = pioneer
    path, _, _ = simulated_log("")
    pct = []

    class Seen:
        def update(self, done, what=""):
            pct.append(done)

    log = read_log(path, vehicle=v, progress=Seen())
    assert pct[-1] == 100 and pct == sorted(pct) and any(60 <= p < 90 for p in pct)
    steps = []
    fit_logs([log, log, log], v, t, ["mu"], held_out=[log], stages=lambda phase, k, n, what: steps.append((phase, k, n, what)))
    for phase, n in (("checking", 1 + 3), ("scoring", 2 * 3 + 3 + 1 + 2 + 1)):  # scores, refits, record; held out: score, prepare, record
        ks = [k for p, k, m, _ in steps if p == phase and m == n]
        assert ks == list(range(n + 1)), (phase, steps)
    assert any("refit without training log 3" in w for *_, w in steps)
    # the command: a line for each (every 0 s off a terminal)
    import skidsteer.commands.fit as F
    import skidsteer.progress as SP

    real = SP.Progress
    for where in (F, SP):
        monkeypatch.setattr(where, "Progress", lambda *a, **k: real(*a, **{**k, "every_s": 0.0}))
    assert main(["fit", str(path), "--free", "mu"]) == 0
    err = capsys.readouterr().err
    for line in ("fit: reading log 1 of 1", "100/100 % read", "fit: checking: 2/2 steps", "fit: solver:", "model evaluations",
                 "fit: scoring: 3/3 steps"):
        assert line in err, (line, err)
