"""A sweep's spec: the TOML file that names one task kind and the values of its inputs,
read and checked before anything runs (``skidsteer/sweeps/sweep.py`` runs it).

::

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

Relative paths in a spec are relative to the spec's folder; for an embedded spec a path
that is not beside it is taken relative to the current directory (where ``fleet-logs/``
of the ``fleet-fit`` spec is looked for).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log_meta
from skidsteer.model.validate import nearest
from skidsteer.planner.search.local import OBJECTIVES
from skidsteer.planner.world.maps import load_map

TASKS = ("plan", "profile", "check", "fit", "compare", "route-uncertainty")
SECTIONS = {"sweep", "set", "grid", "samples"}
SWEEP_KEYS = {"name", "description", "task", "arena"}
SAMPLE_KEYS = {"n", "seed"}

# input keys: type of one value ("str", "int", "float", "file", "files", "strs", "bool")
INPUT_TYPES: dict[str, str] = {
    "map": "str", "vehicle": "str", "terrain": "str", "params": "file", "params_terrain": "str",
    "objective": "str", "planner": "str", "seed": "int", "time_s": "float", "iterations": "int",
    "weight_w": "float", "speed_mps": "float", "trace_dt": "float",
    "speed": "float", "radius": "float", "pitch": "float", "friction": "str",
    "path": "file", "time_cost_w": "float", "deadline_s": "float", "nodes": "int",
    "logs": "files", "log": "file", "free": "strs", "effects": "strs", "max_nfev": "int", "holdout": "int",
    "profile_objective": "str", "lattice_check": "bool",
}
PLAN_KEYS = {"map", "vehicle", "params", "params_terrain", "objective", "planner", "seed", "time_s", "iterations", "weight_w", "speed_mps", "trace_dt", "lattice_check"}
KEYS: dict[str, set[str]] = {
    "plan": PLAN_KEYS,
    "check": {"vehicle", "terrain", "params", "speed", "radius", "pitch", "friction"},
    "profile": {"path", "vehicle", "terrain", "params", "objective", "time_cost_w", "deadline_s", "nodes"},
    "fit": {"logs", "vehicle", "terrain", "free", "effects", "max_nfev", "holdout"},
    "compare": {"log", "vehicle", "terrain", "params", "effects"},
    "route-uncertainty": (PLAN_KEYS - {"trace_dt"}) | {"profile_objective", "time_cost_w", "nodes"},
}
REQUIRED: dict[str, set[str]] = {"check": {"speed", "radius"}, "profile": {"path"}, "fit": {"logs"}, "compare": {"log"}, "route-uncertainty": {"params"}}

#: most tasks one spec may expand to (a grid's product): beyond it a sweep is refused
MAX_TASKS = 100_000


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
    fs, embedded, data = _read_spec_file(str(name_or_path))
    src = str(fs)
    head = _table(data, "sweep", src)
    _no_unknown(head, SWEEP_KEYS, f"{src}: [sweep]")
    task = head.get("task")
    if task not in TASKS:
        raise InputError(f"{src}: [sweep] task {task!r}: use one of {', '.join(TASKS)}")
    fixed, grid = _inputs(data, task, src, fs.resolve().parent, embedded)
    samples = _samples(data, task, grid, src)
    arena = head.get("arena", False)
    if not isinstance(arena, bool) or (arena and task != "plan"):
        raise InputError(f"{src}: [sweep] arena must be true or false, and only for task plan")
    spec = SweepSpec(str(head.get("name", fs.stem)), task, src, str(head.get("description", "")), fixed, grid, samples, arena)
    _check_names(spec)
    return spec


def _read_spec_file(arg: str) -> tuple[Path, bool, dict[str, Any]]:
    """The spec's file (given, or embedded by name), whether it is embedded, and its TOML
    tables, whose sections are checked."""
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
    bad = sorted(set(data) - SECTIONS)
    if bad:
        near = nearest(bad[0], SECTIONS)
        raise InputError(f"{fs}: unknown section(s) {', '.join(bad)}{f' (did you mean {near!r}?)' if near else ''}; "
                         f"a spec has {', '.join(sorted(SECTIONS))}")
    return fs, embedded, data


def _inputs(data: Mapping[str, Any], task: str, src: str, base: Path, embedded: bool) -> tuple[dict[str, Any], dict[str, tuple[Any, ...]]]:
    """The ``[set]`` values and ``[grid]`` lists of a task kind, each value checked (paths
    resolved against ``base``), the grid's size bounded and the required inputs present."""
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
    return fixed, grid


def _samples(data: Mapping[str, Any], task: str, grid: Mapping[str, Any], src: str) -> dict[str, Any]:
    """The ``[samples]`` table: ``n`` and ``seed`` for route-uncertainty (whose fit and
    profile settings are one each, not a grid), refused for the other kinds."""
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
        return {"n": int(samples["n"]), "seed": int(samples.get("seed", 1))}
    if samples:
        raise InputError(f"{src}: [samples] is for task route-uncertainty, not {task}")
    return samples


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
    from skidsteer.planner.world.worldmap import map_input_files

    out = [spec.source]
    for k in sorted(set(spec.fixed) | set(spec.grid)):
        vals = list(spec.grid[k]) if k in spec.grid else [spec.fixed[k]]
        for v in vals:
            items = list(v) if isinstance(v, tuple) else [v]
            if INPUT_TYPES.get(k) in ("file", "files"):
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
    kind = INPUT_TYPES[key]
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
    def values(k: str) -> list[Any]:
        return list(spec.grid[k]) if k in spec.grid else ([spec.fixed[k]] if k in spec.fixed else [])

    where = spec.source
    for m in values("map"):
        load_map(m)
    for v in values("vehicle"):
        P.vehicle(v)
    for t in values("terrain"):
        for v in values("vehicle") or ["pioneer3at"]:
            P.terrain(t, vehicle=P.vehicle(v))
    for pf in values("params"):
        PF.load_params_file(pf)
    if values("planner"):
        from skidsteer.planner.search.ompl_adapter import planner_key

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
        meta = read_log_meta(f)
        p = Path(f)
        robot = meta.get("robot") or p.parent.parent.name or "robot"
        day = meta.get("day") or meta.get("date") or p.parent.name or "day"
        out.setdefault((robot, day), []).append(f)
    return dict(sorted(out.items()))


__all__ = ["SweepSpec", "TASKS", "KEYS", "REQUIRED", "INPUT_TYPES", "PLAN_KEYS", "MAX_TASKS", "available_specs", "load_spec", "spec_input_files",
           "log_groups"]
