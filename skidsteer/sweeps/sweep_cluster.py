"""Where a sweep's tasks run: a Dask ``distributed`` client of an existing scheduler or of
a new local cluster whose worker processes ignore Ctrl-C (this process closes them), the
checks of a scheduler address and of the local cluster's size, and its dashboard.

``distributed`` is imported inside the functions that use it: ``import skidsteer.sweeps.sweep``
(and so every command line) does not load Dask.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from typing import Any, Iterator

from skidsteer.model.errors import InputError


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
    # the worker processes ignore Ctrl-C (started so, and skidsteer.sweeps._dask_worker, a worker
    # preload, keeps a restarted one so): a terminal sends it to the whole process group,
    # and this process closes the cluster
    cluster = None
    try:
        with _children_ignore_sigint():
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0",
                                   silence_logs=logging.ERROR, preload=["skidsteer.sweeps._dask_worker"])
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


__all__ = ["check_scheduler_address", "max_local_workers", "dask_client", "dashboard_of"]
