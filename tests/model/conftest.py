import numpy as np
import pytest

from skidsteer.model import terrain, vehicle


@pytest.fixture(scope="session")
def p3at():
    return vehicle("pioneer3at")


@pytest.fixture(scope="session")
def vinyl():
    return terrain("vinyl")


def _exact_log(tmp_path, *, rate=50.0, duration=20.0, extra_torque=None, magnitude=False, stop=False, name="exact.csv"):
    """A log whose currents are the chapter's inverse dynamics evaluated exactly (full
    quadrature, analytic derivatives) on smooth wheel speeds: arcs of changing curvature."""
    from skidsteer.model import dynamics as D
    from skidsteer.model.measurement.logs import read_log, write_log

    V, T = vehicle("pioneer3at"), terrain("vinyl")
    t = np.arange(0.0, duration, 1.0 / rate)
    wl = 3.0 + 1.5 * np.sin(2 * np.pi * t / 7.0)
    wr = 3.0 + 1.5 * np.sin(2 * np.pi * t / 5.0 + 1.0)
    dwl = 1.5 * 2 * np.pi / 7.0 * np.cos(2 * np.pi * t / 7.0)
    dwr = 1.5 * 2 * np.pi / 5.0 * np.cos(2 * np.pi * t / 5.0 + 1.0)
    if stop:  # a 2 s stop in the middle
        s = (t > 8.0) & (t < 10.0)
        wl, wr, dwl, dwr = (np.where(s, 0.0, a) for a in (wl, wr, dwl, dwr))
    tl, tr = D.inverse_dynamics(wl, wr, dwl, dwr, V, T)
    if extra_torque is not None:
        tl, tr = tl + extra_torque * wl, tr + extra_torque * wr
    il, ir = tl / V.motor_constant, tr / V.motor_constant
    ke = V.K_T * V.gear
    ul, ur = ke * wl + V.R_e * il, ke * wr + V.R_e * ir
    cols = {"t": t, "omega_l": wl, "omega_r": wr, "i_l": np.abs(il) if magnitude else il, "i_r": np.abs(ir) if magnitude else ir}
    if not magnitude:
        cols |= {"u_l": ul, "u_r": ur}
    meta = {"vehicle": "pioneer3at", "terrain": "vinyl"} | ({"current": "magnitude"} if magnitude else {})
    return read_log(write_log(tmp_path / name, cols, meta))


@pytest.fixture(scope="session")
def exact_log():
    """``exact_log(tmp_path, rate=50, duration=20, extra_torque=None, magnitude=False,
    stop=False, name="exact.csv")``: a pioneer3at log on vinyl whose currents are the
    chapter's inverse dynamics evaluated exactly (shared by the predict and compare tests)."""
    return _exact_log


HUSKY_HZ = 1000.0 / 154.0  # the BorealTC logs' rate
# 2 ms: 50 Hz (every 10th sample) and the Husky's 154 ms (every 77th) are both its samples,
# and the simulator only samples its 1 ms integration (model.simulate), so one run at this
# rate is, sample for sample, the run at either
BASE_HZ = 500.0


@pytest.fixture(scope="session")
def husky_run():
    """``husky_run(spec="", duration=150.0, seed=0, heavy=False, rate=50.0, effects=None)``:
    a closed-loop Husky A200 run on asphalt (random circles and straights, program seed
    ``seed + 3``) with the effects of ``spec`` in the plant (``effects=(list, values)`` for
    ones the library does not have, ``spec`` then only names them), on a 6 % ramp along x
    when ``spec`` names a grade, 25 kg heavier with ``heavy``; sampled at ``rate`` (50 Hz or
    the Husky's ``HUSKY_HZ``). Simulated once per session at ``BASE_HZ`` for every module
    and both rates."""
    from dataclasses import replace

    from skidsteer.model import params as P
    from skidsteer.model.effects import library, parse_effect_specs
    from skidsteer.model.programs import random_program
    from skidsteer.model.simulate import Ground, simulate

    cache: dict = {}

    def run(spec: str = "", duration: float = 150.0, seed: int = 0, heavy: bool = False, rate: float = 50.0, effects=None):
        key = (spec, duration, seed, heavy)
        if key not in cache:
            v = P.vehicle("husky-a200")
            prog = random_program(duration=duration, seed=seed + 3, speed_min=0.2, speed_max=0.8, radius_min=0.4, radius_max=20.0)
            effs, vals = effects if effects is not None else parse_effect_specs([spec] if spec else [], library())
            cache[key] = simulate(replace(v, m=v.m + 25.0) if heavy else v, P.terrain("asphalt", vehicle="husky-a200"), prog,
                                  effects=effs, values=vals, rate_hz=BASE_HZ, ground=Ground(ramp_x=0.06) if "grade" in spec else None)
        sim = cache[key]
        step = int(round(BASE_HZ / rate))
        assert abs(step * rate - BASE_HZ) < 1e-6 * BASE_HZ, rate
        return replace(sim, **{k: getattr(sim, k)[::step] for k in sim.__dataclass_fields__
                               if isinstance(getattr(sim, k), np.ndarray) and getattr(sim, k).shape == sim.t.shape})

    return run


TURNS_PROGRAM = """name = "both-ways"
accel = 1.0
segments = [
  { duration = 4.0, speed = 0.4, radius = inf },
  { duration = 6.0, speed = 0.4, radius = 1.5 },
  { duration = 3.0, speed = 0.3, radius = inf },
  { duration = 6.0, speed = 0.4, radius = -1.5 },
  { duration = 2.0, speed = 0.0, radius = inf },
]
"""


@pytest.fixture(scope="session")
def turns_sim(tmp_path_factory):
    """A 21 s closed-loop run of the pioneer3at on vinyl turning left then right (between
    straights and accelerations), noise free, signed currents."""
    from skidsteer.model import params as P
    from skidsteer.model.programs import program
    from skidsteer.model.simulate import simulate

    prog = tmp_path_factory.mktemp("turns") / "both.toml"
    prog.write_text(TURNS_PROGRAM)
    return simulate(P.vehicle("pioneer3at"), P.terrain("vinyl"), program(prog))


@pytest.fixture(scope="session")
def turns_log(turns_sim, tmp_path_factory):
    """``turns_sim`` written as a log with the practice logs' noise."""
    from skidsteer.model.simulate import Noise, write_simulated_log

    path = tmp_path_factory.mktemp("hostile") / "turns.csv"
    write_simulated_log(path, turns_sim, Noise.parse("realistic"), seed=4)
    return path
