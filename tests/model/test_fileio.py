"""Files appear whole or not at all, and no command writes over what it reads."""

from __future__ import annotations

import os

import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.fileio import Output, atomic_path, atomic_write, check_outputs, write_text_atomic


def test_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "log.csv"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt):
        with atomic_write(target) as fh:
            fh.write("new partial")
            raise KeyboardInterrupt
    assert target.read_text() == "old\n"
    assert sorted(os.listdir(tmp_path)) == ["log.csv"]


def test_interrupted_first_write_leaves_nothing(tmp_path):
    target = tmp_path / "fresh.toml"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert os.listdir(tmp_path) == []


def test_success_replaces_whole(tmp_path):
    target = tmp_path / "a.txt"
    write_text_atomic(target, "x" * 100_000)
    assert target.read_text() == "x" * 100_000
    assert os.listdir(tmp_path) == ["a.txt"]


def test_unwritable_folder_is_an_input_error_naming_the_path(tmp_path):
    missing = tmp_path / "no" / "such" / "dir" / "f.csv"
    with pytest.raises(InputError, match="f.csv"):
        write_text_atomic(missing, "x")


def test_an_output_that_is_an_input_or_a_link_to_it_is_refused(tmp_path):
    log = tmp_path / "run.csv"
    log.write_text("t\n0\n")
    with pytest.raises(InputError, match=r"--out .*run\.csv: is also an input \(LOG "):
        check_outputs({"LOG": [log]}, [Output("--out", str(log))])
    hard = tmp_path / "hard.csv"
    os.link(log, hard)
    with pytest.raises(InputError, match=r"is the same file as the input LOG .* \(a link to it\)"):
        check_outputs({"LOG": [log]}, [Output("--out", str(hard))])
    check_outputs({"LOG": [log]}, [Output("--out", str(tmp_path / "other.csv")), Output("--plots", "")])  # not written: no check


def test_a_folder_output_must_not_hold_an_input_under_a_name_it_writes(tmp_path):
    d = tmp_path / "figs"
    d.mkdir()
    (d / "run.csv").write_text("t\n0\n")
    inputs = {"LOG": [d / "run.csv"]}
    check_outputs(inputs, [Output("--plots", str(d), folder=True, names=("*.png",))])  # the input is not among the names written
    with pytest.raises(InputError, match=r"--plots .*: the input LOG .* lies in this folder under a name the command writes there"):
        check_outputs(inputs, [Output("--plots", str(d), folder=True, names=("*.csv",))])
    with pytest.raises(InputError, match=r"lies inside the input folder LOGS"):
        check_outputs({"LOGS": [d]}, [Output("--out", str(d / "new.toml"))])
    with pytest.raises(InputError, match=r"is an input file \(LOG .*\), not an output folder"):
        check_outputs(inputs, [Output("--plots", str(d / "run.csv"), folder=True)])
