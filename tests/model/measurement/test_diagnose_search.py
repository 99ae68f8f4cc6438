"""diagnose's model search finds combinations and changes in time (issue 24).

* Two effects hidden together are both found, and nothing else, for three pairs at both
  data qualities: 50 Hz with the practice logs' noise, and degraded as the BorealTC logs are
  (6.49 Hz, speeds quantised to 1/127 m/s, unsigned currents with 0.3 A of noise quantised
  to 0.01 A, no commands, voltages or pose; the pitch kept where a grade is hidden).
* The earlier greedy search (one candidate at a time, held-out gate on each step) misses
  the grade + viscous pair on a 60 s Pioneer log: it adds no-load-current and stops.
* A rolling resistance linear in speed (not in the library's form) is represented by the one
  library effect that has its form on flat ground, viscous, with its coefficient, and by
  nothing else (regen-efficiency was once added besides), at both qualities.
* A +25 kg payload put on board at 20 %, 50 % or 80 % of a log is flagged as a change with
  its window at the Husky's quality (and at 50 Hz), and no candidate absorbs it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.measurement.diagnose import diagnose
from skidsteer.model.effect_api import EffectBase
from skidsteer.model.effect_api import param, rolling_torque
from skidsteer.model.effects import library, parse_effect_specs
from skidsteer.model.measurement.logs import read_log, write_log
from skidsteer.model.simulate import Noise, write_simulated_log

HUSKY_HZ = 1000.0 / 154.0  # (the session's runs: ``husky_run`` in tests/model/conftest.py)
PAIRS = {
    "grade+viscous": ("grade=1.0,viscous=1.0", {"grade_k": 1.0, "visc_c": 1.0}),
    "drive effects": ("side-no-load-current.i_0l=1.6,side-no-load-current.i_0r=2.5,motoring-only-current=0.6",
                      {"i_0l": 1.6, "i_0r": 2.5, "i_gen": 0.6}),
    "asymmetry+viscous": ("side-asymmetry=0.3,viscous=1.0", {"asym_k": 0.3, "visc_c": 1.0}),
}
NAMES = {"grade_k": "grade", "visc_c": "viscous", "i_0l": "side-no-load-current", "i_0r": "side-no-load-current",
         "i_gen": "motoring-only-current", "asym_k": "side-asymmetry"}


class RollingLinear(EffectBase):
    """Rolling resistance linear in the wheel's ground speed, ``f_r (1 + k |r omega|)`` per
    side: not in the library's form (``rolling-speed`` grows with its square). On flat
    ground its added torque ``r f_r k r omega`` is a viscous loss of coefficient
    ``c = k r^2 f_r`` exactly."""

    name = "rolling-linear"
    explain = "rolling resistance linear in speed"
    physics = "f_r (1 + k |r omega|) sign(omega) per side"
    params = {"crr_v1": param(0.0, "s/m", 0.0, 50.0, "relative growth of rolling resistance per m/s")}

    def torques(self, ctx, values):
        k, r, tr = values["crr_v1"], ctx.vehicle.r, rolling_torque(ctx)
        return tuple(tr * k * r * np.asarray(w, float) for w in (ctx.omega_l, ctx.omega_r))


# effects hidden in the plant that the library does not have, by name
UNLISTED = {"rolling-linear": (RollingLinear(), {"crr_v1": 2.0})}


def husky_log(run, folder, spec: str, quality: str, duration: float, seed: int = 0, payload_at: float | None = None, until_s: float | None = None):
    """A closed-loop Husky run on asphalt with ``spec`` hidden (a 6 % ramp along x under a
    grade; ``run`` the session's ``husky_run``), optionally 25 kg heavier from ``payload_at``
    (share of the duration) on, logged at ``quality`` (up to ``until_s`` when given)."""
    v = P.vehicle("husky-a200")
    rate = HUSKY_HZ if quality == "husky" else 50.0
    ground = "grade" in spec
    effects = UNLISTED.get(spec)
    effects = None if effects is None else ([effects[0]], dict(effects[1]))
    sim = run(spec, duration, seed, rate=rate, effects=effects)
    if payload_at is not None:
        heavy = run(spec, duration, seed, heavy=True, rate=rate, effects=effects)
        after = sim.t >= payload_at * duration
        sim = replace(sim, **{k: np.where(after, getattr(heavy, k), getattr(sim, k)) for k in sim.__dataclass_fields__
                              if k != "t" and isinstance(getattr(sim, k), np.ndarray) and getattr(sim, k).shape == sim.t.shape})
    if until_s is not None:
        keep = sim.t <= until_s + 1e-9
        sim = replace(sim, **{k: getattr(sim, k)[keep] for k in sim.__dataclass_fields__
                              if isinstance(getattr(sim, k), np.ndarray) and getattr(sim, k).shape == sim.t.shape})
    path = folder / f"{(spec or 'none').replace(',', '+').replace('=', '_')}_{quality}_{payload_at}_{seed}.csv"
    if quality == "husky":
        rng = np.random.default_rng(seed)
        q = 1.0 / 127.0 / v.r
        cols = {"t": sim.t}
        for s in ("l", "r"):
            cols[f"omega_{s}"] = np.round((getattr(sim, f"omega_{s}") + rng.normal(0.0, 0.3 * q, sim.t.size)) / q) * q
            cols[f"i_{s}"] = np.round(np.abs(getattr(sim, f"i_{s}") + rng.normal(0.0, 0.3, sim.t.size)), 2)
        if ground:
            cols["pitch"] = sim.pitch + rng.normal(0.0, 0.002, sim.t.size)
        write_log(path, cols, {"vehicle": "husky-a200", "terrain": "asphalt", "current": "magnitude"})
    else:
        write_simulated_log(path, sim, Noise.realistic(), seed=seed)
    return read_log(path, vehicle=v)


@pytest.mark.parametrize("quality", ["50hz", "husky"])
@pytest.mark.parametrize("pair", list(PAIRS))
def test_two_hidden_effects_are_both_found_at_both_qualities(pair, quality, tmp_path, husky_run):
    spec, truth = PAIRS[pair]
    log = husky_log(husky_run, tmp_path, spec, quality, 60.0 if quality == "50hz" else 150.0)
    r = diagnose([log], P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200"), library())
    assert sorted(r.added) == sorted(set(NAMES[k] for k in truth)), (pair, quality, r.added, r.messages)
    assert r.status == "explained", (pair, quality, r.rms_final)
    for k, x in truth.items():
        assert r.added_params[k].value == pytest.approx(x, rel=0.1, abs=0.02), (pair, quality, k, r.added_params[k])


def test_the_greedy_search_misses_grade_and_viscous_together_and_the_look_ahead_finds_them(simulated_log, pioneer):
    v, t = pioneer
    path, _, _ = simulated_log("grade,viscous")
    log = read_log(path, vehicle=v)
    old = diagnose([log], v, t, library(), search="greedy")
    assert set(old.added) != {"grade", "viscous"}
    new = diagnose([log], v, t, library())
    assert sorted(new.added) == ["grade", "viscous"] and new.status == "explained", (new.added, new.messages)
    assert new.added_params["grade_k"].value == pytest.approx(1.0, rel=0.05)
    assert new.added_params["visc_c"].value == pytest.approx(0.25, rel=0.05)
    pair = [c for rnd in new.rounds for c in rnd if c.added_with]
    assert pair and any("together they do" in m for m in new.messages)


DURATION_S = 150.0


@pytest.mark.parametrize("share, quality", [(0.2, "husky"), (0.5, "husky"), (0.8, "husky"), (0.2, "50hz"), (0.8, "50hz")])
def test_a_payload_at_any_time_is_flagged_with_its_window(share, quality, tmp_path, husky_run):
    # (half-way at 50 Hz: tests/model/measurement/test_diagnose_data_quality.py; the same two runs)
    log = husky_log(husky_run, tmp_path, "", quality, DURATION_S, payload_at=share)
    r = diagnose([log], P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200"), library())
    assert r.added == [] and r.status == "unexplained", (share, r.added, r.messages)
    first = r.unexplained["windows"][0]
    assert first["kind"] == "change", (share, r.unexplained["windows"])
    assert first["start_s"] == pytest.approx(share * DURATION_S, abs=4.0), (share, first)
    assert first["end_s"] >= log.t[-1] - 8.0
    p = r.unexplained["periods"][0]
    # the heavier robot draws more than predicted there: predicted - measured < 0
    assert all(s < 0 for s in p["shift"].values())


@pytest.mark.parametrize("quality, duration", [("50hz", 20.0), ("husky", 60.0)])  # duration: the part logged
def test_a_rolling_resistance_linear_in_speed_gets_viscous_and_nothing_else(quality, duration, tmp_path, husky_run):
    v, t = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    # one 60 s run for both: its first 20 s at 50 Hz, all of it at the Husky's rate
    log = husky_log(husky_run, tmp_path, "rolling-linear", quality, 60.0, until_s=duration)
    r = diagnose([log], v, t, library())
    assert r.added == ["viscous"], (quality, r.added, r.messages)
    # c = k r^2 c_rr m g / 2, the plant's torque written as a viscous one (2.90 N m s/rad)
    c = UNLISTED["rolling-linear"][1]["crr_v1"] * v.r**2 * t.c_rr * v.m * P.G / 2
    assert r.added_params["visc_c"].value == pytest.approx(c, rel=0.05), (quality, r.added_params["visc_c"], c)
