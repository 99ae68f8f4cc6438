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
from skidsteer.model.diagnose import diagnose
from skidsteer.model.effect_api import EffectBase
from skidsteer.model.effects import library, param, parse_effect_specs, rolling_torque
from skidsteer.model.logs import read_log, write_log
from skidsteer.model.programs import random_program
from skidsteer.model.simulate import Ground, Noise, simulate, write_simulated_log

HUSKY_HZ = 1000.0 / 154.0
PAIRS = {
    "grade+viscous": ("grade=1.0,viscous=1.0", {"grade_k": 1.0, "visc_c": 1.0}),
    "drive effects": ("side-no-load-current.i_0l=1.6,side-no-load-current.i_0r=2.5,motoring-only-current=0.6",
                      {"i_0l": 1.6, "i_0r": 2.5, "i_gen": 0.6}),
    "asymmetry+viscous": ("side-asymmetry=0.3,viscous=1.0", {"asym_k": 0.3, "visc_c": 1.0}),
}
NAMES = {"grade_k": "grade", "visc_c": "viscous", "i_0l": "side-no-load-current", "i_0r": "side-no-load-current",
         "i_gen": "motoring-only-current", "asym_k": "side-asymmetry"}


_SIMS: dict = {}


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


def _sim(spec: str, rate: float, duration: float, seed: int, heavy: bool):
    """A closed-loop Husky run on asphalt (cached: the payload cases share theirs)."""
    key = (spec, rate, duration, seed, heavy)
    if key not in _SIMS:
        v = P.vehicle("husky-a200")
        prog = random_program(duration=duration, seed=seed + 3, speed_min=0.2, speed_max=0.8, radius_min=0.4, radius_max=20.0)
        effs, vals = ([UNLISTED[spec][0]], dict(UNLISTED[spec][1])) if spec in UNLISTED else parse_effect_specs([spec] if spec else [], library())
        ground = Ground(ramp_x=0.06) if "grade" in spec else None
        _SIMS[key] = simulate(replace(v, m=v.m + 25.0) if heavy else v, P.terrain("asphalt", vehicle="husky-a200"), prog, effects=effs, values=vals,
                              rate_hz=rate, ground=ground)
    return _SIMS[key]


def _every(sim, rate: float, until_s: float | None = None):
    """The samples of a simulated run nearest to a ``rate`` Hz logger's stamps (up to
    ``until_s``): one run serves both qualities."""
    t = sim.t if until_s is None else sim.t[sim.t <= until_s + 1e-9]
    idx = np.unique(np.searchsorted(sim.t, np.arange(0.0, t[-1] + 1e-9, 1.0 / rate)).clip(0, t.size - 1))
    return replace(sim, **{k: getattr(sim, k)[idx] for k in sim.__dataclass_fields__
                           if isinstance(getattr(sim, k), np.ndarray) and getattr(sim, k).shape == sim.t.shape})


def husky_log(folder, spec: str, quality: str, duration: float, seed: int = 0, payload_at: float | None = None, sim=None):
    """A closed-loop Husky run on asphalt with ``spec`` hidden (a 6 % ramp along x under a
    grade), optionally 25 kg heavier from ``payload_at`` (share of the duration) on, logged
    at ``quality`` (``sim``: that run, already simulated, resampled to the quality's rate)."""
    v = P.vehicle("husky-a200")
    rate = HUSKY_HZ if quality == "husky" else 50.0
    ground = "grade" in spec
    sim = _sim(spec, rate, duration, seed, False) if sim is None else _every(sim, rate, duration)
    if payload_at is not None:
        heavy = _sim(spec, rate, duration, seed, True)
        after = sim.t >= payload_at * duration
        sim = replace(sim, **{k: np.where(after, getattr(heavy, k), getattr(sim, k)) for k in sim.__dataclass_fields__
                              if k != "t" and isinstance(getattr(sim, k), np.ndarray) and getattr(sim, k).shape == sim.t.shape})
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
def test_two_hidden_effects_are_both_found_at_both_qualities(pair, quality, tmp_path):
    spec, truth = PAIRS[pair]
    log = husky_log(tmp_path, spec, quality, 60.0 if quality == "50hz" else 150.0)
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
def test_a_payload_at_any_time_is_flagged_with_its_window(share, quality, tmp_path):
    # (half-way at 50 Hz: tests/model/test_diagnose_data_quality.py)
    log = husky_log(tmp_path, "", quality, DURATION_S, payload_at=share)
    r = diagnose([log], P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200"), library())
    assert r.added == [] and r.status == "unexplained", (share, r.added, r.messages)
    first = r.unexplained["windows"][0]
    assert first["kind"] == "change", (share, r.unexplained["windows"])
    assert first["start_s"] == pytest.approx(share * DURATION_S, abs=4.0), (share, first)
    assert first["end_s"] >= log.t[-1] - 8.0
    p = r.unexplained["periods"][0]
    # the heavier robot draws more than predicted there: predicted - measured < 0
    assert all(s < 0 for s in p["shift"].values())


@pytest.mark.parametrize("quality, duration", [("50hz", 20.0), ("husky", 60.0)])
def test_a_rolling_resistance_linear_in_speed_gets_viscous_and_nothing_else(quality, duration, tmp_path):
    v, t = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    # one 60 s run at 50 Hz for both: its first half at 50 Hz, all of it at the Husky's rate
    log = husky_log(tmp_path, "rolling-linear", quality, duration, sim=_sim("rolling-linear", 50.0, 60.0, 0, False))
    r = diagnose([log], v, t, library())
    assert r.added == ["viscous"], (quality, r.added, r.messages)
    # c = k r^2 c_rr m g / 2, the plant's torque written as a viscous one (2.90 N m s/rad)
    c = UNLISTED["rolling-linear"][1]["crr_v1"] * v.r**2 * t.c_rr * v.m * P.G / 2
    assert r.added_params["visc_c"].value == pytest.approx(c, rel=0.05), (quality, r.added_params["visc_c"], c)
