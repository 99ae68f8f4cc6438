"""Result statuses (``model.status``): members equal the strings the JSON reports carry."""

import json

import pytest

from skidsteer.model import status as S

# the strings users' scripts compare with (README, docs/*.md): a contract
CONTRACT = {
    S.FitStatus: {"converged", "max-evaluations", "failed"},
    S.PlanStatus: {"ok", "no feasible route"},
    S.CheckStatus: {"feasible", "infeasible"},
    S.Verdict: {"explained", "unexplained", "inconclusive"},
    S.CoverageStatus: {"covered", "outside", "not covered"},
    S.ProfileStatus: {"optimal", "acceptable", "infeasible", "failed", "ok", "no route", "not profiled"},
}


@pytest.mark.parametrize("enum", list(CONTRACT))
def test_members_are_the_contract_strings(enum):
    assert {m.value for m in enum} == CONTRACT[enum]
    for m in enum:
        assert m == m.value and json.dumps({"status": m}) == json.dumps({"status": m.value})


def test_every_status_enum_is_a_str_enum_and_exported():
    enums = [getattr(S, n) for n in S.__all__]
    assert all(issubclass(e, str) for e in enums)
    assert set(CONTRACT) <= set(enums)


def test_check_status_of_a_verdict():
    assert S.CheckStatus.of(True) is S.CheckStatus.FEASIBLE
    assert S.CheckStatus.of(False) is S.CheckStatus.INFEASIBLE
