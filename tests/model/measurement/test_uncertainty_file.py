"""uncertainty_file: the [uncertainty] table a calibration writes reads back as it was, a file
without one has none, and a table that is not a covariance or a noise model is refused with
one line naming the file and the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.measurement.uncertainty import NoiseModel, Uncertainty
from skidsteer.model.measurement.uncertainty_file import read_uncertainty

SE = {"mu": 0.01, "K": 1e-4}


def _file(tmp_path, unc, parameters=None):
    params = parameters if parameters is not None else "".join(f"{k} = {{ value = 0.5, stderr = {se!r} }}\n" for k, se in SE.items())
    f = tmp_path / "p.toml"
    f.write_text("[parameters]\n" + params + "\n" + (unc.to_toml() if isinstance(unc, Uncertainty) else unc))
    return f


def _unc(**kw):
    rho = 0.4
    cov = np.array([[SE["mu"] ** 2, rho * SE["mu"] * SE["K"]], [rho * SE["mu"] * SE["K"], SE["K"] ** 2]])
    noise = NoiseModel(sigma_a=0.3, rho1=0.2, q_a2s=0.02, run_rel_sd=0.05, n_runs=3)
    return Uncertainty(("mu", "K"), cov, noise, **kw)


def test_the_table_a_calibration_writes_reads_back(tmp_path):
    u = _unc(held={"K": 0.003})
    got = read_uncertainty(_file(tmp_path, u))
    assert got.names == u.names and got.held == {"K": 0.003} and got.not_identified == {}
    np.testing.assert_array_equal(got.cov, u.cov)
    assert got.noise.to_dict().keys() == u.noise.to_dict().keys()
    for k, v in u.noise.to_dict().items():
        assert (math.isnan(v) and math.isnan(got.noise.to_dict()[k])) if isinstance(v, float) and math.isnan(v) else got.noise.to_dict()[k] == v


def test_no_table_no_uncertainty(tmp_path):
    assert read_uncertainty(None) is None
    assert read_uncertainty(_file(tmp_path, "")) is None


def test_an_unidentified_parameter_keeps_its_infinite_variance_and_reason(tmp_path):
    u = _unc(not_identified={"K": "only mu*K is fixed by these logs"})
    cov = u.cov.copy()
    cov[1, 1], cov[0, 1], cov[1, 0] = math.inf, 0.0, 0.0
    u = Uncertainty(u.names, cov, u.noise, u.not_identified)
    got = read_uncertainty(_file(tmp_path, u, "mu = { value = 0.5, stderr = 0.01 }\nK = { value = 0.003 }\n"))
    assert math.isinf(got.cov[1, 1]) and got.not_identified == {"K": "only mu*K is fixed by these logs"}


@pytest.mark.parametrize("table, words", [
    ("[uncertainty]\nnames = [\"mu\", \"K\"]\n", r"\[uncertainty\] is malformed"),
    ("[uncertainty]\nnames = [\"mu\", \"KK\"]\ncovariance = [[1e-4, 0.0], [0.0, 1e-8]]\n"
     "noise = { sigma_a = 0.3, rho1 = 0.2, q_a2s = 0.02, run_rel_sd = 0.05, n_runs = 3 }\n", "names: 'KK' is not a parameter of the file; did you mean 'K'"),
    ("[uncertainty]\nnames = [\"mu\"]\ncovariance = [[1e-4]]\nnoise = { sigma_a = 0.3, rho1 = 0.2, q_a2s = 0.02, run_rel_sd = 0.05, n_runs = -1 }\n",
     "n_runs = -1 must be a whole number >= 0"),
    ("[uncertainty]\nnames = [\"mu\"]\ncovariance = [[1e-4]]\nheld = { K = 0.1 }\n"
     "noise = { sigma_a = 0.3, rho1 = 0.2, q_a2s = 0.02, run_rel_sd = 0.05, n_runs = 3 }\n", "held: 'K' is not one of names"),
    ("[uncertainty]\nnames = [\"mu\"]\ncovariance = [[1e-4]]\nnoise = { sigma_a = 0.3, rho1 = 0.2, q_a2s = 0.02, run_rel_sd = 0.05, n_runs = 3, "
     "sigma = 1 }\n", r"unknown key 'sigma'"),
])
def test_a_table_that_is_not_an_uncertainty_is_refused_naming_the_file(tmp_path, table, words):
    f = _file(tmp_path, table)
    with pytest.raises(InputError, match=words) as e:
        read_uncertainty(f)
    assert str(e.value).startswith(str(f)) and "\n" not in str(e.value)
