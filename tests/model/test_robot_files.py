"""The robot a parameter file describes: its effects split into what the motors draw and what
the drive reports, and the vehicle it was fitted on taking the place of a default but never
of a different ``--vehicle``."""

from __future__ import annotations

import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.robot_files import params_effects, params_vehicle, robot_from_params_file


def _params_file(tmp_path, body: str):
    p = tmp_path / "robot.toml"
    p.write_text(body)
    return str(p)


def test_no_file_no_effects():
    assert params_effects(None) == ((), {}, [])


def test_effects_of_a_file_and_what_is_in_the_energy(tmp_path):
    f = _params_file(tmp_path, '[effects]\nnames = ["viscous", "motoring-only-current"]\n[effects.values]\nvisc_c = 0.3\ni_gen = 0.5\n')
    effects, values, notes = params_effects(f)
    assert [e.name for e in effects] == ["viscous", "motoring-only-current"] and values == {"visc_c": 0.3, "i_gen": 0.5}
    assert any("viscous are in the model" in n for n in notes)
    assert any("motoring-only-current are a report of the drive" in n for n in notes)


def test_the_fitted_vehicle_replaces_the_default_not_a_different_one(tmp_path):
    f = _params_file(tmp_path, '[fit]\nvehicle = "husky-a200"\n')
    assert params_vehicle(None, f, "pioneer3at")[0] == "husky-a200"
    assert params_vehicle("husky-a200", f, "pioneer3at") == ("husky-a200", [])
    with pytest.raises(InputError, match="fitted on husky-a200, not on pioneer3at"):
        params_vehicle("pioneer3at", f, None)
    assert params_vehicle("pioneer3at", None, None) == ("pioneer3at", [])  # no file: as given


def test_the_robot_of_a_file_has_its_fitted_values_and_effects(tmp_path, pioneer):
    v, t = pioneer
    f = _params_file(tmp_path, f'[fit]\nterrain = "{t.name}"\n[parameters]\nmu = {{ value = 0.5, unit = "1" }}\n'
                     '[effects]\nnames = ["viscous"]\n[effects.values]\nvisc_c = 0.3\n')
    robot = robot_from_params_file(f, v, (t,))
    assert [e.name for e in robot.effects] == ["viscous"] and dict(robot.values) == {"visc_c": 0.3}
    assert robot.terrains[t.name].mu == 0.5 and robot.terrains[t.name].K == t.K  # the fitted value, the rest as before
