"""The Dask worker preload (skidsteer/sweeps/_dask_worker.py): a process that imports it ignores
Ctrl-C on its main thread (the sweep's own process handles it and closes the cluster)."""

from __future__ import annotations

import subprocess
import sys


def test_a_worker_that_preloads_it_ignores_ctrl_c():
    code = ("import signal; before = signal.getsignal(signal.SIGINT); import skidsteer.sweeps._dask_worker as w; "
            "w.dask_setup(None); print(before is signal.default_int_handler, signal.getsignal(signal.SIGINT) is signal.SIG_IGN)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True).stdout
    assert out.split() == ["True", "True"]


def test_imported_off_the_main_thread_it_leaves_the_handler_alone():
    code = ("import signal, threading; t = threading.Thread(target=lambda: __import__('skidsteer.sweeps._dask_worker')); t.start(); t.join(); "
            "print(signal.getsignal(signal.SIGINT) is signal.default_int_handler)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True).stdout
    assert out.strip() == "True"
