"""Imported by each Dask worker process of a local sweep cluster (a worker ``preload`` of
``sweep_cluster.dask_client``): the worker ignores Ctrl-C. A terminal sends Ctrl-C to the whole
process group; the sweep's own process handles it and closes the cluster, and the workers
must not die on it printing tracebacks of their own."""

from __future__ import annotations

import signal
import threading

if threading.current_thread() is threading.main_thread():  # a worker's event loop runs on its main thread
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def dask_setup(worker: object) -> None:
    """Nothing to set up per worker (the module's import did it).

    Parameters
    ----------
    worker : distributed.Worker
    """
