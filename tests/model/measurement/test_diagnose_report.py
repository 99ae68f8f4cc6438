"""diagnose_report: the JSON form and the readable report of a diagnosis say what the result
holds (verdict, effects added with their parameters, where an unexplained failure is), and
a held-out gain above one is not printed as a huge percentage."""

from __future__ import annotations

import math

from skidsteer.model.measurement.diagnose_report import Candidate, DiagnoseResult, gain_text, report_text
from skidsteer.model.measurement.diagnose_where import Bin
from skidsteer.model.parameter import Parameter
from skidsteer.model.status import Verdict


def _result(status, added=(), unexplained=None, messages=()):
    visc = Parameter("visc_c", 0.25, "N m s/rad", min=0.0, max=10.0, vary=True, stderr=0.01, description="viscous loss")
    cands = [Candidate("viscous", -120.0, {"i_l": 91.0}, {"visc_c": visc}, 0.6, "ok", pays="viscous" in added),
             Candidate("grade", -3.0, {"i_l": 80.0}, {}, None, "ok")]
    bins = [Bin("speed", "0 to 0.15 m/s", 400, 2.5, 0.8, True), Bin("speed", ">= 0.45 m/s", 600, 1.0, 0.0, False)]
    return DiagnoseResult(
        status=status, baseline={"i_l": 80.0}, final={"i_l": 91.0}, ranking=cands, rounds=[cands], added=list(added),
        added_params={"visc_c": visc} if added else {}, free=[], sigma={"i_l": 0.05}, rms_baseline=2.4, rms_final=1.05,
        where_baseline=bins, where_final=bins[1:], unexplained=unexplained, base_params={},
        effects_explained={"viscous": {"explain": "a loss proportional to the wheel speed", "physics": "tau = c omega"}},
        messages=list(messages))


def test_the_json_form_holds_the_verdict_the_effects_and_only_the_bins_that_stand_out():
    d = _result(Verdict.EXPLAINED, added=["viscous"]).to_dict()
    assert d["status"] == "explained" and d["added"] == ["viscous"]
    assert d["added_params"]["visc_c"]["value"] == 0.25 and d["added_params"]["visc_c"]["stderr"] == 0.01
    assert [c["effect"] for c in d["ranking"]] == ["viscous", "grade"] and d["ranking"][0]["pays"] is True
    assert [b["bin"] for b in d["where"]["baseline"]] == ["0 to 0.15 m/s"]  # the one that stands out
    assert len(d["where"]["bins_baseline"]) == 2 and d["where"]["final"] == []
    assert d["rms_over_noise"] == {"baseline": 2.4, "final": 1.05}


def test_the_report_names_the_effect_added_its_parameter_and_the_verdict():
    text = report_text(_result(Verdict.EXPLAINED, added=["viscous"], messages=["a note"]), ["run.csv"])
    assert text.startswith("diagnose: 1 log(s): run.csv")
    assert "where the baseline fails:\n  - speed 0 to 0.15 m/s: rms 2.50x noise, over-predicted on average (+0.80x), 400 samples" in text
    assert "viscous" in text and "<- added" in text and "visc_c = 0.25 +- 0.01 N m s/rad" in text
    assert "verdict: with viscous the model explains the log(s) to their noise level" in text
    assert text.endswith("note: a note")


def test_an_unexplained_report_says_where_and_lists_a_change_span_once():
    where = {"text": ["run.csv t = 40.0 to 80.0 s: the residual shifts there"],
             "windows": [{"file": "run.csv", "start_s": 40.0, "end_s": 80.0, "rms": 3.0, "kind": "change"},
                         {"file": "run.csv", "start_s": 50.0, "end_s": 60.0, "rms": 4.0, "kind": "worst 10 s"}]}
    text = report_text(_result(Verdict.UNEXPLAINED, unexplained=where), ["run.csv"])
    assert "verdict: the failure is not explained by any candidate (rms 1.05x noise)" in text
    assert "  - run.csv t = 40.0 to 80.0 s: the residual shifts there" in text
    assert "  - run.csv t = 50.0 to 60.0 s: rms 4.00x noise" in text
    assert "t = 40.0 to 80.0 s: rms" not in text  # the change span is said once, in words
    assert "effects added: none" in text


def test_an_inconclusive_report_does_not_call_the_logs_explained():
    text = report_text(_result(Verdict.INCONCLUSIVE), ["run.csv"])
    assert "verdict: inconclusive" in text and "explains the log(s) to their noise level" not in text


def test_a_held_out_gain_above_one_is_not_a_huge_percentage():
    assert gain_text(0.42) == "42 %"
    assert gain_text(28.59).startswith("> 100 % (ratio 28.6")
    assert gain_text(math.nan) == "nan %"
