import math

import pytest

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.chapter import calibrate
from skidsteer.model.errors import InputError


def test_embedded_scenarios_load_with_sources():
    v = P.vehicle("pioneer3at")
    t = P.terrain("vinyl")
    assert (v.r, v.B, v.K_T, v.gear, v.eta, v.R_e, v.P_max, v.v_max) == (0.1075, 0.39, 0.023, 49.8, 0.76, 0.74, 51.0, 0.93)
    assert t.alpha == 1.5 and not v.recover_regen and v.total_power_limit == 102.0
    # every value says where it comes from
    assert all(v.sources.get(k) for k in ("m", "I", "B", "b", "r", "L", "C", "R_e", "K_T", "gear", "eta", "P_max"))
    assert all(t.sources.get(k) for k in ("mu", "K", "c_rr", "alpha"))


def test_terrain_values_are_the_calibration_optimum(p3at, vinyl):
    # restart the fit away from the stored values: it must come back to them
    from dataclasses import replace

    start = replace(vinyl, mu=vinyl.mu * 1.3, K=vinyl.K * 0.6, c_rr=vinyl.c_rr * 1.2)
    cal = calibrate(p3at, start, ("mu", "K", "c_rr"))
    assert cal.fit.status == "converged"
    for k in ("mu", "K", "c_rr"):
        p = cal.fit.params[k]
        assert abs(p.value - getattr(vinyl, k)) < 0.05 * p.stderr + 1e-3 * abs(p.value)


def _write(tmp_path, text, name="v.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


BASE = {k: (getattr(P.vehicle("pioneer3at"), k)) for k in ("m", "I", "B", "b", "r", "L", "C", "R_e", "K_T", "gear", "eta", "P_max")}


def _vehicle_toml(**over):
    d = dict(BASE, **over)
    return "\n".join(f"{k} = {{ value = {v}, unit = \"{P.PARAMETER_SPEC[k][0]}\" }}" if not isinstance(v, str) else f"{k} = {v}" for k, v in d.items())


@pytest.mark.parametrize(
    "over, needle",
    [
        (dict(m=-3.0), "m = -3.0"),
        (dict(eta=1.5), "eta = 1.5"),
        (dict(L=0.01), "L (0.01) must exceed C"),
        (dict(m='"heavy"'), "field 'm' must be a number"),
        (dict(m="nan"), "m is NaN"),
    ],
)
def test_bad_vehicle_values_name_the_field(tmp_path, over, needle):
    f = _write(tmp_path, _vehicle_toml(**over))
    with pytest.raises(InputError) as e:
        P.load_vehicle(f)
    assert needle in str(e.value) and str(f) in str(e.value)


def test_missing_field_and_unit_mismatch(tmp_path):
    d = dict(BASE)
    del d["R_e"]
    f = _write(tmp_path, "\n".join(f"{k} = {v}" for k, v in d.items()))
    with pytest.raises(InputError, match=r"missing field 'R_e'"):
        P.load_vehicle(f)
    f = _write(tmp_path, _vehicle_toml().replace('r = { value = 0.1075, unit = "m"', 'r = { value = 10.75, unit = "cm"'))
    with pytest.raises(InputError, match=r"field 'r' is in 'cm'; expected 'm'"):
        P.load_vehicle(f)
    f = _write(tmp_path, _vehicle_toml() + "\nwheel_count = 4\n")
    with pytest.raises(InputError, match="unknown field"):
        P.load_vehicle(f)
    f = _write(tmp_path, "m = = 3")
    with pytest.raises(InputError, match="not valid TOML"):
        P.load_vehicle(f)


def test_unknown_names():
    with pytest.raises(InputError, match="unknown vehicle 'tank'; known: .*pioneer3at"):
        P.vehicle("tank")
    with pytest.raises(InputError, match="unknown terrain 'lava'"):
        P.terrain("lava")
    with pytest.raises(InputError, match="no such file"):
        P.vehicle("missing.toml")


def test_params_file_round_trip(tmp_path, p3at, vinyl):
    f = _write(tmp_path, '[parameters]\nmu = { value = 0.5, unit = "1", stderr = 0.01 }\nK = 0.004\n', "p.toml")
    v, t = PF.apply_params_file(p3at, vinyl, f)
    assert (t.mu, t.K, v.m) == (0.5, 0.004, p3at.m)
    f = _write(tmp_path, "[parameters]\nzeta = 1\n", "q.toml")
    with pytest.raises(InputError, match="unknown parameter 'zeta'"):
        PF.apply_params_file(p3at, vinyl, f)
    assert math.isinf(P.Vehicle(name="x", **{**BASE}).U_max)


def test_a_misspelt_vehicle_or_terrain_field_names_the_nearest(tmp_path):
    src = P.resolve("terrains", "vinyl").read_text()
    bad = tmp_path / "t.toml"
    bad.write_text(src.replace("\nmu ", "\nmue ", 1))
    with pytest.raises(InputError, match=r"unknown field\(s\) mue .*did you mean 'mu'"):
        P.load_terrain(bad)
