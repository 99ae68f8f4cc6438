"""Start-up kept small (issue 23, item 3): a command line that names its command builds that
command's parser alone and loads none of the heavy libraries until the work needs them; the
whole list (``--help``, no command, an unknown one) is the same as when every parser is built."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from skidsteer import cli

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("scipy.optimize", "scipy.interpolate", "matplotlib", "casadi", "ompl", "rasterio", "rosbags", "dask")

_PROBE = """
import json, sys
import skidsteer.cli as cli
argv = sys.argv[1:]
parser = cli.build_parser(argv[0])
parser.parse_args(argv)
heavy = sorted(m for m in sys.modules if any(m == h or m.startswith(h + ".") for h in {heavy!r}))
print(json.dumps(heavy))
"""


@pytest.mark.parametrize("argv", [["plan", "--compare", "--json"], ["profile", "outdoor", "--json"], ["plan", "--planner", "lattice"]])
def test_parsing_a_plan_or_profile_command_line_loads_no_heavy_library(argv):
    r = subprocess.run([sys.executable, "-c", _PROBE.format(heavy=HEAVY), *argv], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == []


def test_the_probe_sees_a_heavy_import():
    """The check above can fail: a parse that loads scipy.optimize is seen."""
    code = _PROBE.format(heavy=HEAVY).replace("parser.parse_args(argv)", "parser.parse_args(argv); import scipy.optimize")
    r = subprocess.run([sys.executable, "-c", code, "plan"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "scipy.optimize" in json.loads(r.stdout)


def _sub(parser):
    return next(a for a in parser._actions if isinstance(a.choices, dict))


def test_every_command_module_is_named_for_its_file():
    names = cli.command_names()
    assert "plan" in names and "profile" in names and not any(n.startswith("_") for n in names)
    for name in names:
        assert importlib.import_module(f"skidsteer.commands.{name}").NAME == name


@pytest.mark.parametrize("name", cli.command_names())
def test_a_command_alone_parses_as_in_the_whole_parser(name):
    alone, whole = _sub(cli.build_parser(name)), _sub(cli.build_parser())
    assert list(alone.choices) == [name]
    assert list(whole.choices) == cli.command_names()
    assert alone.choices[name].format_help() == whole.choices[name].format_help()


@pytest.mark.parametrize("argv", [[], ["plna"], ["-h", "plan"]])
def test_no_command_or_an_unknown_one_lists_every_command(argv, capsys):
    code = cli.main(argv)
    out = capsys.readouterr()
    text = out.out + out.err
    assert code in (0, 2)
    for name in cli.command_names():
        assert name in text
    if argv == ["plna"]:
        assert code == 2 and "invalid choice: 'plna'" in out.err and len(out.err.strip().splitlines()) == 1
    else:  # the help: every command with its one-line help
        steady = importlib.import_module("skidsteer.commands.steady")
        assert steady.HELP[:40] in " ".join(out.out.split())


def test_plans_planner_names_are_the_ompl_adapters():
    from skidsteer.commands import plan
    from skidsteer.planner.search import ompl_adapter

    assert plan.DEFAULT_PLANNER == ompl_adapter.DEFAULT_PLANNER
    assert plan.OMPL_PLANNERS == tuple(ompl_adapter.PLANNERS)


_SWEEP_PROBE = """
import contextlib, json, os, sys
from skidsteer.sweeps import sweep_cluster

@contextlib.contextmanager
def probe():  # where the cluster would start: which native threads take a Ctrl-C (SIGINT not blocked)?
    open_ = []
    for t in os.listdir("/proc/self/task"):
        if int(t) == os.getpid():
            continue  # the main thread: it takes the Ctrl-C
        blk = next(l for l in open(f"/proc/self/task/{t}/status") if l.startswith("SigBlk")).split()[1]
        if not int(blk, 16) & (1 << 1):
            open_.append(t)
    os.write(1, json.dumps({"threads": len(os.listdir("/proc/self/task")), "sigint_open": open_}).encode())  # the CLI sends print() to stderr
    os._exit(0)
    yield

sweep_cluster._children_ignore_sigint = probe
from skidsteer.cli import main
main(sys.argv[1:])
"""


def test_no_native_thread_takes_a_ctrl_c_when_a_sweeps_cluster_starts(tmp_path):
    """The commands load lazily, so a library's threads may start after the CLI's hold on
    Ctrl-C: where a sweep blocks Ctrl-C in its main thread (its cluster starting), every other
    thread must block it too, or the Ctrl-C is lost (``sweep_cluster._children_ignore_sigint``)."""
    spec = ROOT / "scenarios" / "sweeps" / "route-uncertainty.toml"
    r = subprocess.run([sys.executable, "-c", _SWEEP_PROBE, "sweep", str(spec), "--workers", "1", "--out", str(tmp_path / "sw")],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    found = json.loads(r.stdout.strip().splitlines()[-1])
    assert found["threads"] >= 2  # NumPy's BLAS thread at least: the probe looks at real threads
    assert found["sigint_open"] == []
