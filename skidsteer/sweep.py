"""Sweeps: a table of tasks made from a spec, run on Dask distributed, every finished task
written whole under the output folder.

A spec (TOML, ``scenarios/sweeps/*.toml`` or a user's file) names one task kind and the
values of its inputs::

    [sweep]
    name = "planner-benchmark"
    task = "plan"            # plan | profile | check | fit | compare | route-uncertainty
    arena = true             # plan: also OMPL Benchmark logs and a Planner Arena database

    [set]                    # one value for every task
    iterations = 400

    [grid]                   # every combination of these lists
    map = ["lab", "outdoor"]
    seed = [1, 2, 3]

    [samples]                # route-uncertainty: Monte Carlo over the fit's uncertainty
    n = 100
    seed = 1

Each task is one library call (``planner.plan.solve``, ``planner.profile.solve_profile``,
``model.feasibility.check_arc``, ``model.logfit.fit_logs``, ``model.compare.compare_log``) made
by :func:`run_task` from plain inputs, so a worker on any machine with skidsteer installed
can run it. Its key is a hash of its inputs and of the bytes of every file it reads (a
changed log or map makes a new task); its record is written atomically to
``OUT/tasks/KEY.json`` by the client as soon as it finishes, so ``resume`` skips what is
done and an interrupted sweep loses at most the tasks that were running.

Relative paths in a spec are relative to the spec's folder; for an embedded spec a path
that is not beside it is taken relative to the current directory (where ``fleet-logs/``
of the ``fleet-fit`` spec is looked for).

``route-uncertainty`` has two stages: the candidate routes (one plan per ``[grid]``
combination, with the fit's nominal values), then for each candidate the nominal profile
and one profile per Monte Carlo sample of the fit's parameters
(:func:`sample_parameters`).
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import socket
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.errors import InputError
from skidsteer.planner.maps import map_with_values  # re-exported: a fit's values applied to a map

from skidsteer.model.logs import read_log_meta as _log_meta
from skidsteer.model.reporting import jsonable as _jsonable

#: bump when a task's meaning changes (old records are then not reused by --resume)
FORMAT = 1

TASKS = ("plan", "profile", "check", "fit", "compare", "route-uncertainty")
SECTIONS = {"sweep", "set", "grid", "samples"}
SWEEP_KEYS = {"name", "description", "task", "arena"}
SAMPLE_KEYS = {"n", "seed"}

# input keys: type of one value ("str", "int", "float", "file", "files", "strs", "bool")
_TYPES: dict[str, str] = {
    "map": "str", "vehicle": "str", "terrain": "str", "params": "file", "params_terrain": "str",
    "objective": "str", "planner": "str", "seed": "int", "time_s": "float", "iterations": "int",
    "weight_w": "float", "speed_mps": "float", "trace_dt": "float",
    "speed": "float", "radius": "float", "pitch": "float", "friction": "str",
    "path": "file", "time_cost_w": "float", "deadline_s": "float", "nodes": "int",
    "logs": "files", "log": "file", "free": "strs", "effects": "strs", "max_nfev": "int", "holdout": "int",
    "profile_objective": "str", "lattice_check": "bool",
}
_PLAN = {"map", "vehicle", "params", "params_terrain", "objective", "planner", "seed", "time_s", "iterations", "weight_w", "speed_mps", "trace_dt", "lattice_check"}
KEYS: dict[str, set[str]] = {
    "plan": _PLAN,
    "check": {"vehicle", "terrain", "params", "speed", "radius", "pitch", "friction"},
    "profile": {"path", "vehicle", "terrain", "params", "objective", "time_cost_w", "deadline_s", "nodes"},
    "fit": {"logs", "vehicle", "terrain", "free", "effects", "max_nfev", "holdout"},
    "compare": {"log", "vehicle", "terrain", "params", "effects"},
    "route-uncertainty": (_PLAN - {"trace_dt"}) | {"profile_objective", "time_cost_w", "nodes"},
}
REQUIRED: dict[str, set[str]] = {"check": {"speed", "radius"}, "profile": {"path"}, "fit": {"logs"}, "compare": {"log"}, "route-uncertainty": {"params"}}


# ---------------------------------------------------------------------------------------
# spec


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, validated spec.

    ``fixed`` holds the ``[set]`` values, ``grid`` the ``[grid]`` lists (in file order),
    ``samples`` the ``[samples]`` table (route-uncertainty), paths already resolved.

    Attributes
    ----------
    name, task : str
        The spec's name and task kind (one of ``TASKS``).
    source : str
        The file it was read from.
    description : str
        Its description.
    fixed, grid, samples : dict
        See above.
    arena : bool
        Also write OMPL Benchmark logs and a Planner Arena database (plan sweeps).
    """

    name: str
    task: str
    source: str
    description: str = ""
    fixed: Mapping[str, Any] = field(default_factory=dict)
    grid: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)
    samples: Mapping[str, int] = field(default_factory=dict)
    arena: bool = False


def available_specs() -> list[str]:
    """Names of the embedded specs (``scenarios/sweeps/*.toml``).

    Returns
    -------
    list of str
    """
    return P.available("sweeps")


def _specs_dir() -> Path:
    from importlib import resources

    return Path(str(resources.files("skidsteer.scenarios").joinpath("sweeps")))


def load_spec(name_or_path: str | Path) -> SweepSpec:
    """Read and validate a spec: an embedded name or a TOML file.

    Everything that can be checked before a task runs is checked here (sections and keys,
    value types, empty lists, files, maps, vehicles, terrains, planners, objectives); a
    problem is an :class:`InputError` of one line naming the file, the key and the value.

    Parameters
    ----------
    name_or_path : str or Path
        An embedded spec name or a TOML file.

    Returns
    -------
    SweepSpec
    """
    arg = str(name_or_path)
    fs = Path(arg)
    embedded = False
    if not fs.is_file():
        cand = _specs_dir() / f"{arg}.toml"
        if fs.suffix != ".toml" and cand.is_file():
            fs, embedded = cand, True
        else:
            known = ", ".join(available_specs())
            raise InputError(f"{arg}: no such spec file, and not an embedded spec (known: {known})")
    try:
        data = tomllib.loads(fs.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{fs}: not valid TOML: {e}") from None
    except OSError as e:
        raise InputError(f"{fs}: cannot read: {e.strerror}") from None
    src = str(fs)
    bad = sorted(set(data) - SECTIONS)
    if bad:
        from skidsteer.model.validate import nearest

        near = nearest(bad[0], SECTIONS)
        raise InputError(f"{src}: unknown section(s) {', '.join(bad)}{f' (did you mean {near!r}?)' if near else ''}; "
                         f"a spec has {', '.join(sorted(SECTIONS))}")
    head = _table(data, "sweep", src)
    _no_unknown(head, SWEEP_KEYS, f"{src}: [sweep]")
    task = head.get("task")
    if task not in TASKS:
        raise InputError(f"{src}: [sweep] task {task!r}: use one of {', '.join(TASKS)}")
    base = fs.resolve().parent

    def norm(key: str, v: Any, where: str) -> Any:
        return _value(key, v, where, base, embedded)

    allowed = KEYS[task]
    fixed_raw = _table(data, "set", src)
    grid_raw = _table(data, "grid", src)
    _no_unknown(fixed_raw, allowed, f"{src}: [set] (task {task})")
    _no_unknown(grid_raw, allowed, f"{src}: [grid] (task {task})")
    both = sorted(set(fixed_raw) & set(grid_raw))
    if both:
        raise InputError(f"{src}: {', '.join(both)} in both [set] and [grid]")
    fixed = {k: norm(k, v, f"{src}: [set] {k}") for k, v in fixed_raw.items()}
    grid: dict[str, tuple[Any, ...]] = {}
    for k, vs in grid_raw.items():
        if not isinstance(vs, list):
            raise InputError(f"{src}: [grid] {k} must be a list of values, got {vs!r}")
        if not vs:
            raise InputError(f"{src}: [grid] {k} is an empty list: the sweep would have no task")
        grid[k] = tuple(norm(k, v, f"{src}: [grid] {k}") for v in vs)
    n_tasks = math.prod(len(v) for v in grid.values())
    if n_tasks > MAX_TASKS:
        sizes = " x ".join(f"{len(v)} {k}" for k, v in grid.items())
        raise InputError(f"{src}: [grid] {sizes} = {n_tasks:,} tasks, more than the {MAX_TASKS:,} a sweep runs; split it into several specs")
    missing = sorted(REQUIRED.get(task, set()) - set(fixed) - set(grid))
    if missing:
        raise InputError(f"{src}: task {task} needs {', '.join(missing)} in [set] or [grid]")
    samples = _table(data, "samples", src)
    _no_unknown(samples, SAMPLE_KEYS, f"{src}: [samples]")
    if task == "route-uncertainty":
        in_grid = sorted(set(grid) & {"params", "params_terrain", "profile_objective", "time_cost_w", "nodes"})
        if in_grid:
            raise InputError(f"{src}: [grid] {', '.join(in_grid)}: route-uncertainty takes one fit and one profile setting; put them in [set]")
        for k in ("n", "seed"):
            v = samples.get(k, 1 if k == "seed" else None)
            if isinstance(v, bool) or not isinstance(v, int) or v < (1 if k == "n" else 0):
                raise InputError(f"{src}: [samples] {k} must be an integer >= {1 if k == 'n' else 0}, got {v!r}")
        samples = {"n": int(samples["n"]), "seed": int(samples.get("seed", 1))}
    elif samples:
        raise InputError(f"{src}: [samples] is for task route-uncertainty, not {task}")
    arena = head.get("arena", False)
    if not isinstance(arena, bool) or (arena and task != "plan"):
        raise InputError(f"{src}: [sweep] arena must be true or false, and only for task plan")
    spec = SweepSpec(str(head.get("name", fs.stem)), task, src, str(head.get("description", "")), fixed, grid, samples, arena)
    _check_names(spec)
    return spec


#: what a sweep writes in its output folder (``fileio.Output.names``)
OUTPUT_NAMES = ("tasks/*.json", "results.parquet", "results.csv", "drift.parquet", "drift.csv", "route_energy.png", "planner_cost.png", "drift.png", "arena/*")


def spec_input_files(spec: SweepSpec) -> list[str]:
    """Every file the sweep's tasks read: the spec, its logs, paths and parameter files,
    and the files of each map (``worldmap.map_input_files``) and vehicle/terrain file.

    Parameters
    ----------
    spec : SweepSpec

    Returns
    -------
    list of str
    """
    from skidsteer.planner.worldmap import map_input_files

    out = [spec.source]
    for k in sorted(set(spec.fixed) | set(spec.grid)):
        vals = list(spec.grid[k]) if k in spec.grid else [spec.fixed[k]]
        for v in vals:
            items = list(v) if isinstance(v, tuple) else [v]
            if _TYPES.get(k) in ("file", "files"):
                out += [str(x) for x in items]
            elif k == "map":
                out += [str(x) for x in map_input_files(str(v))]
            elif k in ("vehicle", "terrain") and isinstance(v, str) and Path(v).exists():
                out.append(v)
    return out


def _table(data: Mapping[str, Any], name: str, src: str) -> dict[str, Any]:
    t = data.get(name, {})
    if not isinstance(t, Mapping):
        raise InputError(f"{src}: [{name}] must be a table")
    return dict(t)


def _no_unknown(d: Mapping[str, Any], allowed: Iterable[str], where: str) -> None:
    from skidsteer.model.validate import nearest

    allowed = sorted(allowed)
    bad = sorted(set(d) - set(allowed))
    if bad:
        near = nearest(bad[0], allowed)
        hint = f" (did you mean {near!r} for {bad[0]!r}?)" if near else ""
        raise InputError(f"{where}: unknown key(s) {', '.join(bad)}{hint}; known: {', '.join(allowed)}")


def _file(v: Any, where: str, base: Path, embedded: bool, folder_ok: bool = False) -> str:
    if not isinstance(v, str) or not v:
        raise InputError(f"{where}: expected a file name, got {v!r}")
    p = Path(v).expanduser()
    if not p.is_absolute():
        beside = base / p
        p = beside if beside.exists() or not embedded else Path.cwd() / p
    if not p.exists():
        raise InputError(f"{where}: {v}: no such file" + (" or folder" if folder_ok else ""))
    if p.is_dir() and not folder_ok:
        raise InputError(f"{where}: {v}: is a folder, not a file")
    return str(p.resolve())


def _value(key: str, v: Any, where: str, base: Path, embedded: bool) -> Any:
    kind = _TYPES[key]
    if kind == "str":
        if not isinstance(v, str) or not v:
            raise InputError(f"{where}: expected a name, got {v!r}")
        return v
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise InputError(f"{where}: {v!r} is not an integer")
        return int(v)
    if kind == "float":
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
            raise InputError(f"{where}: {v!r} is not a number")
        if math.isinf(v) and key != "radius":
            raise InputError(f"{where}: {v!r} must be finite")
        return float(v)
    if kind == "bool":
        if not isinstance(v, bool):
            raise InputError(f"{where}: {v!r} is not true or false")
        return v
    if kind == "strs":
        vs = [v] if isinstance(v, str) else v
        if not isinstance(vs, list) or not all(isinstance(x, str) and x for x in vs):
            raise InputError(f"{where}: expected a list of names, got {v!r}")
        return tuple(vs)
    if kind == "file":
        return _file(v, where, base, embedded)
    # files: a folder (grouped by robot and day) or a list of files
    if isinstance(v, str):
        return _file(v, where, base, embedded, folder_ok=True)
    if not isinstance(v, list) or not v:
        raise InputError(f"{where}: expected a folder or a non-empty list of files, got {v!r}")
    return tuple(_file(x, where, base, embedded) for x in v)


def _check_names(spec: SweepSpec) -> None:
    """Resolve every map, vehicle, terrain, planner and objective named (cheap; before
    anything runs)."""
    from skidsteer.planner.local import OBJECTIVES

    def values(k: str) -> list[Any]:
        return list(spec.grid[k]) if k in spec.grid else ([spec.fixed[k]] if k in spec.fixed else [])

    where = spec.source
    for m in values("map"):
        from skidsteer.planner.maps import load_map

        load_map(m)
    for v in values("vehicle"):
        P.vehicle(v)
    for t in values("terrain"):
        for v in values("vehicle") or ["pioneer3at"]:
            P.terrain(t, vehicle=P.vehicle(v))
    for pf in values("params"):
        PF.load_params_file(pf)
    if values("planner"):
        from skidsteer.planner.ompl_adapter import planner_key

        for p in values("planner"):
            if str(p).strip().lower() == "lattice":  # the deterministic reference (plan --planner lattice)
                continue
            try:
                planner_key(p)
            except KeyError as e:
                raise InputError(f"{where}: planner {p!r}: {e.args[0]}, lattice") from None
    prof_objs = ("time", "energy", "weighted")
    objs = OBJECTIVES if spec.task in ("plan", "route-uncertainty") else prof_objs
    for o in values("objective"):
        if o not in objs:
            raise InputError(f"{where}: objective {o!r}: use one of {', '.join(objs)}")
    for o in values("profile_objective"):
        if o not in prof_objs:
            raise InputError(f"{where}: profile_objective {o!r}: use one of {', '.join(prof_objs)}")
    for f in values("friction"):
        if f not in ("exponential", "coulomb"):
            raise InputError(f"{where}: friction {f!r}: use exponential or coulomb")
    if spec.task == "fit":
        for lg in values("logs"):
            groups = log_groups(lg)
            if not groups:
                raise InputError(f"{where}: logs {lg}: no *.csv logs found")


# ---------------------------------------------------------------------------------------
# tasks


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
            if _TYPES.get(k) in ("file", "files"):
                path = x
            elif k in ("map", "vehicle", "terrain"):
                path = _named_file({"map": "maps", "vehicle": "vehicles", "terrain": "terrains"}[k], x)
            if path and Path(path).is_file():
                files[f"{k}:{x}"] = _digest(path)
    blob = json.dumps({"format": FORMAT, "kind": kind, "inputs": _jsonable(inputs), "files": files}, sort_keys=True, allow_nan=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def _task(kind: str, inputs: Mapping[str, Any], stage: int = 0, label: str = "") -> Task:
    inputs = {k: (list(v) if isinstance(v, tuple) else v) for k, v in inputs.items()}
    return Task(kind, inputs, task_key(kind, inputs), stage, label)


def _combinations(spec: SweepSpec) -> list[dict[str, Any]]:
    keys = list(spec.grid)
    return [{**spec.fixed, **dict(zip(keys, combo))} for combo in itertools.product(*(spec.grid[k] for k in keys))]


def log_groups(logs: str | Sequence[str]) -> dict[tuple[str, str], list[str]]:
    """Logs grouped by (robot, day): a folder is searched for ``*.csv``; each log's
    ``# robot:`` and ``# day:`` (or ``# date:``) metadata name its group, else its folders
    (``LOGS/ROBOT/DAY/run.csv``). A list of files is one group per its metadata/folders.

    Parameters
    ----------
    logs : str or sequence of str
        A folder or a list of log files.

    Returns
    -------
    dict of (str, str) to list of str
        The log files of each (robot, day).
    """
    files = sorted(str(p) for p in Path(logs).rglob("*.csv")) if isinstance(logs, str) else list(logs)
    out: dict[tuple[str, str], list[str]] = {}
    for f in files:
        meta = _log_meta(f)
        p = Path(f)
        robot = meta.get("robot") or p.parent.parent.name or "robot"
        day = meta.get("day") or meta.get("date") or p.parent.name or "day"
        out.setdefault((robot, day), []).append(f)
    return dict(sorted(out.items()))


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
    return " ".join(f"{k}={Path(c[k]).name if _TYPES[k] in ('file', 'files') and isinstance(c[k], str) else c[k]}" for k in spec.grid if k in c) or spec.name


def _candidate_inputs(c: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in c.items() if k in _PLAN}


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
    from skidsteer.model.params_file import read_correlations

    for (a, b), rho in read_correlations(path, params).items():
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


# ---------------------------------------------------------------------------------------
# running one task (on a worker or in this process)


def _plan_model(inp: Mapping[str, Any]) -> tuple[Any, P.Vehicle]:
    from skidsteer.model.robot import params_vehicle
    from skidsteer.planner.maps import load_map

    tmap = load_map(inp.get("map") or "outdoor", vehicle=inp.get("vehicle"))
    # a parameter file names its vehicle: the map's terrains take that vehicle's values
    vname, _ = params_vehicle(inp.get("vehicle"), inp.get("params"), tmap.vehicle_name)
    if inp.get("vehicle") is None and vname != tmap.vehicle_name:
        tmap = load_map(inp.get("map") or "outdoor", vehicle=vname)
    veh = P.vehicle(vname)
    vals = inp.get("values")
    if vals is None and inp.get("params"):
        vals = {k: p.value for k, p in PF.load_params_file(inp["params"]).items()}
    if vals:
        terr = inp.get("params_terrain") or (PF.params_file_terrain(inp["params"]) if inp.get("params") else None)
        tmap, veh = map_with_values(tmap, veh, vals, terr)
    return tmap, veh


def _plan_robot(inp: Mapping[str, Any], tmap: Any, veh: P.Vehicle) -> Any:
    """The calibrated robot of a task's parameter file on its map (``assessment.robot_for_map``:
    the file's effects that draw power, with its values and any sampled effect ``values``),
    as ``skidsteer plan --params`` plans with it; None without a file."""
    from dataclasses import replace

    if not inp.get("params"):
        return None
    from skidsteer.planner.assessment import robot_for_map

    terr = inp.get("params_terrain") or PF.params_file_terrain(inp["params"])
    robot = robot_for_map(inp["params"], tmap, veh, terr)
    sampled = {k: float(v) for k, v in (inp.get("values") or {}).items() if k in robot.values}
    return replace(robot, values={**robot.values, **sampled}) if sampled else robot


def _run_plan(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.planner.plan import solve

    tmap, veh = _plan_model(inp)
    mem0 = _rss_mb()
    r = solve(tmap, veh, inp.get("objective", "energy"), planner=inp.get("planner", "bitstar"), weight_w=inp.get("weight_w", 20.0),
              speed_mps=inp.get("speed_mps"), time_s=inp.get("time_s", 2.0), iterations=inp.get("iterations"), seed=inp.get("seed", 1),
              trace_dt=inp.get("trace_dt"), lattice_check=inp.get("lattice_check", True), robot=_plan_robot(inp, tmap, veh))
    st = r.stats
    ex = r.exact
    trace = st.get("cost_trace") or []
    figures = {
        "energy_j": ex.energy_j if ex else None, "time_s": ex.time_s if ex else None, "length_m": ex.length_m if ex else None,
        "feasible": bool(ex.feasible) if ex else None, "planner_cost": r.planner_cost if r.ok else None,
        "iterations": st.get("iterations"), "stopped_by": st.get("stopped_by"),
        "final_trace_cost": trace[-1][2] if trace else None,
        # OMPL's own answer (before the refinement and the lattice check): found or not, its cost
        "ompl_solved": st.get("ompl_solved"), "ompl_cost": st.get("ompl_cost"), "route_from": st.get("route_from"),
        "seed": st.get("seed"),
    }
    # the memory this run took: the process's resident set after the run less before, as
    # OMPL's Benchmark measures it [MB]
    timing = {"planning_s": st.get("planning_s"), "solve_s": st.get("solve_s"), "memory_mb": max(_rss_mb() - mem0, 0.0)}
    d = r.to_dict(tmap)
    detail = {"plan": {k: d[k] for k in ("status", "scenario", "objective", "planner", "segments", "poses", "energy_j", "time_s", "length_m") if k in d},
              "cost_trace": trace, "message": r.message}
    return r.status, figures, detail, timing


def _rss_mb() -> float:
    """This process's resident set size [MB] (``/proc/self/statm``; elsewhere the peak from
    ``resource``)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _run_route_profile(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.planner import profile_drive as prt
    from skidsteer.planner.route import Route

    tmap, veh = _plan_model(inp)
    # the candidate's route as planned: its runs from rest to rest, its turns in place, on the map's grade
    route = Route.from_dict(inp["route"], source=f"candidate {inp.get('candidate_label', '')}")
    obj = inp.get("profile_objective", "weighted")
    from skidsteer.planner.route import robot_profile_settings

    robot = _plan_robot(inp, tmap, veh)
    # the optimiser takes the smooth effects (as `skidsteer profile --params`), the turns every one
    settings = {"nodes": inp.get("nodes"), "weight_w": inp.get("time_cost_w", 10.0), **robot_profile_settings(robot)}
    rp = prt.profile_route(route, veh, tmap=tmap, objective=obj, settings=settings, robot=robot)
    figures = {"energy_j": rp.energy_j if rp.success else None, "time_s": rp.time_s if rp.success else None,
               "sample": inp["sample"], "candidate": inp["candidate"], "iterations": int(sum(r.iterations for r in rp.runs))}
    return str(rp.status), figures, {"message": rp.message, "values": dict(inp["values"])}, {"solve_s": float(sum(r.solve_time_s for r in rp.runs))}


def _model(inp: Mapping[str, Any]) -> tuple[P.Vehicle, P.Terrain]:
    v = P.vehicle(inp.get("vehicle") or "pioneer3at")
    return PF.apply_params_file(v, P.terrain(inp.get("terrain") or "vinyl", vehicle=v), inp.get("params"))


def _run_check(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.model.feasibility import check_arc

    v, t = _model(inp)
    res = check_arc(v, t, inp["speed"], inp["radius"], pitch=inp.get("pitch", 0.0), law=inp.get("friction", "exponential"))
    st = res.state
    figures = {"feasible": bool(res.feasible), "P_l_w": st["P_l"], "P_r_w": st["P_r"], "i_l_a": st["i_l"], "i_r_a": st["i_r"],
               "max_feasible_speed_mps": res.max_feasible_speed_mps, "min_feasible_radius_m": res.min_feasible_radius_m}
    return res.status, figures, {"check": res.to_dict()}, {}


def _run_profile(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.planner import paths as pp
    from skidsteer.planner import profile as pr, profile_problem as pq

    v, t = _model(inp)
    path = pp.load_path(inp["path"], terrain=t.name)
    res = pr.solve_profile(pq.ProfileProblem(path=path, vehicle=v, terrains={t.name: t}, objective=inp.get("objective", "time"),
                                             nodes=inp.get("nodes"), deadline_s=inp.get("deadline_s"), weight_w=inp.get("time_cost_w", 10.0)))
    figures = {"energy_j": res.total_energy_J if res.success else None, "time_s": res.total_time_s if res.success else None, "iterations": res.iterations}
    return res.status_text, figures, {"message": res.message}, {"solve_s": res.solve_time_s}


def _log_model(inp: Mapping[str, Any], first_log: str) -> tuple[P.Vehicle, P.Terrain]:
    meta = _log_meta(first_log)
    v = P.vehicle(inp.get("vehicle") or meta.get("vehicle") or "pioneer3at")
    t = P.terrain(inp.get("terrain") or meta.get("terrain") or "vinyl", vehicle=v)
    return PF.apply_params_file(v, t, inp.get("params"))


def _run_fit(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.model.logfit import effects_from_names, fit_logs, split_holdout
    from skidsteer.model.params import DEFAULT_FREE
    from skidsteer.model.logs import read_log

    files = list(inp["logs"])
    v, t = _log_model(inp, files[0])
    logs = [read_log(f, vehicle=v) for f in files]
    train, held = split_holdout(logs, inp.get("holdout", 0))
    res = fit_logs(train, v, t, list(inp.get("free") or DEFAULT_FREE), effects_from_names(list(inp.get("effects") or [])), held_out=held,
                   max_nfev=inp.get("max_nfev", 200))
    figures: dict[str, Any] = {"robot": inp.get("robot"), "day": inp.get("day"), "logs": len(files)}
    for k in res.free:
        p = res.fit.params[k]
        figures[k] = p.value
        figures[f"{k}_stderr"] = p.stderr
    s = res.summary()
    figures["train_current_fit_pct"] = s["train_current_fit_pct"]
    figures["held_out_current_fit_pct"] = s["held_out_current_fit_pct"]
    detail = {"warnings": list(res.fit.warnings), "correlations": [{"a": a, "b": b, "rho": r} for (a, b), r in res.fit.correlations.items()]}
    return res.status, figures, detail, {}


def _run_compare(inp: Mapping[str, Any]) -> tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]:
    from skidsteer.model.compare import compare_log
    from skidsteer.model.logfit import effects_from_names
    from skidsteer.model.params_file import read_params_effects
    from skidsteer.model.logs import read_log

    v, t = _log_model(inp, inp["log"])
    names, vals = read_params_effects(inp.get("params"))
    effects = effects_from_names(list(names) + [n for n in inp.get("effects") or [] if n not in names])
    c = compare_log(read_log(inp["log"], vehicle=v), v, t, effects, vals, rollout=False)
    figures = {f"{k}_fit_pct": ch.fit_pct for k, ch in c.channels.items()}
    figures["charge_error_pct"] = c.charge_error_pct
    return "ok", figures, {}, {}


RUNNERS: dict[str, Callable[[Mapping[str, Any]], tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]]] = {
    "plan": _run_plan, "route-profile": _run_route_profile, "check": _run_check, "profile": _run_profile, "fit": _run_fit, "compare": _run_compare,
}


def run_task(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run one task (a :meth:`Task.to_dict`) and return its record.

    A task that raises is recorded, not raised: ``status = "failed"`` with the message in
    ``error``; otherwise ``status = "done"`` and ``result`` is the library's own status
    (``ok``, ``no feasible route``, ``optimal``, ``infeasible``, ``converged``, ...).
    ``figures`` are the numbers of the row; ``timing`` (seconds) is kept apart because it
    differs from run to run.

    Parameters
    ----------
    task : dict
        ``Task.to_dict()``.

    Returns
    -------
    dict
        The record (``key``, ``status``, ``result``, ``figures``, ``detail``, ``timing``, ...).
    """
    t0, c0 = time.perf_counter(), time.thread_time()
    rec: dict[str, Any] = {**dict(task), "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        result, figures, detail, timing = RUNNERS[task["kind"]](task["inputs"])
        rec.update(status="done", result=result, figures=figures, detail=detail, timing=timing, error=None)
    except Exception as e:  # recorded with its message; the sweep goes on
        msg = str(e) if isinstance(e, InputError) else f"{type(e).__name__}: {e}"
        rec.update(status="failed", result=None, figures={}, detail={}, timing={}, error=msg.splitlines()[0] if msg else type(e).__name__)
    rec["timing"]["seconds"] = time.perf_counter() - t0
    rec["timing"]["cpu_s"] = time.thread_time() - c0  # this thread's CPU time: apart from the machine's load
    return _jsonable(rec)


# ---------------------------------------------------------------------------------------
# the store (OUT/tasks/KEY.json)


def _record_path(out: Path, key: str) -> Path:
    return out / "tasks" / f"{key}.json"


def write_record(out: Path, rec: Mapping[str, Any]) -> None:
    """The record of a finished task, written whole to ``out/tasks/KEY.json``.

    Parameters
    ----------
    out : Path
        The sweep's folder.
    rec : dict
        The record (``run_task``).
    """
    from skidsteer.model.fileio import write_text_atomic

    write_text_atomic(_record_path(out, rec["key"]), json.dumps(rec, indent=1, allow_nan=False))


def read_record(out: Path, key: str) -> dict[str, Any] | None:
    """The record of a finished task, or None (absent or unreadable: run it again).

    Parameters
    ----------
    out : Path
        The sweep's folder.
    key : str
        The task's key.

    Returns
    -------
    dict or None
    """
    try:
        rec = json.loads(_record_path(out, key).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) and rec.get("key") == key else None


# ---------------------------------------------------------------------------------------
# running a sweep


@dataclass
class SweepProgress:
    """Counts for a progress line: ``done`` includes ``failed`` and ``skipped``.

    Attributes
    ----------
    stage : int
        The stage running.
    total, done, failed, skipped, running : int
        Task counts of the stage.
    """

    stage: int
    total: int
    done: int = 0
    failed: int = 0
    skipped: int = 0
    running: int = 0


@dataclass(frozen=True)
class SweepResult:
    """A finished (or interrupted) sweep: ``records`` in task order (stage 0 first).

    Attributes
    ----------
    spec : SweepSpec
        The spec.
    records : tuple of dict
        One per task.
    ran, skipped : int
        Tasks run now and kept from before.
    dashboard : str or None
        The Dask dashboard's address.
    """

    spec: SweepSpec
    records: tuple[dict[str, Any], ...]
    ran: int
    skipped: int
    dashboard: str | None = None

    @property
    def failed(self) -> int:
        """The number of failed tasks."""
        return sum(r["status"] == "failed" for r in self.records)


#: most tasks one spec may expand to (a grid's product): beyond it a sweep is refused
MAX_TASKS = 100_000


def check_scheduler_address(address: str) -> str:
    """A Dask scheduler address, checked before anything runs (``tcp://HOST:PORT``; also
    ``tls://``, ``ws://``, ``wss://``, ``ucx://``, ``inproc://``; no scheme means tcp).

    Parameters
    ----------
    address : str

    Returns
    -------
    str
        The address as given.

    Raises
    ------
    InputError
        Not an address (no port, a port outside 1..65535, an unknown scheme, spaces).
    """
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port

    where = f"--scheduler {address!r}"
    hint = "give the scheduler's address, e.g. tcp://host:8786"
    text = str(address).strip()
    if not text or any(c.isspace() for c in text):
        raise InputError(f"{where}: not a scheduler address; {hint}")
    try:
        scheme, loc = parse_address(text)
        if scheme not in ("tcp", "tls", "ws", "wss", "ucx", "inproc"):
            raise ValueError(f"unknown protocol {scheme!r}")
        if scheme != "inproc":
            host, port = parse_host_port(loc)
            if not host or not 0 < int(port) < 65536:
                raise ValueError(f"port {port} is outside 1..65535" if host else "no host")
    except (ValueError, TypeError) as e:
        raise InputError(f"{where}: not a scheduler address ({e}); {hint}") from None
    return address


def max_local_workers() -> int:
    """The most worker processes of a local cluster: one per core this process may run on
    (at least 2). Each worker is a Python process with the model loaded; more than the
    cores only wait for each other and take memory (50 on 2 cores finished nothing).

    Returns
    -------
    int
    """
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return max(2, cores)


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: of an existing scheduler (``tcp://host:8786``), or of a
    new ``LocalCluster`` of ``workers`` single-threaded worker processes (default: one
    per core), closed on exit. A worker process that dies has its task run again on
    another worker (the scheduler's ``allowed-failures``, 3 by default).

    Parameters
    ----------
    scheduler : str, optional
        Address of an existing scheduler.
    workers : int, optional
        Worker processes of a new local cluster.

    Yields
    ------
    distributed.Client
    """
    import logging

    from distributed import Client, LocalCluster

    if scheduler:
        check_scheduler_address(scheduler)
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as e:
            raise InputError(f"--scheduler {scheduler}: cannot connect: {e}") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    # a free port for the dashboard: other clusters may run on this machine
    # the worker processes ignore Ctrl-C (started so, and skidsteer._dask_worker, a worker
    # preload, keeps a restarted one so): a terminal sends it to the whole process group,
    # and this process closes the cluster
    cluster = None
    try:
        with _children_ignore_sigint():
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0",
                                   silence_logs=logging.ERROR, preload=["skidsteer._dask_worker"])
    except BaseException:  # a Ctrl-C held while it started: close it quietly
        if cluster is not None:
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
            cluster.close()
        raise
    with cluster:
        try:
            with Client(cluster) as client:
                yield client
        except BaseException:
            # an interrupted run: closing the cluster cancels what was running, which its
            # nannies log as errors with tracebacks; the user asked for it, say nothing
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
            raise


@contextlib.contextmanager
def _children_ignore_sigint() -> Iterator[None]:
    """Start processes that ignore SIGINT, without losing a Ctrl-C meant for this one.

    An ignored signal stays ignored across ``exec`` (Python then installs no
    KeyboardInterrupt handler; a blocked mask does not survive multiprocessing's spawn),
    so SIGINT is ignored while the cluster starts its processes. It is blocked too, in
    this thread and so in the threads started meanwhile (the native threads started
    while the commands loaded are blocked since, ``cli._hold_sigint``): a blocked signal is
    kept pending, not discarded, and a Ctrl-C during the start is raised as soon as the
    handler is back."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()  # started later it would unblock SIGINT in the starting thread
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)  # the handler first: a pending Ctrl-C then raises at the unblock
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)


def _has_bokeh() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


def dashboard_of(client: Any) -> str | None:
    """The Dask dashboard address, when the scheduler serves one (it needs bokeh).

    Parameters
    ----------
    client : distributed.Client
        The client.

    Returns
    -------
    str or None
    """
    if not _has_bokeh():
        return None
    try:
        services = client.scheduler_info().get("services", {})
    except Exception:  # a scheduler that does not answer: no address to show
        return None
    return client.dashboard_link if "dashboard" in services else None


def _execute(tasks: Sequence[Task], client: Any, out: Path, state: SweepProgress, progress: Callable[[SweepProgress], None] | None) -> dict[str, dict[str, Any]]:
    """Run ``tasks`` on the cluster (``client``) or, for ``client=None``, in this process;
    write each record as it arrives."""
    got: dict[str, dict[str, Any]] = {}

    def finish(rec: dict[str, Any]) -> None:
        write_record(out, rec)
        got[rec["key"]] = rec
        state.done += 1
        state.running = 0 if state.done >= state.total else state.running
        state.failed += rec["status"] == "failed"
        if progress:
            progress(state)

    if client is None:
        for t in tasks:
            state.running = 1
            finish(run_task(t.to_dict()))
        return got
    from distributed import as_completed

    run_id = hashlib.sha256(f"{time.time()}-{os.getpid()}".encode()).hexdigest()[:6]
    futures = {client.submit(run_task, t.to_dict(), key=f"{t.kind}-{t.key}-{run_id}", pure=False): t for t in tasks}
    ac = as_completed(list(futures))
    try:
        last = 0.0
        while not ac.is_empty():
            batch = ac.next_batch(block=False)
            if not batch:
                now = time.monotonic()
                if progress and now - last > 0.5:
                    last = now
                    with contextlib.suppress(Exception):  # a busy scheduler: keep the last count
                        # tasks assigned to workers, at most one per worker thread (the rest wait there)
                        state.running = min(sum(len(v) for v in client.processing().values()), sum(client.nthreads().values()))
                    progress(state)
                time.sleep(0.05)
                continue
            for fut in batch:
                t = futures[fut]
                try:
                    rec = fut.result()
                except Exception as e:  # the worker died too often (KilledWorker), or the scheduler lost it
                    rec = _jsonable({**t.to_dict(), "status": "failed", "result": None, "figures": {}, "detail": {}, "timing": {},
                                     "error": f"{type(e).__name__}: {e}".splitlines()[0], "worker": None})
                finish(rec)
    finally:
        pending = [f for f in futures if not f.done()]
        if pending:
            client.cancel(pending)
    return got


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    client: Any = None,
    resume: bool = False,
    progress: Callable[[SweepProgress], None] | None = None,
    expanding: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Run every task of ``spec`` and return the records (also in ``out/tasks/``).

    Parameters
    ----------
    client : distributed.Client, optional
        Where tasks run; ``None`` runs them one after another in this process (the
        reference the cluster's results are tested against).
    resume : bool
        Keep the records already in ``out/tasks`` whose task is done (same key: same
        inputs and file contents) and run only the others.
    progress : callable, optional
        Called with a :class:`SweepProgress` after each task and about twice a second.
    expanding : callable, optional
        ``expanding(done, total)`` while the spec is expanded into tasks (:func:`expand`).
    """
    out = Path(out)
    try:
        (out / "tasks").mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"--out {out}: cannot create directory: {e.strerror}") from None
    stage_tasks = expand(spec, expanding)
    records: list[dict[str, Any]] = []
    ran = skipped = 0
    for stage in (0, 1):
        if stage == 1:
            if spec.task != "route-uncertainty":
                break
            stage_tasks = route_stage(spec, records)
        kept: dict[str, dict[str, Any]] = {}
        if resume:
            for t in stage_tasks:
                r = read_record(out, t.key)
                if r is not None and r.get("status") == "done":
                    kept[t.key] = r
        todo = [t for t in stage_tasks if t.key not in kept]
        st = SweepProgress(stage, len(stage_tasks), done=len(kept), skipped=len(kept))
        if progress:
            progress(st)
        got = _execute(todo, client, out, st, progress)
        ran += len(todo)
        skipped += len(kept)
        records += [kept.get(t.key) or got[t.key] for t in stage_tasks]
    return SweepResult(spec, tuple(records), ran, skipped, dashboard_of(client) if client is not None else None)


__all__ = [
    "SweepSpec", "Task", "SweepProgress", "SweepResult", "TASKS", "OUTPUT_NAMES", "load_spec", "spec_input_files", "MAX_TASKS", "check_scheduler_address", "max_local_workers", "available_specs", "expand", "plan_inputs", "planner_label", "route_stage",
    "sample_parameters", "log_groups", "task_key", "run_task", "run_sweep", "dask_client", "dashboard_of", "map_with_values",
    "read_record", "write_record",
]
