"""Hostile inputs at the library level (issue 11): effects that return NaN on a closed-loop
run with left and right turns (``turns_log``, tests/model/conftest.py), TOML files that are
not TOML, parameter files of another vehicle. The log rules' own hostile cases are in the
tests of their modules (test_log_currents, test_log_units, test_logs, test_signals)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.errors import InputError
from skidsteer.model.measurement.logs import read_log


# --- TOML and parameter files --------------------------------------------------------


@pytest.mark.parametrize("loader", [P.load_vehicle, P.load_terrain, PF.load_params_file])
@pytest.mark.parametrize("content", [bytes(range(256)), b"a = [1,\n", "\ufeffr = 1\n".encode("utf-16")])
def test_binary_or_malformed_toml_is_an_input_error(tmp_path, loader, content):
    f = tmp_path / "x.toml"
    f.write_bytes(content)
    with pytest.raises(InputError, match="x.toml"):
        loader(f)


def test_program_binary_toml(tmp_path):
    from skidsteer.model.programs import program

    f = tmp_path / "p.toml"
    f.write_bytes(bytes(range(256)))
    with pytest.raises(InputError, match="not valid TOML"):
        program(f)


@pytest.mark.parametrize("value", ["nan", "-5", "0", '"x"'])
def test_vehicle_total_power_limit_must_be_positive(tmp_path, value):
    src = Path(P.resolve("vehicles", "pioneer3at")).read_text().splitlines()
    lines = [f"P_total_max = {{ value = {value}, unit = \"W\" }}" if s.startswith("P_total_max") else s for s in src]
    f = tmp_path / "v.toml"
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match="P_total_max"):
        P.load_vehicle(f)


def test_params_file_of_another_vehicle_is_refused(tmp_path):
    f = tmp_path / "husky.toml"
    f.write_text('[fit]\nvehicle = "husky-a200"\nterrain = "ice"\n\n[parameters]\nmu = { value = 0.1, unit = "1" }\n')
    with pytest.raises(InputError, match="fitted on vehicle 'husky-a200'"):
        PF.apply_params_file(P.vehicle("pioneer3at"), P.terrain("vinyl"), f)
    v, t = PF.apply_params_file(P.vehicle("husky-a200"), P.terrain("ice", vehicle="husky-a200"), f)
    assert t.mu == 0.1


# --- effects that return NaN ----------------------------------------------------------


@pytest.mark.parametrize("fraction", [1.0, 0.5])
def test_effect_returning_nan_is_refused(turns_log, fraction):
    from skidsteer.model.measurement.compare import compare_log
    from skidsteer.model.effect_api import EffectBase

    class Broken(EffectBase):
        name = "broken"
        params = {}
        explain = "returns NaN"

        def torques(self, ctx, values):
            x = np.zeros(ctx.t.size)
            x[: int(math.ceil(fraction * x.size))] = np.nan
            return x, x

    log = read_log(turns_log)
    with pytest.raises(InputError, match="'broken'.*NaN"):
        compare_log(log, P.vehicle("pioneer3at"), P.terrain("vinyl"), [Broken()], rollout=False)
