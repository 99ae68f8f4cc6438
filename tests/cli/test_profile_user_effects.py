"""A parameter file fitted with a user's effect reaches `profile` (--effects-from): the
optimiser uses the effect's hooks as CasADi expressions, and an effect whose hooks cannot
build them is refused with its name, never dropped."""

from __future__ import annotations

import json

import pytest

from skidsteer.cli import main

EFFECTS = '''
import numpy as np

from skidsteer.model.effect_api import EffectBase, param


class LinDrag(EffectBase):
    name = "lin-drag"
    explain = "a drag torque proportional to the wheel speed (arithmetic only: CasADi can build it)"
    params = {"ld_c": param(0.1, "N m s", 0.0, 5.0, "drag torque per wheel speed")}

    def torques(self, ctx, values):
        return values["ld_c"] * ctx.omega_l, values["ld_c"] * ctx.omega_r


class NumpyDrag(EffectBase):
    name = "numpy-drag"
    explain = "a drag written with numpy functions (CasADi cannot build it)"
    params = {"nd_c": param(0.1, "N m", 0.0, 1.0, "drag torque")}

    def torques(self, ctx, values):
        w = np.asarray(ctx.omega_l, float)
        return values["nd_c"] * np.sign(w), values["nd_c"] * np.sign(w)
'''

PARAMS = """[fit]
vehicle = "pioneer3at"
terrain = "vinyl"

[parameters]
mu = {{ value = 0.9, unit = "1", source = "test" }}

[effects]
names = [{names}]

[effects.values]
{values}
"""


def _files(tmp_path, name, values):
    (tmp_path / "fx.py").write_text(EFFECTS)
    (tmp_path / "path.csv").write_text("x,y\n0,0\n1,0.2\n2,0.6\n3,1.2\n")
    f = tmp_path / f"{name or 'none'}.toml"
    f.write_text(PARAMS.format(names=f'"{name}"' if name else "", values=values))
    return f


def _profile(capsys, tmp_path, params, *more):
    code = main(["profile", str(tmp_path / "path.csv"), "--params", str(params), "--objective", "energy", "--nodes", "40", "--json", *map(str, more)])
    return code, json.loads(capsys.readouterr().out)


def test_a_users_effect_in_a_params_file_reaches_the_profile(tmp_path, capsys):
    base = _files(tmp_path, None, "")
    drag = _files(tmp_path, "lin-drag", 'ld_c = { value = 0.8, unit = "N m s", source = "test" }')
    code, plain = _profile(capsys, tmp_path, base)
    assert code == 0 and plain["success"]
    code, fx = _profile(capsys, tmp_path, drag, "--effects-from", tmp_path / "fx.py")
    assert code == 0 and fx["success"]
    # a drag torque growing with speed: the same path costs more (in the optimiser's objective
    # and its dense check alike)
    assert fx["total_energy_J"] > 1.05 * plain["total_energy_J"]
    assert fx["verified"]["energy_j"] == pytest.approx(fx["total_energy_J"], rel=0.01)
    # without the file the effect is unknown: refused, naming how to give it
    code, err = _profile(capsys, tmp_path, drag)
    assert code == 2 and "lin-drag" in err["message"] and "--effects-from" in err["message"]


def test_a_users_effect_casadi_cannot_build_is_refused_by_name(tmp_path, capsys):
    bad = _files(tmp_path, "numpy-drag", 'nd_c = { value = 0.2, unit = "N m", source = "test" }')
    code, err = _profile(capsys, tmp_path, bad, "--effects-from", tmp_path / "fx.py")
    assert code == 2 and err["status"] == "bad_input"
    assert "numpy-drag" in err["message"] and "CasADi" in err["message"]
