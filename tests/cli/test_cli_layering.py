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
    from skidsteer.sweeps import sweep, sweep_runners, sweep_spec
    from skidsteer.commands import _common, fit
    from skidsteer.model.measurement import bags, log_models, logs
    from skidsteer.model import reporting

    assert sweep_spec.read_log_meta is logs.read_log_meta and sweep_runners.read_log_meta is logs.read_log_meta and bags.read_log_meta is logs.read_log_meta
    assert fit.any_log_meta is bags.any_log_meta and log_models.any_log_meta is bags.any_log_meta
    seen = []
    monkeypatch.setattr(bags, "read_log_meta", lambda p: seen.append(p) or {"vehicle": "v"})
    f = tmp_path / "a.csv"
    f.write_text("# vehicle: v\nt\n0\n")
    assert bags.any_log_meta(f) == {"vehicle": "v"} and seen == [f]  # a CSV's metadata: the one reader
    assert sweep.jsonable is reporting.jsonable and sweep_runners.jsonable is reporting.jsonable and _common.jsonable is reporting.jsonable
    from skidsteer.commands import compare

    assert not hasattr(compare, "read_log_meta") and not hasattr(compare, "_fmt")


def test_read_log_meta_reads_the_head_only(tmp_path):
    from skidsteer.model.measurement.logs import read_log_meta

    f = tmp_path / "l.csv"
    f.write_text("# Vehicle: husky\n\n# terrain: asphalt\nt,omega_l\n0,1\n# vehicle: not-this\n")
    assert read_log_meta(f) == {"vehicle": "husky", "terrain": "asphalt"}
    assert read_log_meta(tmp_path / "missing.csv") == {}


def test_check_and_profile_take_map_terrains_from_one_function(monkeypatch, capsys, tmp_path):
    import json

    import skidsteer.planner.routes.route_map as rmap

    calls = []
    real = rmap.map_terrains
    monkeypatch.setattr(rmap, "map_terrains", lambda tmap: calls.append(getattr(tmap, "name", None)) or real(tmap))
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
