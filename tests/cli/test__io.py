"""The inputs and outputs of a command (skidsteer/commands/_io.py): before a command runs,
an output that is also an input is refused naming both flags, so no command overwrites a
file it reads; --html is checked before the work (its folder, and not a file --out writes)."""

from __future__ import annotations

import argparse

import pytest

from skidsteer.commands._io import add_html_argument, checked_run, html_path
from skidsteer.model.errors import InputError


class _Cmd:
    __name__ = "fake"
    WRITES = {"out": None}
    ran: list = []

    @staticmethod
    def run(args):
        _Cmd.ran.append(args.log)
        return 0


def _parser():
    p = argparse.ArgumentParser(prog="skidsteer fake")
    p.add_argument("log")
    p.add_argument("--out")
    return p


def test_an_output_that_is_an_input_is_refused_before_the_command_runs(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("t\n0\n")
    p = _parser()
    run = checked_run(_Cmd, p)
    _Cmd.ran.clear()
    with pytest.raises(InputError) as e:
        run(p.parse_args([str(log), "--out", str(log)]))
    assert "--out" in str(e.value) and "input" in str(e.value) and _Cmd.ran == []
    assert log.read_text() == "t\n0\n"
    assert run(p.parse_args([str(log), "--out", str(tmp_path / "new.csv")])) == 0 and _Cmd.ran == [str(log)]


def test_html_is_checked_before_the_work(tmp_path):
    p = argparse.ArgumentParser()
    add_html_argument(p, "the routes")
    p.add_argument("--out")
    assert html_path(p.parse_args([])) is None
    assert html_path(p.parse_args(["--html", str(tmp_path / "v.html")])) == tmp_path / "v.html"
    with pytest.raises(InputError, match="the folder .* does not exist"):
        html_path(p.parse_args(["--html", str(tmp_path / "no" / "v.html")]))
    with pytest.raises(InputError, match="is a file the command also writes into --out"):
        html_path(p.parse_args(["--html", str(tmp_path / "plan.png"), "--out", str(tmp_path)]), ("*.png",))
