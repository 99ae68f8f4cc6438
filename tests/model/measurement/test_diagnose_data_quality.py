"""diagnose at a real Husky's data quality gives the verdicts it gives at 50 Hz.

Closed-loop Husky runs on asphalt are simulated with a hidden effect (or none, or a payload
added mid-run: an effect outside the library), and logged two ways: at 50 Hz with the
logger noise of the practice logs (currents, voltages, pose), and degraded as the BorealTC
logs are (6.49 Hz, wheel speeds quantised to 1/127 m/s, unsigned currents quantised to
0.01 A with 0.3 A of noise, no commands, voltage or pose). Both must name the same effect
and nothing more, add nothing to a clean log, and flag the payload as unexplained with the
time window it was on board.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.measurement.diagnose import diagnose
from skidsteer.model.effects import library
from skidsteer.model.measurement.logs import read_log, write_log
from skidsteer.model.simulate import Noise, write_simulated_log

HUSKY_HZ = 1000.0 / 154.0  # the BorealTC logs' rate
DURATION_S = 150.0
PAYLOAD_KG = 25.0
CASES = {
    "clean": ("", {}),
    "motoring-only-current": ("motoring-only-current=0.6", {"i_gen": 0.6}),
    "side-no-load-current": ("side-no-load-current.i_0l=1.6,side-no-load-current.i_0r=2.5", {"i_0l": 1.6, "i_0r": 2.5}),
    "viscous": ("viscous=2.0", {"visc_c": 2.0}),
    "payload": ("", {}),
}


def _degrade(sim, vehicle, rng) -> dict:
    """The BorealTC logger: speeds quantised to 1/127 m/s, |current| to 0.01 A."""
    q = 1.0 / 127.0 / vehicle.r
    cols = {"t": sim.t}
    for s in ("l", "r"):
        w = getattr(sim, f"omega_{s}") + rng.normal(0.0, 0.3 * q, sim.t.size)
        cols[f"omega_{s}"] = np.round(w / q) * q
        cols[f"i_{s}"] = np.round(np.abs(getattr(sim, f"i_{s}") + rng.normal(0.0, 0.3, sim.t.size)), 2)
    return cols


def _run(case: str, quality: str, folder, run, seed: int = 0):
    v, t = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    rate = HUSKY_HZ if quality == "husky" else 50.0
    # the session's runs (tests/model/conftest.py): one per case for both rates, and the
    # clean and heavy ones shared with test_diagnose_search's payloads
    sim = run(CASES[case][0], DURATION_S, seed, rate=rate)
    if case == "payload":
        # the payload goes on board half-way: the plant is the heavier robot from then on
        assert PAYLOAD_KG == 25.0  # husky_run's heavy robot
        heavy = run(CASES[case][0], DURATION_S, seed, heavy=True, rate=rate)
        after = sim.t >= DURATION_S / 2
        fields = {k: np.where(after, getattr(heavy, k), getattr(sim, k)) for k in sim.__dataclass_fields__
                  if k != "t" and isinstance(getattr(sim, k), np.ndarray) and getattr(sim, k).shape == sim.t.shape}
        sim = replace(sim, **fields)
    path = folder / f"{case}_{quality}.csv"
    if quality == "husky":
        write_log(path, _degrade(sim, v, np.random.default_rng(seed)), {"vehicle": "husky-a200", "terrain": "asphalt", "current": "magnitude"})
    else:
        write_simulated_log(path, sim, Noise.realistic(), seed=seed)
    log = read_log(path, vehicle=v)
    return log, diagnose([log], v, t, library())


@pytest.fixture(scope="module")
def verdicts(tmp_path_factory, husky_run):
    folder = tmp_path_factory.mktemp("quality")
    return {(c, q): _run(c, q, folder, husky_run) for c in CASES for q in ("50hz", "husky")}


def test_the_degraded_logs_are_as_poor_as_the_husky_ones(verdicts):
    log, _ = verdicts[("clean", "husky")]
    assert 1.0 / np.median(np.diff(log.t)) == pytest.approx(HUSKY_HZ, rel=0.01)
    assert log.current_magnitude and not log.has("u_l") and not log.has("cmd_v") and not log.has("pitch")
    q = 1.0 / 127.0 / P.vehicle("husky-a200").r
    assert np.allclose(np.asarray(log["omega_l"]) / q, np.round(np.asarray(log["omega_l"]) / q), atol=1e-6)


@pytest.mark.parametrize("case", [c for c in CASES if c not in ("clean", "payload")])
def test_the_hidden_effect_and_nothing_more_at_both_qualities(case, verdicts):
    truth = CASES[case][1]
    for quality in ("50hz", "husky"):
        _, r = verdicts[(case, quality)]
        assert r.status == "explained", (quality, r.status, r.messages)
        assert r.added == [case], (quality, r.added)
        for k, x in truth.items():
            # the poorer log identifies the parameter less well: within 1 % at 50 Hz,
            # within 10 % (and its stderr) at the Husky's quality
            tol = 0.01 if quality == "50hz" else 0.10
            assert r.added_params[k].value == pytest.approx(x, rel=tol), (quality, k)


def test_nothing_is_added_to_a_clean_log_at_either_quality(verdicts):
    for quality in ("50hz", "husky"):
        _, r = verdicts[("clean", quality)]
        assert r.status == "explained" and r.added == [], (quality, r.status, r.added, r.messages)


def test_a_payload_added_mid_run_is_unexplained_with_its_time_window(verdicts):
    for quality in ("50hz", "husky"):
        log, r = verdicts[("payload", quality)]
        assert r.status == "unexplained" and r.added == [], (quality, r.added, r.messages)
        first = r.unexplained["windows"][0]
        assert first["kind"] == "change"
        # on board from half-way to the end (the last seconds are the stop at rest)
        assert first["start_s"] == pytest.approx(DURATION_S / 2, abs=3.0), quality
        assert first["end_s"] >= log.t[-1] - 8.0, quality
        p = r.unexplained["periods"][0]
        assert p["rms"] > 2.0 and p["rms_rest"] < 1.5
        # the heavier robot draws more current than predicted: predicted - measured < 0
        assert all(s < 0 for s in p["shift"].values())
        # whatever a candidate fits on the alternating blocks, it does not hold from one
        # half of the run to the other
        blocked = [c for rnd in r.rounds for c in rnd if c.heldout_gain is not None and c.heldout_gain >= 0.1]
        assert all(any(c.effect in m and "half of a log" in m for m in r.messages) for c in blocked)


def test_the_payload_is_found_when_the_terrain_is_refitted_too(verdicts):
    # refitted mu, K, c_rr make a compromise between the two conditions: neither half is
    # explained, yet the change is located (and confirmed by refitting each side alone)
    v, t = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    for quality in ("50hz", "husky"):
        log, _ = verdicts[("payload", quality)]
        r = diagnose([log], v, t, library(), free=("mu", "K", "c_rr"))
        assert r.status == "unexplained" and r.added == [], (quality, r.added)
        first = r.unexplained["windows"][0]
        assert first["kind"] == "change" and first["start_s"] == pytest.approx(DURATION_S / 2, abs=3.0), (quality, first)


def test_a_missing_effect_present_all_run_is_not_a_change(verdicts):
    # viscous hidden, but not among the candidates: unexplained, and no change span, with
    # the terrain fixed or refitted
    v, t = P.vehicle("husky-a200"), P.terrain("asphalt", vehicle="husky-a200")
    cands = {k: e for k, e in library().items() if k not in ("viscous", "rolling-speed")}
    log, _ = verdicts[("viscous", "husky")]
    for free in ((), ("mu", "K", "c_rr")):
        r = diagnose([log], v, t, cands, free=free)
        assert r.status == "unexplained"
        assert "periods" not in r.unexplained and all(w["kind"] != "change" for w in r.unexplained["windows"]), free


def test_the_motoring_only_report_is_not_taken_for_regen_efficiency(verdicts):
    for quality in ("50hz", "husky"):
        _, r = verdicts[("motoring-only-current", quality)]
        assert r.ranking[0].effect == "motoring-only-current", quality
        assert "regen-efficiency" not in r.added


def test_what_the_poor_log_cannot_reveal_is_said(verdicts):
    _, r = verdicts[("clean", "husky")]
    d = r.detectability
    # no pitch and no voltage logged: a grade and a heating winding leave no trace
    assert not d["grade"]["detectable"] and d["grade"]["expected_chi2"] == pytest.approx(0.0, abs=1e-6)
    assert not d["winding-temperature"]["detectable"]
    assert d["viscous"]["detectable"]
    assert any("could not reveal" in m and "winding-temperature" in m for m in r.messages)
    _, r50 = verdicts[("clean", "50hz")]
    assert r50.detectability["winding-temperature"]["detectable"]
