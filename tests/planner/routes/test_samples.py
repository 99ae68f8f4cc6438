"""Sampled trajectories as users write them: positions rounded to their resolution are
smoothed before they are differentiated (the true power within 5 %, exact samples exactly
as before), headings in degrees told from the data. (Ambiguous or BOM-headed tables: test_check_files.py.)"""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer.model import params as P
from skidsteer.model.errors import InputError
from skidsteer.model.feasibility_trajectory import check_poses
from skidsteer.planner.routes.samples import heading_radians, noise_sigma, quantum, smooth_samples
from skidsteer.planner.checks.check_files import check_file

from pose_tables import circle, write_table

VEH = P.vehicle("pioneer3at")
TER = P.terrain("vinyl")


def _peak(res):
    return max(float(np.max(res.left.P)), float(np.max(res.right.P)))


@pytest.mark.parametrize("R", [0.6, 1.5])
def test_a_circle_rounded_to_1mm_at_100hz_gives_its_true_power(tmp_path, R):
    t, x, y, _ = circle(R, 0.3, 100.0)
    exact = _peak(check_poses(VEH, TER, t, x, y))
    # the steady arc of the same radius: the exact samples' answer is the physics
    from skidsteer.model.steady import steady_state

    st = steady_state(VEH, TER, 0.3, R / TER.alpha)
    assert exact == pytest.approx(max(st.left.P[0], st.right.P[0]), rel=0.01)
    f = write_table(tmp_path / "rounded.csv", {"t": t, "x": x, "y": y}, fmt="{:.3f}")
    fc = check_file(f, VEH, TER)
    assert _peak(fc.result) == pytest.approx(exact, rel=0.05)
    assert any("smoothed" in n and "resolution 0.001 m" in n for n in fc.result.notes)


def test_exact_samples_give_the_exact_answer(tmp_path):
    t, x, y, _ = circle(1.0, 0.3, 100.0, 0.3)
    for a in (x, y):
        sm = smooth_samples(t, a)
        assert not sm.smoothed and sm.values is a
    direct = check_poses(VEH, TER, t, x, y)
    fc = check_file(write_table(tmp_path / "exact.csv", {"t": t, "x": x, "y": y}, fmt="{:.17g}"), VEH, TER)
    np.testing.assert_array_equal(fc.result.right.P, direct.right.P)
    assert not any("smoothed" in n for n in fc.result.notes)


def test_gaussian_noise_is_estimated_and_smoothed():
    rng = np.random.default_rng(4)
    t, x, _, _ = circle(1.0, 0.3, 100.0, 0.5)
    noisy = x + rng.normal(0.0, 0.002, x.size)
    assert noise_sigma(noisy) == pytest.approx(0.002, rel=0.15)
    sm = smooth_samples(t, noisy)
    assert sm.smoothed and quantum(noisy) == 0.0
    # the fit is within the noise of the truth, and its second derivative near the truth's
    assert np.sqrt(np.mean((sm.values - x) ** 2)) < 0.002
    from scipy.interpolate import CubicSpline

    acc = CubicSpline(t, sm.values)(t[200:-200], 2)
    truth = -0.09 * np.sin(0.3 * t[200:-200])
    assert np.max(np.abs(acc - truth)) < 0.05


def test_quantum_finds_the_decimal_resolution():
    assert quantum(np.array([0.001, 0.002, 1.234])) == pytest.approx(1e-3)
    assert quantum(np.array([10.0, 20.0, 30.0])) == 1.0
    assert quantum(np.array([0.1 + 1e-7, 0.3])) == pytest.approx(1e-7)
    assert quantum(np.array([math.pi, math.e])) == 0.0


def test_heading_in_degrees_on_a_circle_is_converted_with_a_note(tmp_path):
    t, x, y, phi = circle(1.2, 0.3, 20.0, 0.6)
    rad = check_file(write_table(tmp_path / "rad.csv", {"t": t, "x": x, "y": y, "heading": phi}), VEH, TER)
    deg = check_file(write_table(tmp_path / "deg.csv", {"t": t, "x": x, "y": y, "heading": np.degrees(phi)}), VEH, TER)
    assert _peak(deg.result) == pytest.approx(_peak(rad.result), rel=1e-6)
    assert deg.feasible == rad.feasible
    assert any("degrees" in n for n in deg.result.notes) and not any("degrees" in n for n in rad.result.notes)


def test_heading_units_told_by_the_course_rate_and_range():
    t, x, y, phi = circle(1.0, 0.3, 10.0, 0.1)  # a small turn: degrees within 2 pi
    h, note = heading_radians(np.degrees(phi), x, y, t)
    assert note and np.allclose(h, phi)
    h, note = heading_radians(phi, x, y, t)
    assert note is None and h is not None and np.array_equal(h, phi)
    # radians unwrapped over several turns: the course says radians
    t3, x3, y3, phi3 = circle(0.5, 0.3, 10.0, 3.0)
    h, note = heading_radians(phi3, x3, y3, t3)
    assert note is None and np.array_equal(h, phi3)
    # a turn in place (no course): 90 in 3 s read as rad would spin at 30 rad/s
    tt = np.linspace(0, 3, 31)
    still = np.zeros_like(tt)
    h, note = heading_radians(np.linspace(0, 90, 31), still, still, tt, yaw_rate_max=2.0)
    assert "beyond the vehicle's" in note and h[-1] == pytest.approx(math.pi / 2)
    # beyond 360 with nothing to tell: refused, naming the file
    with pytest.raises(InputError, match=r"spin\.csv: column 'heading' reaches 900"):
        heading_radians(np.linspace(0, 900, 31), still, still, np.linspace(0, 3000, 31), yaw_rate_max=2.0, source="spin.csv")


def test_profile_waypoints_with_headings_in_degrees(tmp_path):
    from skidsteer.planner.routes.ground_path_files import load_path

    _, x, y, phi = circle(2.0, 1.0, 2.0, 0.25)
    rad = load_path(write_table(tmp_path / "w_rad.csv", {"x": x, "y": y, "heading": phi}))
    deg = load_path(write_table(tmp_path / "w_deg.csv", {"x": x, "y": y, "heading": np.degrees(phi)}))
    assert deg.length == pytest.approx(rad.length, rel=1e-9)
    assert any("degrees" in n for n in deg.notes)


def test_a_heading_with_a_frame_offset_on_a_straight_is_not_taken_for_degrees():
    # a straight line with a radian heading 0.5 off the course (another frame): nothing
    # says degrees; and the same offset on a turn is still radians
    t = np.linspace(0, 10, 101)
    h, note = heading_radians(np.full(t.size, 0.5), 0.3 * t, np.zeros_like(t), t, yaw_rate_max=2.0)
    assert note is None and np.all(h == 0.5)
    t, x, y, phi = circle(1.0, 0.3, 10.0, 0.5)
    h, note = heading_radians(phi + 0.5, x, y, t, yaw_rate_max=2.0)
    assert note is None
    h, note = heading_radians(np.degrees(phi + 0.5), x, y, t, yaw_rate_max=2.0)
    assert note and np.allclose(h, phi + 0.5)


def test_rounded_positions_and_a_heading_in_rounded_degrees_give_the_steady_power(tmp_path):
    """A heading written in degrees to 0.01 keeps its resolution when converted (0.01 deg in
    rad), so it is smoothed as much as its rounding needs."""
    from skidsteer.model.steady import steady_state

    R, v = 1.0, 0.3
    t, x, y, phi = circle(R, v, 100.0, 0.5)
    st = steady_state(VEH, TER, v, R / TER.alpha)
    truth = max(st.left.P[0], st.right.P[0])
    cols = {"t": t, "x": np.round(x, 3), "y": np.round(y, 3), "heading": np.round(np.degrees(phi), 2)}
    fc = check_file(write_table(tmp_path / "both.csv", cols, fmt="{:.12g}"), VEH, TER)
    assert _peak(fc.result) == pytest.approx(truth, rel=0.02)
    assert any("degrees" in n for n in fc.result.notes) and any(n.startswith("heading smoothed") for n in fc.result.notes)


def test_positions_on_an_encoder_lattice_are_smoothed_to_its_step(tmp_path):
    """Positions quantised to a tick that is no decimal (0.7 mm) are found on their lattice."""
    tick = 7.0e-4
    t, x, y, _ = circle(1.0, 0.3, 100.0, 1.0)
    exact = _peak(check_poses(VEH, TER, t, x, y))
    xq, yq = np.round(x / tick) * tick, np.round(y / tick) * tick
    assert quantum(xq) == pytest.approx(tick, rel=1e-6)
    fc = check_file(write_table(tmp_path / "ticks.csv", {"t": t, "x": xq, "y": yq}, fmt="{:.17g}"), VEH, TER)
    assert _peak(fc.result) == pytest.approx(exact, rel=0.05)
