"""The command line is a printer over the library (issue 10): size limits, no library module
importing the commands, shared pieces from one place, library errors naming flags only
through the CLI."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from skidsteer.cli import flag_message, main
from skidsteer.model.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
COMMANDS = ROOT / "skidsteer" / "commands"


def _functions(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, node.end_lineno - node.lineno + 1


def test_no_command_module_over_200_lines_and_no_function_over_120():
    big = [p.name for p in COMMANDS.glob("*.py") if len(p.read_text().splitlines()) > 200]
    assert not big
    long = [(p.name, f, n) for p in (ROOT / "skidsteer").rglob("*.py") for f, n in _functions(p) if n > 120]
    assert not long


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            mod = ("." * node.level) + (node.module or "")
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_no_library_module_imports_the_command_line():
    lib = [p for d in ("model", "planner") for p in (ROOT / d).glob("*.py")] + [p for p in (ROOT / "skidsteer").glob("*.py") if p.name not in ("cli.py", "__main__.py")]  # the entry points
    bad = [(p.name, m) for p in lib for m in _imports(p) if m.startswith(("skidsteer.commands", "skidsteer.cli", ".commands", ".cli"))]
    assert not bad


def test_no_command_imports_a_private_name_of_another_command():
    bad = []
    for p in COMMANDS.glob("*.py"):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module and not node.module.startswith("_"):
                bad += [(p.name, node.module, a.name) for a in node.names if a.name.startswith("_")]
    assert not bad


def test_one_log_metadata_reader_and_one_jsonable(monkeypatch, tmp_path):
    import skidsteer.sweep as S
    from skidsteer.commands import _common, fit
    from skidsteer.model import bags, log_models, logs, reporting

    assert S._log_meta is logs.read_log_meta and bags.read_log_meta is logs.read_log_meta
    assert fit.any_log_meta is bags.any_log_meta and log_models.any_log_meta is bags.any_log_meta
    seen = []
    monkeypatch.setattr(bags, "read_log_meta", lambda p: seen.append(p) or {"vehicle": "v"})
    f = tmp_path / "a.csv"
    f.write_text("# vehicle: v\nt\n0\n")
    assert bags.any_log_meta(f) == {"vehicle": "v"} and seen == [f]  # a CSV's metadata: the one reader
    assert S._jsonable is reporting.jsonable and _common.jsonable is reporting.jsonable
    from skidsteer.commands import compare

    assert not hasattr(compare, "read_log_meta") and not hasattr(compare, "_fmt")


def test_read_log_meta_reads_the_head_only(tmp_path):
    from skidsteer.model.logs import read_log_meta

    f = tmp_path / "l.csv"
    f.write_text("# Vehicle: husky\n\n# terrain: asphalt\nt,omega_l\n0,1\n# vehicle: not-this\n")
    assert read_log_meta(f) == {"vehicle": "husky", "terrain": "asphalt"}
    assert read_log_meta(tmp_path / "missing.csv") == {}


def test_check_and_profile_take_map_terrains_from_one_function(monkeypatch, capsys, tmp_path):
    import json

    import skidsteer.planner.trajectory_files as TF

    calls = []
    real = TF.map_terrains
    monkeypatch.setattr(TF, "map_terrains", lambda tmap: calls.append(getattr(tmap, "name", None)) or real(tmap))
    assert main(["profile", "lab", "--nodes", "60", "--json"]) == 0
    prof = tmp_path / "p.json"
    prof.write_text(capsys.readouterr().out)
    assert json.loads(prof.read_text())["scenario"] == "lab"
    assert calls == ["lab"]
    assert main(["check", str(prof), "--json"]) in (0, 1)
    assert calls == ["lab", "lab"]  # check found the map's terrains through the same function
    for name in ("check.py", "profile.py"):
        assert "tmap.terrains" not in (COMMANDS / name).read_text()


def test_profile_does_not_run_the_command_line():
    src = (COMMANDS / "profile.py").read_text()
    assert "cli" not in _imports(COMMANDS / "profile.py") and "main(" not in src


@pytest.mark.parametrize("message, param, flags, shown", [
    ("speed_mps -1: must be positive", "speed_mps", {"speed_mps": "--speed"}, "--speed -1: must be positive"),
    ("budget_s 5: must be at least 10 s", "budget_s", {}, "--budget-s 5: must be at least 10 s"),
    ("shorten `duration` or lengthen `dt`", "duration", {}, "shorten --duration or lengthen --dt"),
    ("x.toml: pass terrain_name (one of a, b)", "terrain_name", {"terrain_name": "--params-terrain"}, "x.toml: pass --params-terrain (one of a, b)"),
    ("speed 3: give a forward speed", "speed", {}, "--speed 3: give a forward speed"),  # the first mention only
    ("a file: no such file", None, {}, "a file: no such file"),
])
def test_library_parameters_become_the_commands_flags(message, param, flags, shown):
    assert flag_message(InputError(message, param=param), flags) == shown


def test_a_library_message_reaches_the_user_with_the_flag(capsys, tmp_path):
    line = tmp_path / "line.csv"
    line.write_text("x,y\n0,0\n1,0\n2,0\n")
    assert main(["profile", str(line), "--time-cost", "-1", "--objective", "weighted"]) == 2
    err = capsys.readouterr().err
    assert "--time-cost -1" in err and "weight_w" not in err


def test_progress_goes_to_stderr_only_plain_lines_off_a_terminal_and_a_tqdm_bar_on_one(capsys, monkeypatch):
    import io

    from skidsteer.progress import Progress

    monkeypatch.delenv("SKIDSTEER_PROGRESS", raising=False)
    p = Progress("convert", None, every_s=0.0, unit="messages read")
    p.update(5000)
    p.done()
    out, err = capsys.readouterr()
    assert out == "" and err == "convert: 5000 messages read (00:00)\n"

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    monkeypatch.setattr("sys.stderr", tty)
    q = Progress("fit", 10, every_s=0.0)
    q.update(4, "model evaluations")
    q.update(10)
    q.done()
    assert "\r" in tty.getvalue() and "10/10" in tty.getvalue()  # tqdm redraws one line in place
    assert capsys.readouterr().out == ""


def test_progress_off_a_terminal_ends_with_the_final_count_once_it_has_printed(capsys, monkeypatch):
    from skidsteer.progress import Progress

    monkeypatch.delenv("SKIDSTEER_PROGRESS", raising=False)
    p = Progress("sweep x stage 1", 4, every_s=0.0)
    p.update(1, "done")
    p.every = 3600.0  # the next updates fall between two lines
    p.update(3, "done")
    p.update(4, "done")
    p.done()
    lines = capsys.readouterr().err.splitlines()
    assert [ln.split(" done")[0] for ln in lines] == ["sweep x stage 1: 1/4", "sweep x stage 1: 4/4"]
    quiet = Progress("short", 4)  # never printed (shorter than its interval): stays quiet at the end
    quiet.update(4)
    quiet.done()
    assert capsys.readouterr().err == ""
