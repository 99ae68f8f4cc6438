"""A plan made on the user's own map file finds that map again (JSON key ``map_file``).

The plan JSON's ``scenario`` is the map's name, which ``load_map`` cannot resolve for a
user's file; without ``map_file``, ``profile`` and ``check`` of that JSON fell back to what
the segments carry, silently, from any working folder.
"""

from __future__ import annotations

import json
from pathlib import Path

from skidsteer.cli import main
from skidsteer.model.params import resolve
from skidsteer.planner.world.maps import load_map, map_file
from skidsteer.planner.routes.route_map import scenario_map
from skidsteer.planner.routes.route import Route
from skidsteer.planner.routes.route_map import path_scenario


def _user_map(tmp_path: Path) -> Path:
    text = resolve("maps", "lab").read_text()
    lines = ['name = "my_own_lab"' if ln.startswith("name =") else ln for ln in text.splitlines()]
    f = tmp_path / "maps" / "site.toml"
    f.parent.mkdir()
    f.write_text("\n".join(lines) + "\n")
    return f


def test_embedded_map_has_no_map_file() -> None:
    assert map_file(load_map("lab")) is None


def test_plan_of_a_map_file_is_found_again_from_another_folder(tmp_path, capsys, monkeypatch) -> None:
    f = _user_map(tmp_path)
    assert main(["plan", str(f), "--planner", "lattice", "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["scenario"] == "my_own_lab"
    assert plan["map_file"] == str(f.resolve())
    pj = tmp_path / "plan.json"
    pj.write_text(json.dumps(plan))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    tmap = scenario_map(path_scenario(str(pj)))
    assert tmap is not None and tmap.name == "my_own_lab"
    assert Route.from_dict(plan).scenario == str(f.resolve())
    assert main(["check", str(pj), "--json"]) == 0
    checked = json.loads(capsys.readouterr().out)
    assert checked["feasible"] is True
    assert abs(checked["energy_j"] - plan["energy_j"]) <= 5e-3 * plan["energy_j"]
