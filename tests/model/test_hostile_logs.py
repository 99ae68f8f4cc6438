"""Hostile logs at the library level (issue 11): the current-sign rule on both sides, the
terrain column, implausible magnitudes, filter windows longer than the log, effects that
return NaN, TOML files that are not TOML, parameter files of another vehicle.

Fixtures are made here: one closed-loop run with left and right turns, straights and
accelerations (the project's simulator, signed currents), rewritten with the hostile change.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model import params_file as PF
from skidsteer.model.errors import InputError
from skidsteer.model.logs import motoring_samples, read_log, require_terrain_column, write_log
from skidsteer.model.signals import DerivativeFilter, require_window_fits, smooth_derivative


PROGRAM = """name = "both-ways"
accel = 1.0
segments = [
  { duration = 4.0, speed = 0.4, radius = inf },
  { duration = 6.0, speed = 0.4, radius = 1.5 },
  { duration = 3.0, speed = 0.3, radius = inf },
  { duration = 6.0, speed = 0.4, radius = -1.5 },
  { duration = 2.0, speed = 0.0, radius = inf },
]
"""


@pytest.fixture(scope="module")
def turns_log(tmp_path_factory):
    """A 21 s run turning left then right, written with the practice logs' noise."""
    from skidsteer.model.programs import program
    from skidsteer.model.simulate import Noise, simulate
    from skidsteer.model.simulate import write_simulated_log as write_sim_log

    d = tmp_path_factory.mktemp("hostile")
    prog = d / "both.toml"
    prog.write_text(PROGRAM)
    res = simulate(P.vehicle("pioneer3at"), P.terrain("vinyl"), program(prog))
    path = d / "turns.csv"
    write_sim_log(path, res, Noise.parse("realistic"), seed=4)
    return path


def _rewrite(src: Path, dst: Path, change) -> Path:
    log = read_log(src)
    cols = {c: np.array(log[c], float) for c in log.columns if c in log.data}
    meta = dict(log.meta)
    change(cols, meta)
    write_log(dst, cols, meta)
    return dst


# --- current sign: both sides --------------------------------------------------------


@pytest.mark.parametrize("sides", [("l",), ("r",), ("l", "r")])
def test_negated_currents_are_flipped_on_exactly_those_sides(turns_log, tmp_path, sides):
    def neg(c, m):
        for s in sides:
            c[f"i_{s}"] = -c[f"i_{s}"]

    orig = read_log(turns_log)
    log = read_log(_rewrite(turns_log, tmp_path / "neg.csv", neg))
    flipped = sorted(r.column for r in log.repairs if r.rule == "current-sign")
    assert flipped == sorted(f"i_{s}" for s in sides)
    for s in ("l", "r"):  # repaired exactly back to the original signs
        np.testing.assert_allclose(log[f"i_{s}"], orig[f"i_{s}"], atol=1e-6)


def test_unmodified_signed_log_is_left_alone(turns_log):
    log = read_log(turns_log)
    assert not [r for r in log.repairs if r.rule == "current-sign" or (r.rule == "note" and r.column in ("i_l", "i_r"))]


def test_motoring_samples_are_motoring_in_the_noise_free_physics(tmp_path):
    """The rule's premise, checked on the model itself: where ``motoring_samples`` says a
    side must push, the simulated (noise-free) torque of that side is in its direction of
    motion, on both sides, in left and right turns."""
    from skidsteer.model.programs import program
    from skidsteer.model.simulate import simulate

    prog = tmp_path / "both.toml"
    prog.write_text(PROGRAM)
    res = simulate(P.vehicle("pioneer3at"), P.terrain("vinyl"), program(prog))
    data = {"omega_l": res.omega_l, "omega_r": res.omega_r}
    for side, w, tau in (("l", res.omega_l, res.tau_l), ("r", res.omega_r, res.tau_r)):
        m = motoring_samples(data, res.t, side)
        assert m.sum() > 50  # each side is outer in one of the turns
        assert np.mean(np.sign(tau[m]) == np.sign(w[m])) > 0.97
    # and the inner side of a turn does brake (why plain turning samples cannot be used)
    inner_l = (np.abs(res.omega_l) < 0.9 * np.abs(res.omega_r)) & (np.abs(res.omega_r) > 1)
    assert np.mean(np.sign(res.tau_l[inner_l]) != np.sign(res.omega_l[inner_l])) > 0.5


@pytest.mark.parametrize("sides", [(), ("l",), ("r",), ("l", "r")])
def test_practice_log_made_outside_the_project(tmp_path, sides, shared_data):
    src = shared_data / "synthetic" / "practice_none.csv"

    def neg(c, m):
        for s in sides:
            c[f"i_{s}"] = -c[f"i_{s}"]

    log = read_log(_rewrite(src, tmp_path / "p.csv", neg))
    assert sorted(r.column for r in log.repairs if r.rule == "current-sign") == sorted(f"i_{s}" for s in sides)


def test_magnitude_logs_are_never_sign_repaired(shared_data):
    files = sorted((shared_data / "borealtc").glob("*/*.csv"))[:6]
    assert files
    for f in files:
        log = read_log(f, vehicle=P.vehicle("husky-a200"))
        assert log.current_magnitude and not [r for r in log.repairs if r.rule == "current-sign"]


# --- magnitudes ----------------------------------------------------------------------


@pytest.mark.parametrize("col,value,match", [("i_l", 1e308, "implausible"), ("i_r", -1e6, "implausible"), ("omega_l", 1e6, "implausible")])
def test_absurd_magnitudes_are_refused(turns_log, tmp_path, col, value, match):
    def big(c, m):
        c[col][len(c[col]) // 2] = value

    f = _rewrite(turns_log, tmp_path / "big.csv", big)
    assert "x" in read_log(turns_log).data  # a pose is logged: the wheel-speed check must still run
    with pytest.raises(InputError, match=match):
        read_log(f, vehicle=P.vehicle("pioneer3at"))


# --- terrain column ------------------------------------------------------------------


def _with_terrain(src: Path, dst: Path, labels) -> Path:
    text = src.read_text().splitlines()
    k = next(i for i, s in enumerate(text) if not s.startswith("#"))
    rows = text[k + 1:]
    labs = labels(len(rows))
    out = text[:k] + [text[k] + ",terrain"] + [r + "," + lab for r, lab in zip(rows, labs)]
    dst.write_text("\n".join(out) + "\n")
    return dst


@pytest.mark.parametrize(
    "labels,match",
    [
        (lambda n: ["ice"] * n, "says 'ice'"),
        (lambda n: ["lava"] * n, "says 'lava'"),
        (lambda n: ["vinyl"] * (n // 2) + ["asphalt"] * (n - n // 2), "changes along the log"),
        (lambda n: ["vinyl"] * (n - 1) + [""], "empty"),
    ],
)
def test_terrain_column_contradicting_the_model_is_refused(turns_log, tmp_path, labels, match):
    log = read_log(_with_terrain(turns_log, tmp_path / "t.csv", labels))
    with pytest.raises(InputError, match=match):
        require_terrain_column(log, "vinyl")


def test_terrain_column_agreeing_with_the_model_is_accepted(turns_log, tmp_path):
    log = read_log(_with_terrain(turns_log, tmp_path / "t.csv", lambda n: ["vinyl"] * n))
    require_terrain_column(log, "vinyl")


# --- filter windows --------------------------------------------------------------------


@pytest.mark.parametrize("window", [30.0, 1e5, 1e9])
def test_window_longer_than_the_log_is_refused_at_once(turns_log, window):
    log = read_log(turns_log)
    with pytest.raises(InputError, match="longer than the longest contiguous stretch"):
        require_window_fits(DerivativeFilter(window_s=window), log.t, log.segments, log.path)
    with pytest.raises(InputError):
        smooth_derivative(log.t, log["omega_l"], log.segments, DerivativeFilter(window_s=window))


def test_wide_window_that_fits_is_exact_and_chunked():
    """A window almost as long as the log (chunked local fits) still differentiates a
    quadratic exactly."""
    t = np.linspace(0.0, 10.0, 1001)
    y = 0.3 * t**2 - t + 2.0
    s = smooth_derivative(t, y, [(0, t.size)], DerivativeFilter(window_s=9.0))
    assert s.valid.all() and s.window == 901
    np.testing.assert_allclose(s.dy, 0.6 * t - 1.0, atol=1e-8)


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
    from skidsteer.model.compare import compare_log
    from skidsteer.model.effects import EffectBase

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


@pytest.mark.parametrize("run", ["asphalt/run_00.csv", "flooring/run_05.csv", "ice/run_02.csv"])
def test_motoring_rule_on_real_wheel_speeds(tmp_path, run, shared_data):
    """On the Husky's real wheel speeds, where ``motoring_samples`` says a side pushes, the
    model's torque (eq 26 from the measured speeds) is in its direction of motion; a signed
    copy of the log (its real magnitudes with the model's torque sign) negated on one side
    is repaired on exactly that side."""
    from skidsteer.model.predict import one_step
    from skidsteer.model.robot import DriveModel

    veh, ter = P.vehicle("husky-a200"), P.terrain(run.split("/")[0], vehicle="husky-a200")
    log = read_log(shared_data / "borealtc" / run, vehicle=veh)
    pred = one_step(log, DriveModel(veh, ter))
    for s in ("l", "r"):
        m = motoring_samples(log.data, log.t, s) & pred.mask
        assert m.sum() >= 20
        tau, w = getattr(pred, f"tau_{s}"), log[f"omega_{s}"]
        assert np.mean(np.sign(tau[m]) == np.sign(w[m])) > 0.97

    def signed(side_negated):
        cols = {c: np.array(log[c], float) for c in ("t", "omega_l", "omega_r")}
        for s in ("l", "r"):
            sign = np.sign(np.nan_to_num(getattr(pred, f"tau_{s}"), nan=1.0))
            cols[f"i_{s}"] = np.abs(log[f"i_{s}"]) * np.where(sign == 0, 1.0, sign) * (-1.0 if s == side_negated else 1.0)
        return read_log(write_log(tmp_path / f"signed_{side_negated}.csv", cols, {"vehicle": "husky-a200"}), vehicle=veh)

    assert not [r for r in signed("").repairs if r.rule == "current-sign"]
    for s in ("l", "r"):
        assert [r.column for r in signed(s).repairs if r.rule == "current-sign"] == [f"i_{s}"]
