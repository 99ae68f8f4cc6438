"""No output path may be an input (issue 21): every command with an output flag refuses,
with one line and exit 2 before any work, an output that is one of the files it reads
(by name, symbolic or hard link, inside a bag or log folder, a file a map names) or that
is not a regular file (a device node, a FIFO); every input is left byte for byte."""

from __future__ import annotations

import os
import shutil
import stat
from pathlib import Path

import pytest

from skidsteer.cli import main

ROOT = Path(__file__).resolve().parents[2]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err: str) -> bool:
    errors = [s for s in err.strip().splitlines() if ": error:" in s or "internal error" in s]
    return len(errors) == 1 and "Traceback" not in err


def snapshot(d: Path) -> dict[str, tuple[str, bytes | None]]:
    """Every entry under ``d``: its kind and, for a regular file, its bytes."""
    out = {}
    for p in sorted(d.rglob("*")):
        m = os.lstat(p).st_mode
        kind = "link" if stat.S_ISLNK(m) else "dir" if stat.S_ISDIR(m) else "fifo" if stat.S_ISFIFO(m) else "file"
        out[str(p.relative_to(d))] = (kind, p.read_bytes() if kind == "file" else os.readlink(p) if kind == "link" else None)
    return out


@pytest.fixture()
def tree(tmp_path, simulated_log):
    """A working folder a careless user might have: a log (and links to it), bags, model
    files, a program, waypoints, a map whose occupancy image sits in a plot folder, a sweep
    spec over a folder of logs. The files are only named, never read: the refusal comes first."""
    log = simulated_log("", seed=2, prog="straight")[0]
    shutil.copy(log, tmp_path / "log.csv")
    (tmp_path / "link.csv").symlink_to(tmp_path / "log.csv")
    os.link(tmp_path / "log.csv", tmp_path / "hard.csv")
    (tmp_path / "run.bag").write_bytes(b"#ROSBAG V2.0\n" + bytes(200))
    (tmp_path / "run.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(200))
    bag = tmp_path / "bagdir"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n")
    (bag / "bagdir_0.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(100))
    (tmp_path / "elsewhere.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(50))
    (bag / "bagdir_1.mcap").symlink_to(tmp_path / "elsewhere.mcap")  # a bag file that is a link
    shutil.copy(ROOT / "scenarios" / "mappings" / "husky-a200.toml", tmp_path / "mapping.toml")
    shutil.copy(ROOT / "scenarios" / "vehicles" / "pioneer3at.toml", tmp_path / "veh.toml")
    shutil.copy(ROOT / "scenarios" / "programs" / "straight.toml", tmp_path / "prog.toml")
    (tmp_path / "params.toml").write_text('[fit]\nvehicle = "pioneer3at"\nterrain = "vinyl"\n\n[parameters]\nmu = { value = 0.5, unit = "1" }\n')
    (tmp_path / "wp.csv").write_text("x,y\n0,0\n1,0\n2,0.5\n3,1.5\n")
    (tmp_path / "plots").mkdir()
    (tmp_path / "plots" / "plan_energy.png").write_bytes(b"P5\n4 4\n255\n" + bytes([255] * 16))  # the occupancy image
    (tmp_path / "site.yaml").write_text("image: plots/plan_energy.png\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\n")
    (tmp_path / "map.toml").write_text('name = "site"\noccupancy = "site.yaml"\nvehicle = "veh.toml"\n'
                                       'start = { x = 0.3, y = 0.3, heading_deg = 0 }\ngoal = { x = 1.5, y = 1.5, heading_deg = 0 }\n')
    (tmp_path / "logs").mkdir()
    shutil.copy(log, tmp_path / "logs" / "a.csv")
    (tmp_path / "spec.toml").write_text('[sweep]\nname = "s"\ntask = "fit"\n\n[set]\nlogs = "logs"\nfree = ["mu"]\nholdout = 0\nmax_nfev = 2\n')
    (tmp_path / "figs").mkdir()
    shutil.copy(tmp_path / "veh.toml", tmp_path / "figs" / "fig04_resistance_torque.png")
    (tmp_path / "cal").mkdir()
    shutil.copy(tmp_path / "veh.toml", tmp_path / "cal" / "calibration_program.toml")
    (tmp_path / "prof").mkdir()
    shutil.copy(tmp_path / "veh.toml", tmp_path / "prof" / "route.geojson")
    return tmp_path


# (command line, what the message must say); every command with an output flag appears
CASES = {
    "convert-bag": (["convert", "run.bag", "--out", "run.bag"], "also an input"),
    "convert-mcap": (["convert", "run.mcap", "--out", "run.mcap"], "also an input"),
    "convert-metadata": (["convert", "bagdir", "--out", "bagdir/metadata.yaml"], "input"),
    "convert-own-mcap": (["convert", "bagdir", "--out", "bagdir/bagdir_0.mcap"], "input"),
    "convert-via-metadata": (["convert", "bagdir/metadata.yaml", "--out", "bagdir/bagdir_0.mcap"], "input"),
    "convert-linked-bag-file": (["convert", "bagdir", "--out", "elsewhere.mcap"], "also an input"),
    "convert-into-bag-folder": (["convert", "bagdir", "--out", "bagdir/new.csv"], "inside the input folder"),
    "convert-bag-folder": (["convert", "bagdir", "--out", "bagdir"], "input"),
    "convert-mapping": (["convert", "run.bag", "--mapping", "mapping.toml", "--out", "mapping.toml"], "also an input"),
    "fit-log": (["fit", "log.csv", "--out", "log.csv"], "also an input"),
    "fit-symlink": (["fit", "log.csv", "--out", "link.csv"], "also an input"),
    "fit-hardlink": (["fit", "log.csv", "--out", "hard.csv"], "same file"),
    "fit-vehicle": (["fit", "log.csv", "--vehicle", "veh.toml", "--out", "veh.toml"], "also an input"),
    "fit-params": (["fit", "log.csv", "--params", "params.toml", "--out", "params.toml"], "also an input"),
    "fit-plots": (["fit", "log.csv", "--plots", "log.csv"], "input file"),
    "simulate-program": (["simulate", "--program", "prog.toml", "--out", "prog.toml"], "also an input"),
    "simulate-params": (["simulate", "--program", "straight", "--params", "params.toml", "--out", "params.toml"], "also an input"),
    "simulate-plots": (["simulate", "--program", "prog.toml", "--out", "new.csv", "--plots", "prog.toml"], "input file"),
    "compare": (["compare", "log.csv", "--out", "log.csv"], "input file"),
    "compare-bag-folder": (["compare", "bagdir", "--out", "bagdir"], "input folder"),
    "diagnose": (["diagnose", "log.csv", "--out", "log.csv"], "input file"),
    "diagnose-html": (["diagnose", "log.csv", "--html", "link.csv"], "also an input"),
    "compare-html": (["compare", "log.csv", "--html", "log.csv"], "also an input"),
    "plan-html-map": (["plan", "map.toml", "--html", "site.yaml"], "also an input"),
    "check": (["check", "log.csv", "--out", "log.csv"], "input file"),
    "experiment": (["experiment", "--vehicle", "cal/calibration_program.toml", "--out", "cal"], "name the command writes"),
    "pareto": (["pareto", "wp.csv", "--out", "wp.csv"], "input file"),
    "plan-map-image": (["plan", "map.toml", "--out", "plots"], "name the command writes"),
    "plan-map": (["plan", "map.toml", "--out", "map.toml"], "input file"),
    "profile": (["profile", "wp.csv", "--out", "wp.csv"], "input file"),
    "profile-folder": (["profile", "wp.csv", "--vehicle", "prof/route.geojson", "--out", "prof"], "name the command writes"),
    "reproduce": (["reproduce", "--vehicle", "figs/fig04_resistance_torque.png", "--out", "figs"], "name the command writes"),
    "sweep-log-folder": (["sweep", "spec.toml", "--workers", "0", "--out", "logs"], "input folder"),
    "sweep-spec": (["sweep", "spec.toml", "--workers", "0", "--out", "spec.toml"], "input file"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_an_output_that_is_an_input_is_refused_before_any_work(capsys, monkeypatch, tree, name):
    argv, match = CASES[name]
    monkeypatch.chdir(tree)
    before = snapshot(tree)
    code, out, err = run(capsys, *argv)
    assert code == 2 and one_line(err), err
    assert match in err and "--" in err.split("error:", 1)[1], err
    assert "planning" not in err and "messages read" not in err  # refused before the work began
    assert snapshot(tree) == before


def test_every_command_with_an_output_flag_is_covered():
    from skidsteer.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.choices and isinstance(a.choices, dict))
    with_outputs = {n for n, p in sub.choices.items() if any(set(a.option_strings) & {"--out", "--plots"} for a in p._actions)}
    covered = {argv[0] for argv, _ in CASES.values()}
    assert with_outputs == covered
    import skidsteer.commands.sweep as cmd
    from skidsteer.sweeps import sweep as S

    assert cmd.WRITES["out"] == S.OUTPUT_NAMES  # the command declares what the library writes


@pytest.mark.parametrize("argv", [["simulate", "--program", "straight", "--duration", "1", "--out", "{o}"],
                                  ["fit", "log.csv", "--free", "mu", "--max-nfev", "2", "--out", "{o}"],
                                  ["convert", "run.bag", "--out", "{o}"]], ids=lambda a: a[0])
@pytest.mark.parametrize("node", ["/dev/null", "/dev/full", "fifo"])
def test_a_device_node_or_fifo_as_out_is_refused(capsys, monkeypatch, tree, argv, node):
    monkeypatch.chdir(tree)
    if node == "fifo":
        os.mkfifo(tree / "fifo")
    target = Path(node) if node.startswith("/") else tree / node
    if not target.exists():
        pytest.fail(f"{target} missing on this machine")
    mode = os.stat(target).st_mode
    code, _, err = run(capsys, *[a.format(o=target) for a in argv])
    assert code == 2 and one_line(err) and "not a regular file" in err, err
    assert os.stat(target).st_mode == mode  # still the device node / FIFO it was


def test_a_fifo_where_a_plot_would_go_is_refused_before_planning(capsys, monkeypatch, tree):
    monkeypatch.chdir(tree)
    (tree / "out").mkdir()
    os.mkfifo(tree / "out" / "plan_energy.png")
    code, _, err = run(capsys, "plan", "lab", "--time", "0.2", "--out", "out")
    assert code == 2 and one_line(err) and "plan_energy.png" in err and "FIFO" in err and "planning" not in err


def test_the_atomic_writer_refuses_a_device_node_itself(tmp_path):
    from skidsteer.model.errors import InputError
    from skidsteer.model.fileio import write_text_atomic

    os.mkfifo(tmp_path / "p")
    with pytest.raises(InputError, match="not a regular file"):
        write_text_atomic(tmp_path / "p", "x")
    assert stat.S_ISFIFO(os.stat(tmp_path / "p").st_mode) and list(tmp_path.iterdir()) == [tmp_path / "p"]


def test_outputs_beside_the_inputs_are_still_written(capsys, monkeypatch, tree):
    """Not every shared folder is a collision: a plot folder holding the log under a name
    the command does not write, and a parameter file beside the log, are fine."""
    monkeypatch.chdir(tree)
    shutil.copy(tree / "log.csv", tree / "plots" / "log.csv")
    code, _, err = run(capsys, "fit", "plots/log.csv", "--free", "mu", "--max-nfev", "2", "--holdout", "0", "--out", "fitted.toml", "--plots", "plots")
    assert code == 0, err
    assert (tree / "fitted.toml").is_file() and (tree / "plots" / "log.csv").read_bytes() == (tree / "log.csv").read_bytes()
