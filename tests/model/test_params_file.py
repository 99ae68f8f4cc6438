"""The parameter file's one module: hostile strings survive the round trip (tomli-w writes
them), the layout users and other code read is the documented one, and its functions live
in that module only (no aliases under old import locations)."""

from __future__ import annotations

import math
import re
import tomllib
from types import SimpleNamespace

import pytest

from skidsteer.model.measurement import logfit
from skidsteer.model import params, params_file
from skidsteer.model.errors import InputError
from skidsteer.model.parameter import Parameter

HOSTILE = [
    'quote " and backslash \\ end',
    "new\nline",
    "carriage\rreturn",
    "tab\tinside",
    "unicode µ ø 日本 \u2028 \U0001f600",
    "bell\x07 escape\x1b nul\x00 del\x7f",
    '"""triple"""',
    "] [parameters] # not a table",
    "",
]


class _Effect:
    name = "no-load-current"
    explain = "x"
    params = {"i_0": Parameter("i_0", 0.05, "A", 0.0, 5.0, True), "i_fixed": Parameter("i_fixed", 0.2, "A", 0.0, 5.0, False)}

    def electrical(self, ctx, values, i_l, i_r, u_l, u_r):  # pragma: no cover - never called
        return i_l, i_r, u_l, u_r


def _result(name: str = "v", *, warnings=(), stderr=0.003, effects=(), mu=0.52):
    ps = {"mu": Parameter("mu", mu, "1", 0.0, 3.0, True, stderr=stderr), "i_0": Parameter("i_0", 1.3, "A", 0.0, 5.0, True, stderr=0.01)}
    free = ("mu", "i_0") if effects else ("mu",)
    fit = SimpleNamespace(params=ps, status="converged", warnings=list(warnings))
    return SimpleNamespace(
        fit=fit, free=free, vehicle=SimpleNamespace(name=name), terrain=SimpleNamespace(name=name), effects=tuple(effects),
        values={"mu": mu, "i_0": 1.3, "i_fixed": 0.2}, uncertainty=None, region=None,
        summary=lambda: {"train_current_fit_pct": 91.25, "held_out_current_fit_pct": None},
    )


@pytest.mark.parametrize("s", HOSTILE)
def test_hostile_strings_round_trip(s):
    res = _result(s, warnings=[f"warning {s}"], effects=[_Effect()])
    text = params_file.params_file_text(res, train_files=[f"run {s}.csv"], held_out_files=[f"held {s}.csv"])
    data = tomllib.loads(text)  # valid TOML whatever the strings hold
    assert data["fit"] == {"vehicle": s, "terrain": s}
    assert data["parameters"]["mu"]["source"] == f"fit: skidsteer fit on run {s}.csv"
    assert data["parameters"]["mu"]["value"] == 0.52
    assert data["effects"]["names"] == ["no-load-current"]
    assert set(data["effects"]["values"]) == {"i_0", "i_fixed"}
    # a comment line stays a comment: every line is blank, a comment, a table header or key = value
    for line in text.split("\n"):  # TOML lines end at \n only (not at U+2028)
        assert line == "" or line.startswith("#") or re.match(r"^\[[a-z_.]+\]$", line) or re.match(r"^[A-Za-z0-9_\-]+ = ", line), line


def test_nan_and_inf_written_as_toml_numbers():
    text = params_file.params_file_text(_result(stderr=math.inf, mu=math.nan), train_files=["a.csv"])
    mu = tomllib.loads(text)["parameters"]["mu"]
    assert math.isnan(mu["value"]) and mu["stderr"] == math.inf


def test_layout_is_the_documented_one():
    """One inline table per parameter on one line, the sections and comments users read
    (docs/measurements.md, the committed docs/measurements/*.toml); written by hand here."""
    text = params_file.params_file_text(_result("husky-a200", effects=[_Effect()]), train_files=["a.csv", "b.csv"])
    lines = text.splitlines()
    assert lines[0].startswith("# Calibrated by `skidsteer fit` on ") and lines[0].endswith(": vehicle husky-a200, terrain husky-a200.")
    assert lines[1:] == [
        "# Training logs: a.csv, b.csv",
        "# Training one-step current fit 91.2 %; status converged",
        "",
        "[fit]",
        'vehicle = "husky-a200"',
        'terrain = "husky-a200"',
        "",
        "[parameters]",
        'mu = { value = 0.52, unit = "1", source = "fit: skidsteer fit on a.csv, b.csv", stderr = 0.003 }',
        "",
        "[effects]",
        'names = ["no-load-current"]',
        "",
        "[effects.values]",
        'i_0 = { value = 1.3, unit = "A", source = "fit: skidsteer fit on a.csv, b.csv", stderr = 0.01 }',
        'i_fixed = { value = 0.2, unit = "A", source = "fixed" }',
    ]


def test_write_and_read_back(tmp_path):
    from skidsteer.model.effects import library

    res = _result("pioneer3at", effects=[library()["no-load-current"]])
    path = params_file.write_params_file(tmp_path / "sub" / "cal.toml", res, train_files=["a.csv"])
    loaded = params_file.load_params_file(path)
    assert loaded["mu"].value == 0.52 and loaded["mu"].stderr == 0.003 and loaded["mu"].unit == "1"
    assert params_file.read_params_effects(path) == (["no-load-current"], {"i_0": 1.3})
    # the fake effect's extra parameter is not one of the library's no-load-current: refused
    fake = params_file.write_params_file(tmp_path / "fake.toml", _result("pioneer3at", effects=[_Effect()]), train_files=["a.csv"])
    with pytest.raises(InputError, match=r"'i_fixed' is not a parameter of the effects no-load-current"):
        params_file.read_params_effects(fake)
    assert params_file.params_file_vehicle(path) == "pioneer3at" and params_file.params_file_terrain(path) == "pioneer3at"
    v, t = params_file.apply_params_file(params.vehicle("pioneer3at"), params.terrain("vinyl"), path)
    assert t.mu == 0.52 and v == params.vehicle("pioneer3at")
    with pytest.raises(InputError, match="fitted on vehicle 'pioneer3at'"):
        params_file.apply_params_file(params.vehicle("husky-a200"), params.terrain("vinyl"), path)


def test_bad_entries_are_input_errors(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('[parameters]\nmu = { value = 0.5, stderr = "big" }\n')
    with pytest.raises(InputError, match="stderr"):
        params_file.load_params_file(f)
    f.write_text('[effects]\nnames = ["viscous"]\nvalues = 3\n')
    with pytest.raises(InputError, match=r"\[effects.values\] must be a table"):
        params_file.read_params_effects(f)
    with pytest.raises(InputError, match="no such file"):
        params_file.read_params_effects(tmp_path / "missing.toml")


@pytest.mark.parametrize("name", ["params_file_table", "load_params_file", "params_file_terrain", "params_file_vehicle",
                                  "require_params_vehicle", "apply_params_file"])
def test_moved_names_are_not_aliased_in_params(name):
    assert callable(getattr(params_file, name)) and not hasattr(params, name)


@pytest.mark.parametrize("name", ["params_file_text", "write_params_file", "read_params_effects"])
def test_moved_names_are_not_aliased_in_logfit(name):
    assert callable(getattr(params_file, name)) and not hasattr(logfit, name)


def test_old_private_toml_writers_are_gone():
    assert not hasattr(logfit, "_toml_str") and not hasattr(logfit, "_toml_value")


def test_default_free_is_one_tuple():
    assert params.DEFAULT_FREE == ("mu", "K", "c_rr") and not hasattr(logfit, "DEFAULT_FREE")
    assert logfit.fit_logs.__defaults__[0] is params.DEFAULT_FREE


# --------------------------------------------------------------------------- every table checked

_GOOD = """[fit]
vehicle = "pioneer3at"
terrain = "vinyl"

[parameters]
mu = {{ value = 0.5, unit = "1", stderr = {se_mu} }}
K = {{ value = 0.003, unit = "m", stderr = 0.0001 }}

[effects]
names = ["no-load-current"]

[effects.values]
i_0 = {{ value = 0.2, unit = "A", stderr = 0.01 }}

[uncertainty]
names = {names}
covariance = {cov}

[uncertainty.noise]
sigma_a = 0.3
rho1 = {rho1}
q_a2s = 0.02
run_rel_sd = 0.05
n_runs = 3
ess_fraction = 1.0
unseen_rel_sd = 0.25
sigma_i_a = 0.2
{extra}"""


def _pfile(tmp_path, **kw):
    cov = [[0.01**2, 0.5 * 0.01 * 1e-4, 0.0], [0.5 * 0.01 * 1e-4, 1e-4**2, 0.0], [0.0, 0.0, 0.01**2]]
    fields = {"se_mu": 0.01, "names": '["mu", "K", "i_0"]', "cov": repr(cov), "rho1": 0.3, "extra": ""}
    fields.update(kw)
    f = tmp_path / "p.toml"
    f.write_text(_GOOD.format(**fields))
    return f


def test_a_consistent_file_reads(tmp_path):
    from skidsteer.model.measurement.uncertainty_file import read_uncertainty

    f = _pfile(tmp_path, extra="\n[correlations]\nmu.K = 0.5\n")
    assert set(params_file.load_params_file(f)) == {"mu", "K"}
    assert read_uncertainty(f).names == ("mu", "K", "i_0")
    assert params_file.read_correlations(f) == {("K", "mu"): 0.5}
    assert params_file.read_params_effects(f) == (["no-load-current"], {"i_0": 0.2})


@pytest.mark.parametrize("kw, words", [
    ({"names": '["mu", "Kk", "i_0"]'}, r"names: 'Kk' is not a parameter of the file; did you mean 'K'"),
    ({"names": '["mu", "mu", "i_0"]'}, "lists 'mu' twice"),
    ({"cov": "[[1e-4, 2e-7, 0.0], [-2e-7, 1e-8, 0.0], [0.0, 0.0, 1e-4]]"}, r"covariance\[0\]\[1\] = 2e-07 but covariance\[1\]\[0\] = -2e-07"),
    ({"cov": "[[1e-4, 2e-6, 0.0], [2e-6, 1e-8, 0.0], [0.0, 0.0, 1e-4]]"}, "not positive semi-definite"),
    ({"cov": "[[nan, 0.0, 0.0], [0.0, 1e-8, 0.0], [0.0, 0.0, 1e-4]]"}, r"covariance\[0\]\[0\] \(mu, mu\) is NaN"),
    ({"cov": "[[-1e-4, 0.0, 0.0], [0.0, 1e-8, 0.0], [0.0, 0.0, 1e-4]]"}, "the variance of mu, is -0.0001: negative"),
    ({"cov": "[[4e-4, 0.0, 0.0], [0.0, 1e-8, 0.0], [0.0, 0.0, 1e-4]]"}, r"variance of mu \(0.0004\) gives a standard error 0.02.*stderr in the file is 0.01.*contradict"),
    ({"rho1": 1.5}, r"rho1 = 1.5 must be within \(-1, 1\)"),
    ({"rho1": 1.0}, r"rho1 = 1 must be within \(-1, 1\)"),
    ({"se_mu": -0.01}, r"\[parameters\] mu has stderr -0.01, negative"),
    ({"se_mu": "nan"}, r"\[parameters\] mu has stderr NaN"),
    ({"extra": "\n[uncertainy]\nx = 1\n"}, r"unknown key 'uncertainy'; did you mean 'uncertainty'"),
    ({"extra": "\n[correlations]\nmu.K = 1.5\n"}, r"\[correlations\] mu.K = 1.5 is outside \[-1, 1\]"),
    ({"extra": "\n[correlations]\nmu.K = nan\n"}, r"\[correlations\] mu.K nan is not a finite number"),
    ({"extra": "\n[correlations]\nmu.KK = 0.2\n"}, r"'KK' is not a parameter of the file; did you mean 'K'"),
    ({"extra": "\n[correlations]\nmu.K = 0.3\nK.mu = 0.4\n"}, "symmetric"),
])
def test_bad_uncertainty_and_correlations_are_refused_naming_the_field(tmp_path, kw, words):
    f = _pfile(tmp_path, **kw)
    with pytest.raises(InputError, match=words) as e:
        params_file.load_params_file(f)
    assert str(e.value).startswith(str(f)) and "\n" not in str(e.value)


def test_correlations_no_distribution_has_are_refused(tmp_path):
    # each pair possible, the three together not: rho(a,b) = rho(b,c) = 0.9, rho(a,c) = -0.9
    f = tmp_path / "c.toml"
    f.write_text('[parameters]\nmu = { value = 0.5, stderr = 0.01 }\nK = { value = 0.003, stderr = 1e-4 }\n'
                 'c_rr = { value = 0.1, stderr = 0.01 }\n[correlations]\nmu.K = 0.9\nK.c_rr = 0.9\nmu.c_rr = -0.9\n')
    with pytest.raises(InputError, match="not positive semi-definite"):
        params_file.load_params_file(f)


@pytest.mark.parametrize("names, values, words", [
    ('["no-load-curent"]', "i_0 = 0.1", r"unknown effect 'no-load-curent'; did you mean 'no-load-current'"),
    ('["no-load-current"]', "i0 = 0.1", r"'i0' is not a parameter of the effects no-load-current; did you mean 'i_0'"),
    ('["viscous"]', 'visc_c = { value = 0.1, unit = "A" }', r"'visc_c' has unit 'A'"),
    ('["viscous"]', "visc_c = { value = 0.1, stderr = -1.0 }", "stderr -1, negative"),
])
def test_effects_are_checked_against_the_library(tmp_path, names, values, words):
    f = tmp_path / "e.toml"
    f.write_text(f"[parameters]\nmu = 0.5\n[effects]\nnames = {names}\n[effects.values]\n{values}\n")
    with pytest.raises(InputError, match=words):
        params_file.read_params_effects(f)
