"""Where a sweep runs (skidsteer/sweeps/sweep_cluster.py): scheduler addresses are checked before
anything connects, a local cluster has at most one worker per core, processes started
while the cluster starts ignore Ctrl-C without this process losing one, and a scheduler
without a dashboard (or one that does not answer) shows none."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading

import pytest

from skidsteer.model.errors import InputError
from skidsteer.sweeps.sweep_cluster import _children_ignore_sigint, check_scheduler_address, dashboard_of, max_local_workers

pytest.importorskip("distributed")


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "host:1", "tls://h.example:65535", "inproc://x"])
def test_scheduler_addresses_are_returned_as_given(address):
    assert check_scheduler_address(address) == address


@pytest.mark.parametrize("address, why", [("", "not a scheduler address; give"), ("tcp://a b:1", "not a scheduler address; give"),
                                          ("tcp://host:0", "port 0 is outside 1..65535"), ("http://host:80", "unknown protocol 'http'"),
                                          ("tcp://:8786", "no host")])
def test_a_bad_scheduler_address_is_one_line_naming_the_flag(address, why):
    with pytest.raises(InputError) as e:
        check_scheduler_address(address)
    msg = str(e.value)
    assert msg.startswith(f"--scheduler {address!r}") and why in msg and "\n" not in msg, msg


def test_a_local_cluster_has_one_worker_per_core_it_may_use():
    n = max_local_workers()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert n == max(2, cores)


def test_children_started_meanwhile_ignore_ctrl_c_and_this_process_keeps_its_own():
    assert threading.current_thread() is threading.main_thread()
    probe = "import signal; print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)"
    hit = False
    try:
        with _children_ignore_sigint():
            child = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
            # a Ctrl-C to this thread while the processes start: held (blocked), not lost
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
    except KeyboardInterrupt:
        hit = True
    assert child.stdout.strip() == "True"
    assert hit, "the Ctrl-C that arrived while the cluster started was lost"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # this process's handler is back
    after = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert after.stdout.strip() == "False"  # only processes started meanwhile ignore it


class _Silent:
    dashboard_link = "http://127.0.0.1:8787/status"

    def scheduler_info(self):
        raise OSError("no answer")


class _NoDashboard(_Silent):
    def scheduler_info(self):
        return {"services": {}}


def test_no_dashboard_address_without_a_dashboard_or_an_answer():
    assert dashboard_of(_Silent()) is None
    assert dashboard_of(_NoDashboard()) is None
