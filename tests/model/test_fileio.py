"""Files appear whole or not at all."""

from __future__ import annotations

import os

import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.fileio import atomic_path, atomic_write, write_text_atomic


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
