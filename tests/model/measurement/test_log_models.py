"""Logs with their model (model/measurement/log_models.py): the model a log names, and compare_logs."""

from __future__ import annotations

import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.measurement.log_models import compare_logs, log_models


def test_the_log_names_the_model_unless_it_is_given():
    v, t = log_models({"vehicle": "pioneer3at", "terrain": "asphalt"})
    assert (v.name, t.name) == ("pioneer3at", "asphalt")
    v, t = log_models({"terrain": "asphalt"}, terrain="vinyl")
    assert t.name == "vinyl"
    v, t = log_models({})
    assert (v.name, t.name) == ("pioneer3at", "vinyl")


def test_an_unknown_vehicle_names_the_parameter_that_overrides_it():
    with pytest.raises(InputError) as e:
        log_models({"vehicle": "no-such-robot"}, where="a.csv")
    assert e.value.param == "vehicle" and "a.csv" in str(e.value) and "`vehicle`" in str(e.value)


def test_compare_logs_goes_through_compare_log_once_per_log(simulated_log, monkeypatch):
    import skidsteer.model.measurement.log_models as LM

    a, _, _ = simulated_log("")
    calls = []
    real = LM.compare_log
    monkeypatch.setattr(LM, "compare_log", lambda log, *args, **kw: calls.append(log.path) or real(log, *args, **kw))
    seen = []
    res = compare_logs([a, a], rollout=False, progress=lambda k, name: seen.append((k, name)))
    assert calls == [str(a), str(a)] and seen == [(1, a.name), (2, a.name)]
    d = res.to_dict()
    assert [x["charge_error_pct"] for x in d["logs"]] == [c.charge_error_pct for c in res.results]
    # the same simulator, no hidden effect: the charge is predicted to within a few percent
    assert abs(res.results[0].charge_error_pct) < 5.0


def test_a_charge_window_shorter_than_two_samples_is_refused(simulated_log):
    a, _, _ = simulated_log("")
    with pytest.raises(InputError) as e:
        compare_logs([a], charge_window_s=0.001, rollout=False)
    assert e.value.param == "charge_window_s" and "two samples" in str(e.value)
