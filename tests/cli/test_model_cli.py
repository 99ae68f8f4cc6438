"""The command line as a user meets it: contracts of `reproduce` and `steady`, bad input."""

import json
import math
import subprocess
import sys

import pytest

from skidsteer.cli import main


def run(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as e:  # argparse's own usage errors
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def test_reproduce_json_contract(capsys, tmp_path):
    code, out, err = run(capsys, "reproduce", "--json", "--out", str(tmp_path))
    assert code == 0
    d = json.loads(out)
    lo, hi = d["inner_transition_radii_m"]
    assert 0.5 < lo < hi < 50
    assert set(d["outer_power_large_radius_w"]) == {"exponential", "coulomb"}
    arc = d["arc_0p7_1p2"]
    assert {"outer_w", "inner_w", "total_w", "limit_w", "feasible"} <= set(arc)
    assert arc["feasible"] is False and arc["outer_w"] > arc["limit_w"] == 51.0 and arc["total_w"] < 102.0
    # every figure the issue names was written
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    for fig in ("fig04", "fig06", "fig07", "fig08", "fig09", "fig10", "fig11", "fig12", "fig17"):
        assert any(n.startswith(fig) for n in names), fig
    # closed loop (Fig. 18): the outer wheel falls short of its command at its 51 W limit
    cl = d["fig18_closed_loop"]
    assert cl["outer_settled_rad_s"] < 0.98 * cl["outer_commanded_rad_s"]
    assert cl["outer_power_w"] == pytest.approx(51.0, rel=1e-3) and cl["outer_power_limited_fraction"] == 1.0
    assert cl["inner_settled_rad_s"] == pytest.approx(cl["inner_commanded_rad_s"], rel=1e-3)
    assert any(n.startswith("fig18") for n in names)
    # and the report says which published number it misses, and why
    assert d["unmet"] == ["log10_r_lower"] and d["notes"]


def test_reproduce_text(capsys, tmp_path):
    code, out, _ = run(capsys, "reproduce", "--out", str(tmp_path))
    assert code == 0 and "INFEASIBLE" in out and "r_upper" in out


def test_steady_json_contract(capsys):
    code, out, _ = run(capsys, "steady", "--speed", "0.7", "--radius", "1.2,-1.2,inf", "--json")
    assert code == 0
    d = json.loads(out)
    for k in ("m", "I", "B", "b", "r", "L", "C", "R_e", "K_T", "gear", "eta", "mu", "K", "c_rr", "alpha", "P_max"):
        assert isinstance(d["parameters"][k], float), k
    ccw, cw, straight = d["points"]
    for k in ("radius_m", "omega_l", "omega_r", "tau_l", "tau_r", "i_l", "i_r", "P_l", "P_r", "P_total"):
        assert k in ccw
    assert straight["radius_m"] == "inf" and straight["omega_l"] == straight["omega_r"]
    # mirror: CW is CCW with sides swapped
    assert cw["P_l"] == pytest.approx(ccw["P_r"]) and cw["tau_r"] == pytest.approx(ccw["tau_l"])
    assert ccw["P_total"] == pytest.approx(max(ccw["P_l"], 0) + max(ccw["P_r"], 0))
    assert not ccw["feasible"] and any(v["motor"] == "right" and v["quantity"] == "power" for v in ccw["violations"])


def test_steady_coulomb_flag(capsys):
    _, a, _ = run(capsys, "steady", "--speed", "0.2", "--radius", "10,1000", "--friction", "coulomb", "--json")
    pts = json.loads(a)["points"]
    assert pts[0]["tau_r"] == pytest.approx(pts[1]["tau_r"], rel=1e-9)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["steady", "--speed", "nan", "--radius", "1"], "--speed"),
        (["steady", "--speed", "0.5", "--radius", "1,abc"], "'abc'"),
        (["steady", "--vehicle", "tank", "--speed", "0.5", "--radius", "1"], "unknown vehicle 'tank'"),
        (["steady", "--terrain", "lava", "--speed", "0.5", "--radius", "1"], "unknown terrain 'lava'"),
        (["steady", "--speed", "0.5", "--radius", "1", "--friction", "viscous"], "invalid choice"),
        (["steady", "--speed", "0.5"], "--radius"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_negative_mass_file_through_the_installed_command(tmp_path):
    from skidsteer.model import params as P

    src = P.resolve("vehicles", "pioneer3at").read_text().replace("value = 27.0", "value = -27.0")
    f = tmp_path / "bad.toml"
    f.write_text(src)
    p = subprocess.run([sys.executable, "-m", "skidsteer.cli", "steady", "--vehicle", str(f), "--speed", "0.5", "--radius", "2"], capture_output=True, text=True)
    assert p.returncode == 2
    assert "m = -27.0" in p.stderr and str(f) in p.stderr and "Traceback" not in p.stderr
