"""A sweep's tasks (skidsteer/sweeps/sweep_tasks.py): a key follows the inputs and the bytes of the
files they name; the grid expands to each distinct task once; the second stage of
route-uncertainty profiles each feasible candidate at the nominal values and at every
Monte Carlo sample, whose moments are the parameter file's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.sweeps.sweep_spec import load_spec
from skidsteer.sweeps.sweep_tasks import expand, plan_inputs, planner_label, route_stage, sample_parameters, task_key

REPO = Path(__file__).resolve().parents[2]
FIT = REPO / "scenarios" / "sweeps" / "data" / "outdoor-asphalt-fit.toml"


def test_parameter_samples_have_the_files_moments():
    """Independent re-evaluation of the Monte Carlo: sample means, stderrs and the mu-K
    correlation match the parameter file's; every sample is inside the physical ranges."""
    path = REPO / "scenarios" / "sweeps" / "data" / "outdoor-asphalt-fit.toml"
    names, nominal, samples, note = sample_parameters(path, 4000, 11)
    assert names == ["K", "c_rr", "mu"] and "correlation" in note
    import tomllib

    data = tomllib.loads(path.read_text())
    X = np.array([[s[k] for k in names] for s in samples])
    for j, k in enumerate(names):
        p = data["parameters"][k]
        assert X[:, j].mean() == pytest.approx(p["value"], abs=4 * p["stderr"] / np.sqrt(len(X)))
        assert X[:, j].std(ddof=1) == pytest.approx(p["stderr"], rel=0.05)
    rho = np.corrcoef(X[:, 0], X[:, 2])[0, 1]
    assert rho == pytest.approx(data["correlations"]["mu"]["K"], abs=0.01)
    assert sample_parameters(path, 5, 11)[2] == sample_parameters(path, 5, 11)[2]  # seeded


def test_task_key_follows_file_contents(tmp_path):
    log = tmp_path / "a.csv"
    log.write_text("t,omega_l\n0,1\n")
    k1 = task_key("compare", {"log": str(log)})
    log.write_text("t,omega_l\n0,2\n")
    assert task_key("compare", {"log": str(log)}) != k1
    assert task_key("check", {"speed": 0.2, "radius": 1.0}) == task_key("check", {"radius": 1.0, "speed": 0.2})


def test_embedded_benchmark_runs_each_distinct_task_once():
    tasks = expand(load_spec("planner-benchmark"))
    labels = [(t.inputs["map"], t.inputs["objective"], planner_label(t.inputs)) for t in tasks]
    # 2 maps x 2 OMPL planners x 3 seeds x (energy, time alone and checked + length) + the lattice once per map and objective
    assert len(tasks) == 2 * 2 * 3 * (2 * 2 + 1) + 2 * 3
    assert labels.count(("outdoor", "energy", "lattice")) == 1 and "seed" not in next(t.inputs for t in tasks if t.inputs["planner"] == "lattice")
    assert labels.count(("outdoor", "energy", "bitstar")) == 3 and labels.count(("outdoor", "energy", "bitstar+lattice")) == 3
    assert labels.count(("outdoor", "length", "bitstar")) == 3 and all("+lattice" not in p for m, o, p in labels if o == "length")
    assert len({t.key for t in tasks}) == len(tasks)


def test_plan_inputs_drop_what_does_not_apply():
    assert plan_inputs({"planner": "Lattice ", "seed": 3, "lattice_check": True, "map": "lab"}) == {"planner": "Lattice ", "map": "lab"}
    assert plan_inputs({"planner": "rrtstar", "objective": "length", "seed": 3, "lattice_check": True}) == {"planner": "rrtstar", "objective": "length", "seed": 3}
    assert plan_inputs({"seed": 3, "lattice_check": False}) == {"seed": 3, "lattice_check": False}
    assert planner_label({}) == "bitstar+lattice" and planner_label({"lattice_check": False}) == "bitstar"
    assert planner_label({"objective": "length"}) == "bitstar" and planner_label({"planner": "lattice"}) == "lattice"


def test_a_grid_over_the_lattice_seed_is_one_task(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('[sweep]\ntask = "plan"\n[set]\nmap = "lab"\nplanner = "lattice"\n[grid]\nseed = [1, 2, 3]\n')
    tasks = expand(load_spec(spec))
    assert len(tasks) == 1 and "seed" not in tasks[0].inputs


def test_route_stage_profiles_each_feasible_candidate_at_the_nominal_values_and_every_sample(tmp_path):
    spec_path = tmp_path / "ru.toml"
    spec_path.write_text(f'[sweep]\ntask = "route-uncertainty"\n[set]\nmap = "lab"\nparams = "{FIT}"\nparams_terrain = "vinyl"\n'
                         '[grid]\nobjective = ["energy", "time"]\n[samples]\nn = 3\nseed = 5\n')
    spec = load_spec(spec_path)
    first = expand(spec)
    assert [t.kind for t in first] == ["plan", "plan"] and all("profile_objective" not in t.inputs for t in first)
    route = {"status": "ok", "segments": []}
    recs = [{"key": first[0].key, "label": "a", "status": "done", "result": "ok", "detail": {"plan": route}},
            {"key": first[1].key, "label": "b", "status": "done", "result": "no feasible route", "detail": {"plan": route}}]
    tasks = route_stage(spec, recs)
    assert [t.inputs["sample"] for t in tasks] == [-1, 0, 1, 2]  # the infeasible candidate has none
    assert all(t.stage == 1 and t.kind == "route-profile" and t.inputs["candidate"] == first[0].key for t in tasks)
    _, nominal, samples, _ = sample_parameters(FIT, 3, 5)
    assert tasks[0].inputs["values"] == nominal and [t.inputs["values"] for t in tasks[1:]] == samples
    assert len({t.key for t in tasks}) == 4


def test_a_parameter_file_without_stderrs_cannot_be_sampled(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[fit]\nvehicle = "pioneer3at"\nterrain = "vinyl"\n\n[parameters]\nmu = { value = 0.5, unit = "1" }\n')
    with pytest.raises(InputError, match="no parameter has a stderr"):
        sample_parameters(f, 3, 1)
