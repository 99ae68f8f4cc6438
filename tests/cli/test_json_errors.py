"""Under ``--json`` every error is also one JSON object on stdout (issue 25, item 4).

The exit statuses stay those of the module docstring of ``skidsteer.cli`` (2 bad input, 3 a
bug, 130 interrupted); stderr keeps its one line; without ``--json`` stdout stays empty.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from skidsteer import cli
from skidsteer.cli import EXIT_INTERNAL, main

ROOT = Path(__file__).resolve().parents[2]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def one_object(out: str) -> dict:
    lines = [s for s in out.splitlines() if s.strip()]
    assert len(lines) == 1, out
    obj = json.loads(lines[0])
    assert isinstance(obj, dict)
    return obj


def test_plan_json_with_a_bad_argument_prints_one_object_and_exits_2():
    """The outcome of the issue, as a user's script sees it: a real process, stdout parsed."""
    r = subprocess.run([sys.executable, "-m", "skidsteer", "plan", "--json", "--speed", "fast"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    obj = one_object(r.stdout)
    assert obj["status"] == "bad_input" and obj["exit_status"] == 2
    assert obj["field"] == "--speed" and "fast" in obj["message"]
    assert r.stderr.strip() == obj["message"]  # the same one line on stderr


@pytest.mark.parametrize("argv, field", [
    (["plan", "--json", "--start", "1,2,3000"], "--start"),  # a library InputError naming its flag
    (["plan", "--json", "--seed", "-4"], "--seed"),  # argparse type error
    (["plan", "--json", "--no-such-flag"], None),  # argparse: unrecognized arguments
    (["plan", "--js", "--speed", "x"], "--speed"),  # argparse's unique prefix of --json
])
def test_bad_input_is_a_json_object_with_exit_2(capsys, argv, field):
    code, out, err = run(capsys, *argv)
    assert code == 2
    obj = one_object(out)
    assert obj["status"] == "bad_input" and obj["exit_status"] == 2 and obj["message"]
    assert obj.get("field") == field
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_bad_file_is_named_in_the_object(capsys, tmp_path):
    bad = tmp_path / "map.toml"
    bad.write_text("[map]\nfoo = 1\n")
    code, out, _ = run(capsys, "plan", str(bad), "--json")
    obj = one_object(out)
    assert code == 2 and obj["file"] == str(bad) and "unknown key 'map'" in obj["message"]
    code, out, _ = run(capsys, "plan", str(tmp_path / "missing.toml"), "--json")
    assert code == 2 and one_object(out)["status"] == "bad_input"


def test_every_command_answers_a_usage_error_in_json(capsys):
    names = [a for a in cli.build_parser()._subparsers._group_actions[0].choices]
    assert len(names) >= 10
    for name in names:
        code, out, _ = run(capsys, name, "--json", "--no-such-flag")
        assert code == 2, name
        assert one_object(out)["exit_status"] == 2, name


def _raising(exc):
    def run_(args):
        raise exc
    return run_


@pytest.mark.parametrize("exc, code, status", [
    (RuntimeError("boom"), EXIT_INTERNAL, "internal_error"),
    (KeyboardInterrupt(), 130, "interrupted"),
    (PermissionError(13, "Permission denied", "/x/route.geojson"), 2, "bad_input"),
])
def test_internal_errors_and_interrupts_keep_their_exit_status(capsys, monkeypatch, exc, code, status):
    import skidsteer.commands.steady as steady

    monkeypatch.setattr(steady, "run", _raising(exc))
    got, out, err = run(capsys, "steady", "--speed", "0.5", "--radius", "2", "--json")
    assert got == code
    obj = one_object(out)
    assert obj["status"] == status and obj["exit_status"] == code
    if isinstance(exc, OSError):
        assert obj["file"] == "/x/route.geojson"
    got, out, _ = run(capsys, "steady", "--speed", "0.5", "--radius", "2")  # without --json: stdout stays empty
    assert got == code and out == ""


def test_a_negative_answer_stays_the_command_report(capsys, tmp_path):
    """Exit 1 (no route) is an answer with the command's own JSON report, not an error object."""
    from skidsteer.planner.world.maps import maps_dir

    f = tmp_path / "narrow_no_tip.toml"
    f.write_text((maps_dir() / "narrow.toml").read_text().replace("radii_m = [", "turn_in_place = false\nradii_m = ["))
    code, out, _ = run(capsys, "plan", str(f), "--speed", "0.7", "--iterations", "300", "--json")
    rep = json.loads(out)
    assert code == 1 and rep["status"] == "no feasible route" and "exit_status" not in rep
