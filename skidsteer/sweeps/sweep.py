"""Sweeps: a table of tasks made from a spec, run on Dask distributed, every finished task
written whole under the output folder.

The spec (``sweep_spec``: TOML, ``scenarios/sweeps/*.toml`` or a user's file) names one
task kind and the values of its inputs; it expands to tasks (``sweep_tasks``), each one
library call (``sweep_runners.run_task``) run on a cluster (``sweep_cluster``) or in this
process. A task's key is a hash of its inputs and of the bytes of every file it reads; its
record is written atomically to ``OUT/tasks/KEY.json`` by the client as soon as it
finishes, so ``resume`` skips what is done and an interrupted sweep loses at most the tasks
that were running. ``sweep_report`` writes the table (Parquet, CSV) and the plots.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from skidsteer.model.errors import InputError
from skidsteer.model.fileio import write_text_atomic
from skidsteer.model.reporting import jsonable
from skidsteer.sweeps.sweep_cluster import dashboard_of
from skidsteer.sweeps.sweep_runners import run_task
from skidsteer.sweeps.sweep_spec import SweepSpec
from skidsteer.sweeps.sweep_tasks import Task, expand, route_stage

#: what a sweep writes in its output folder (``fileio.Output.names``)
OUTPUT_NAMES = ("tasks/*.json", "results.parquet", "results.csv", "drift.parquet", "drift.csv", "route_energy.png", "planner_cost.png", "drift.png", "arena/*")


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
                    rec = jsonable({**t.to_dict(), "status": "failed", "result": None, "figures": {}, "detail": {}, "timing": {},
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


__all__ = ["OUTPUT_NAMES", "SweepProgress", "SweepResult", "read_record", "run_sweep", "write_record"]
