"""A sweep's tasks: the library calls a spec expands to, each keyed by a hash of its inputs
and of the bytes of every file it reads (a changed log or map makes a new task).

``route-uncertainty`` has two stages: the candidate routes (one plan per ``[grid]``
combination, with the fit's nominal values), then for each candidate the nominal profile
and one profile per Monte Carlo sample of the fit's parameters
(:func:`sample_parameters`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.errors import InputError
from skidsteer.model.reporting import jsonable
from skidsteer.sweeps.sweep_spec import INPUT_TYPES, PLAN_KEYS, SweepSpec, log_groups

#: bump when a task's meaning changes (old records are then not reused by --resume)
FORMAT = 1


@dataclass(frozen=True)
class Task:
    """One library call. ``inputs`` are plain JSON values; ``key`` hashes them with the
    bytes of the files they name; ``stage`` orders dependent tasks (route-uncertainty).

    Attributes
    ----------
    kind : str
        The task kind (``plan``, ``profile``, ...).
    inputs : dict
        Its inputs.
    key : str
        The hash of the inputs and their files (``task_key``).
    stage : int
        0 for the first stage.
    label : str
        A short name for reports.
    """

    kind: str
    inputs: Mapping[str, Any]
    key: str
    stage: int = 0
    label: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The task as plain JSON values (what ``run_task`` takes)."""
        return {"kind": self.kind, "inputs": dict(self.inputs), "key": self.key, "stage": self.stage, "label": self.label}


_DIGESTS: dict[tuple[str, int, int], str] = {}


def _digest(path: str | Path) -> str:
    # a grid names the same files in every task: each file is read once (while unchanged)
    st = os.stat(path)
    key = (os.path.realpath(path), st.st_size, st.st_mtime_ns)
    hit = _DIGESTS.get(key)
    if hit is not None:
        return hit
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    if len(_DIGESTS) > 10_000:
        _DIGESTS.clear()
    _DIGESTS[key] = h.hexdigest()
    return _DIGESTS[key]


def _named_file(kind: str, name: str) -> str | None:
    try:
        return str(P.resolve(kind, name))
    except InputError:
        return None


def task_key(kind: str, inputs: Mapping[str, Any]) -> str:
    """Hash of the task kind, its inputs and the contents of every file they name
    (embedded maps, vehicles and terrains by the file the name resolves to).

    Parameters
    ----------
    kind : str
        The task kind.
    inputs : dict
        Its inputs (plain JSON values).

    Returns
    -------
    str
        A hex digest.
    """
    files: dict[str, str] = {}
    for k, v in inputs.items():
        vals = v if isinstance(v, (list, tuple)) else [v]
        for x in vals:
            if not isinstance(x, str):
                continue
            path = None
            if INPUT_TYPES.get(k) in ("file", "files"):
                path = x
            elif k in ("map", "vehicle", "terrain"):
                path = _named_file({"map": "maps", "vehicle": "vehicles", "terrain": "terrains"}[k], x)
            if path and Path(path).is_file():
                files[f"{k}:{x}"] = _digest(path)
    blob = json.dumps({"format": FORMAT, "kind": kind, "inputs": jsonable(inputs), "files": files}, sort_keys=True, allow_nan=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def _task(kind: str, inputs: Mapping[str, Any], stage: int = 0, label: str = "") -> Task:
    inputs = {k: (list(v) if isinstance(v, tuple) else v) for k, v in inputs.items()}
    return Task(kind, inputs, task_key(kind, inputs), stage, label)


def _combinations(spec: SweepSpec) -> list[dict[str, Any]]:
    keys = list(spec.grid)
    return [{**spec.fixed, **dict(zip(keys, combo))} for combo in itertools.product(*(spec.grid[k] for k in keys))]


def expand(spec: SweepSpec, progress: Callable[[int, int], None] | None = None) -> list[Task]:
    """The first-stage tasks of a spec, in a fixed order (grid order, then groups).

    Parameters
    ----------
    spec : SweepSpec
        The spec.
    progress : callable, optional
        ``progress(done, total)`` over the grid's combinations (each task's key hashes
        the files it names).

    Returns
    -------
    list of Task
    """
    combos = _combinations(spec)
    tasks: list[Task] = []
    seen: set[str] = set()
    for k, c in enumerate(combos):
        if spec.task == "fit":
            logs = c.pop("logs")
            for (robot, day), files in log_groups(logs).items():
                tasks.append(_task("fit", {**c, "logs": files, "robot": robot, "day": day}, label=f"{robot} {day}"))
        elif spec.task == "route-uncertainty":
            tasks.append(_task("plan", _candidate_inputs(c), 0, f"candidate {_label(c, spec)}"))
        elif spec.task == "plan":
            # inputs that do not apply are dropped, so a grid over them does not repeat a
            # run: the lattice is deterministic (no seed) and is its own check, and the
            # lattice check is not made for the length objective
            c = plan_inputs(c)
            t = _task("plan", c, label=_label(c, spec))
            if t.key not in seen:
                seen.add(t.key)
                tasks.append(t)
        else:
            tasks.append(_task(spec.task, c, label=_label(c, spec)))
        if progress:
            progress(k + 1, len(combos))
    return tasks


def plan_inputs(c: Mapping[str, Any]) -> dict[str, Any]:
    """A plan task's inputs without those that do not apply: ``seed`` and ``lattice_check``
    for the state lattice (deterministic, its own reference), ``lattice_check`` for the
    length objective (OMPL's path length is not checked against the lattice).

    Parameters
    ----------
    c : dict
        The task's inputs.

    Returns
    -------
    dict
    """
    out = dict(c)
    if str(out.get("planner", "bitstar")).strip().lower() == "lattice":
        out.pop("seed", None)
        out.pop("lattice_check", None)
    elif out.get("objective", "energy") == "length":
        out.pop("lattice_check", None)
    return out


def planner_label(inputs: Mapping[str, Any]) -> str:
    """How a plan task's planner is named in the benchmark's summary and logs: the OMPL
    planner alone (``bitstar``), OMPL with the deterministic lattice check after it
    (``bitstar+lattice``: ``plan``'s default for energy, time and weighted), or
    ``lattice``.

    Parameters
    ----------
    inputs : dict
        The task's inputs.

    Returns
    -------
    str
    """
    p = str(inputs.get("planner", "bitstar"))
    if p.strip().lower() == "lattice" or inputs.get("objective", "energy") == "length" or not inputs.get("lattice_check", True):
        return p
    return f"{p}+lattice"


def _label(c: Mapping[str, Any], spec: SweepSpec) -> str:
    return " ".join(f"{k}={Path(c[k]).name if INPUT_TYPES[k] in ('file', 'files') and isinstance(c[k], str) else c[k]}" for k in spec.grid if k in c) or spec.name


def _candidate_inputs(c: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in c.items() if k in PLAN_KEYS}


def route_stage(spec: SweepSpec, candidates: Sequence[Mapping[str, Any]]) -> list[Task]:
    """Second stage of route-uncertainty: for each candidate route (a finished plan
    record), the profile with the fit's nominal values (``sample = -1``) and one per
    Monte Carlo sample. Routes that found no feasible path get no profiles.

    Parameters
    ----------
    spec : SweepSpec
        The route-uncertainty spec.
    candidates : sequence of dict
        The first stage's plan records.

    Returns
    -------
    list of Task
    """
    combos = _combinations(spec)
    params_file = spec.fixed.get("params")
    names, nominal, samples, _ = sample_parameters(params_file, spec.samples["n"], spec.samples["seed"]) if params_file else ([], {}, [], "")
    prof = {k: v for k, v in spec.fixed.items() if k in ("profile_objective", "time_cost_w", "nodes")}
    tasks = []
    for c, rec in zip(combos, candidates):
        if rec.get("status") != "done" or rec.get("result") != "ok":
            continue
        route = rec["detail"]["plan"]
        pf = c.get("params", params_file)
        base = {"map": c.get("map", "outdoor"), "vehicle": c.get("vehicle"), "params_terrain": c.get("params_terrain"), "params": pf,
                "candidate": rec["key"], "candidate_label": rec.get("label", ""), "route": route, **prof}
        for k, vals in [(-1, nominal)] + list(enumerate(samples)):
            tasks.append(_task("route-profile", {**base, "sample": k, "values": vals}, 1, f"{rec.get('label', '')} sample {k}"))
    return tasks


def sample_parameters(path: str | Path, n: int, seed: int) -> tuple[list[str], dict[str, float], list[dict[str, float]], str]:
    """``n`` Monte Carlo samples of the fitted chapter parameters of a ``skidsteer fit``
    parameter file: normal with the file's values as means and its ``stderr`` as standard
    deviations; a ``[correlations]`` table (``mu.K = 0.3``, dotted keys) makes them jointly
    normal. Samples outside a parameter's physical range are redrawn (never clipped).

    Returns
    -------
    names, nominal, samples, note
        The sampled symbols, their nominal values, ``n`` dicts of values, and a sentence
        saying which uncertainty was used.

    Parameters
    ----------
    path : str or Path
        The parameter file.
    n : int
        Number of samples.
    seed : int
        Seed of the generator.

    Returns
    -------
    tuple
        ``(names, nominal, samples, how)``: the sampled parameters, their file values, one
        dict of values per sample, and a sentence saying how they were drawn.
    """
    params = PF.load_params_file(path)
    names = sorted(k for k, p in params.items() if p.stderr is not None and float(p.stderr) > 0 and math.isfinite(float(p.stderr)))
    nominal = {k: float(p.value) for k, p in params.items()}
    if not names:
        raise InputError(f"{path}: no parameter has a stderr to sample from (fit it with `skidsteer fit --out`)")
    mu = np.array([nominal[k] for k in names])
    sd = np.array([float(params[k].stderr) for k in names])
    corr = np.eye(len(names))
    used = 0
    # checked by the reader: names, [-1, 1], symmetric, positive semi-definite
    for (a, b), rho in PF.read_correlations(path, params).items():
        if a in names and b in names and a != b:
            i, j = names.index(a), names.index(b)
            corr[i, j] = corr[j, i] = rho
            used += 1
    cov = corr * np.outer(sd, sd)
    note = (f"jointly normal with the file's stderrs and {used} correlation(s)" if used else
            "independent normal with the file's stderrs (the file has no [correlations]: the fit's parameter correlations are not written to parameter files today)")
    rng = np.random.default_rng(seed)
    lo = np.array([P.PARAMETER_SPEC[k][1] for k in names])
    hi = np.array([P.PARAMETER_SPEC[k][2] for k in names])
    out: list[dict[str, float]] = []
    tries = 0
    while len(out) < n:
        x = rng.multivariate_normal(mu, cov)
        tries += 1
        if np.all(x > lo) and np.all(x <= hi):
            out.append({**nominal, **{k: float(v) for k, v in zip(names, x)}})
        elif tries > 100 * n:
            raise InputError(f"{path}: the stderrs put most samples outside the parameters' physical ranges")
    return names, nominal, out, note


__all__ = ["FORMAT", "Task", "task_key", "expand", "plan_inputs", "planner_label", "route_stage", "sample_parameters"]
