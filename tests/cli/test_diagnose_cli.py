"""`skidsteer diagnose`: the JSON contract, plots, a user's own effect end to end, errors."""

from __future__ import annotations

import json

import pytest

from skidsteer.cli import main

USER_EFFECT = '''
from skidsteer.model.effect_api import EffectBase, param

class YawDamping(EffectBase):
    name = "yaw-damping"
    explain = "a moment against the yaw rate (a trailing cable, a caster): the outer side pushes harder in a turn"
    physics = "M_z = -c yaw_rate, shared as dtau_r = -dtau_l = c yaw_rate r / B"
    params = {"c_yaw": param(0.5, "N m s/rad", 0.0, 50.0, "yaw damping coefficient")}
    typical = {"c_yaw": 5.0}

    def torques(self, ctx, values):
        v, t = ctx.vehicle, ctx.terrain
        yaw = v.r * (ctx.omega_r - ctx.omega_l) / (t.alpha * v.B)
        d = values["c_yaw"] * yaw * v.r / v.B
        return -d, d
'''


def test_json_contract(simulated_log, capsys, tmp_path):
    path, _, _ = simulated_log("viscous")
    rc = main(["diagnose", str(path), "--json", "--out", str(tmp_path / "plots")])
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)
    for key in ("baseline", "ranking", "added", "final", "unexplained"):
        assert key in rep
    assert set(rep["baseline"]) == {"i_l", "i_r", "u_l", "u_r"}
    first = rep["ranking"][0]
    assert {"effect", "delta_bic", "fit_after", "params"} <= set(first)
    assert first["effect"] == "viscous" and first["delta_bic"] < 0
    assert rep["added"] == ["viscous"] and rep["unexplained"] is None
    assert rep["final"]["i_l"] > rep["baseline"]["i_l"] + 10
    assert rep["added_params"]["visc_c"]["stderr"] > 0
    assert any(e["rule"] == "standstill" for e in rep["samples"][0]["exclusions"])
    names = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert "diagnose_ranking.png" in names and "diagnose_where.png" in names
    assert any(n.startswith("diagnose_residuals_") for n in names)


def test_text_report(simulated_log, capsys):
    path, _, _ = simulated_log("")
    assert main(["diagnose", str(path)]) == 0
    out = capsys.readouterr().out
    assert "effects added: none" in out
    assert "explains the log(s) to their noise level" in out


def test_user_effect_end_to_end(tmp_path, capsys):
    f = tmp_path / "my_effects.py"
    f.write_text(USER_EFFECT)
    log = tmp_path / "drag.csv"
    assert main(["simulate", "--program", "mixed-short", "--effects-from", str(f), "--effect", "yaw-damping=5",
                 "--noise", "realistic", "--seed", "5", "--out", str(log)]) == 0
    capsys.readouterr()
    assert main(["diagnose", str(log), "--effects-from", str(f), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["ranking"][0]["effect"] == "yaw-damping"
    assert rep["added"] == ["yaw-damping"]
    assert rep["added_params"]["c_yaw"]["value"] == pytest.approx(5.0, rel=0.1)
    assert "yaw-damping" in rep["candidates"]


def test_known_effect_in_the_baseline_is_not_a_candidate(simulated_log, capsys):
    path, _, _ = simulated_log("viscous")
    assert main(["diagnose", str(path), "--effects", "viscous", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["added"] == []
    assert "viscous" not in [c["effect"] for c in rep["ranking"]]
    assert rep["base_params"]["visc_c"]["value"] == pytest.approx(0.25, rel=0.05)


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--free", "bogus"], "--free"),
        (["--candidates", "viscous,nothing"], "--candidates"),
        (["--min-gain", "2"], "--min-gain"),
        (["--vehicle", "no-such-robot"], "unknown vehicle"),
    ],
)
def test_bad_input_exits_2(simulated_log, capsys, extra, match):
    path, _, _ = simulated_log("")
    rc = main(["diagnose", str(path)] + extra)
    err = capsys.readouterr().err
    assert rc == 2 and match in err and len(err.strip().splitlines()) == 1


def test_unknown_vehicle_in_metadata(tmp_path, capsys):
    p = tmp_path / "x.csv"
    p.write_text("# vehicle: robot-x\nt,omega_l,omega_r,i_l,i_r\n0,1,1,1,1\n0.02,1,1,1,1\n")
    assert main(["diagnose", str(p)]) == 2
    assert "--vehicle" in capsys.readouterr().err
