"""A sweep's report (skidsteer/sweeps/sweep_report.py): one flat row per record in Parquet and
CSV with one type per column; the route-uncertainty summary counts how often each
candidate is cheapest and chooses the cheapest at the nominal values; plots say why a
panel is empty."""

from __future__ import annotations

import csv
import json
import math

import pytest

from skidsteer.figures.plots import figure_problems
from skidsteer.sweeps.sweep_report import route_summary, rows, write_table

pytest.importorskip("pyarrow")


def _rec(key, kind="check", status="done", figures=None, inputs=None, stage=0, **kw):
    return {"key": key, "kind": kind, "status": status, "stage": stage, "inputs": inputs or {}, "figures": figures or {},
            "timing": {"seconds": 0.5}, "result": kw.get("result", "ok"), "error": kw.get("error"), "label": kw.get("label", key)}


def test_rows_flatten_inputs_and_figures_with_lists_as_json_text():
    r = rows([_rec("a", inputs={"speed": 0.2, "free": ["mu", "K"]}, figures={"P_l_w": 3.0, "max": "inf"})])[0]
    assert r["in_speed"] == 0.2 and json.loads(r["in_free"]) == ["mu", "K"] and r["fig_P_l_w"] == 3.0
    assert r["fig_max"] == math.inf and r["seconds"] == 0.5 and r["status"] == "done"


def test_the_table_has_one_type_per_column_and_the_csv_the_same_rows(tmp_path):
    import pyarrow.parquet as pq

    recs = [_rec("a", figures={"x": 1, "y": 2.5}), _rec("b", status="failed", result=None, error="boom", figures={"x": 2.5}),
            _rec("c", figures={"y": "n/a"})]
    files = write_table(recs, tmp_path)
    t = pq.read_table(files["parquet"])
    assert t.column("fig_x").to_pylist() == [1.0, 2.5, None]  # int and float: float
    assert t.column("fig_y").to_pylist() == ["2.5", None, "n/a"]  # mixed: text
    with open(files["csv"]) as fh:
        got = list(csv.DictReader(fh))
    assert [g["key"] for g in got] == ["a", "b", "c"] and got[1]["error"] == "boom" and got[2]["fig_x"] == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv", "results.parquet"]  # no temporary left


def test_route_summary_counts_the_cheapest_per_sample_and_chooses_at_the_nominal_values():
    cands = [_rec("A", kind="plan", label="energy"), _rec("B", kind="plan", label="time")]
    energy = {"A": {-1: 100.0, 0: 90.0, 1: 120.0, 2: 95.0}, "B": {-1: 110.0, 0: 100.0, 1: 105.0, 2: 99.0}}
    prof = [_rec(f"{c}{s}", kind="route-profile", stage=1, figures={"candidate": c, "sample": s, "energy_j": e})
            for c, d in energy.items() for s, e in d.items()]
    s = route_summary(cands + prof)
    assert s["samples"] == 3 and s["chosen"] == "A"
    by = {c["key"]: c for c in s["candidates"]}
    assert by["A"]["cheapest_share"] == pytest.approx(2 / 3) and by["B"]["cheapest_share"] == pytest.approx(1 / 3)
    assert by["A"]["mean_energy_j"] == pytest.approx((90 + 120 + 95) / 3) and by["A"]["nominal_energy_j"] == 100.0
    assert by["A"]["chosen"] and not by["B"]["chosen"] and by["A"]["n"] == 3


def test_sweep_panels_without_data_say_why(saved, tmp_path):
    from skidsteer.sweeps.sweep_report import plot_planner_cost

    recs = [{"kind": "plan", "status": "done", "inputs": {"map": "lab", "objective": "energy", "planner": "lattice"}, "detail": {}},
            {"kind": "plan", "status": "done", "inputs": {"map": "lab", "objective": "time", "planner": "bitstar"},
             "detail": {"cost_trace": [[0.1, 0, 20.0], [0.5, 0, 15.0]]}}]
    plot_planner_cost(recs, tmp_path / "planner_cost.png")
    assert figure_problems(saved["planner_cost.png"]) == []
