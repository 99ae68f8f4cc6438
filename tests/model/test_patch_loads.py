"""Front and rear contact patches under uneven loads, against physics.

The chapter's shear-stress integral (eqs 10-19, 22) is evaluated here by adaptive cubature
with a SEPARATE normal pressure on the front and on the rear patch of each side, so a model
that confuses the two patches (the front patch's pressure acting on the rear one) differs
from it as soon as the load is not shared evenly between front and rear. The reference is
written from the printed equations (explicit turning radius R, arctan angles), not from the
project's closed form.

Symmetry: reflecting the vehicle about its lateral axis (y -> -y) turns a forward arc into a
reversing one with the same curvature, and swaps front and rear. So reversing both wheels
AND swapping the front and rear loads of each side must negate both resistance torques.
"""

import numpy as np
import pytest

from skidsteer.model.dynamics import Contact, Loads, patch_area, resistance_torques
from skidsteer.model.kinematics import commanded_wheel_speeds
from skidsteer.model.params import G
from chapter_reference import chapter_patch_friction

# A CG well forward and to the right: the front patches carry 70 % of the weight, the right
# side 60 %; every patch carries a different load.
UNEVEN = Loads(front_left=0.26, rear_left=0.14, front_right=0.40, rear_right=0.20)


def reference_torques(wl, wr, veh, ter, loads):
    """r (F_f + f_r) of each side (eqs 20, 23), F_f by the independent cubature and the
    rolling resistance c_rr x (that side's load) x m g."""
    W, A = veh.m * G, patch_area(veh)
    out = []
    for side, (lf, lr) in ((-1, (loads.front_left, loads.rear_left)), (+1, (loads.front_right, loads.rear_right))):
        F = chapter_patch_friction(wl, wr, side, veh, ter, lf * W / A, lr * W / A)
        w = wr if side > 0 else wl
        out.append(veh.r * (F + ter.c_rr * (lf + lr) * W * np.sign(w)))
    return tuple(out)


@pytest.mark.parametrize("rc", [0.5, 1.0, 4.0])
def test_uneven_front_rear_loads_match_independent_cubature(p3at, vinyl, rc):
    wl, wr = commanded_wheel_speeds(0.3, rc, p3at.r, p3at.B)
    ref_l, ref_r = reference_torques(wl, wr, p3at, vinyl, UNEVEN)
    tl, tr = resistance_torques(np.atleast_1d(wl), np.atleast_1d(wr), p3at, vinyl, contact=Contact(loads=UNEVEN))
    assert float(tl[0]) == pytest.approx(ref_l, rel=2e-3, abs=2e-3)
    assert float(tr[0]) == pytest.approx(ref_r, rel=2e-3, abs=2e-3)


def test_the_reference_separates_the_patches(p3at, vinyl):
    """The test above can fail: at a tight radius, swapping front and rear loads changes the
    reference torques by far more than its tolerance (the front and rear patches' shear
    builds up differently: the rear patch's elements have turned further since entry)."""
    wl, wr = commanded_wheel_speeds(0.3, 1.0, p3at.r, p3at.B)
    swapped = Loads(UNEVEN.rear_left, UNEVEN.front_left, UNEVEN.rear_right, UNEVEN.front_right)
    a = reference_torques(wl, wr, p3at, vinyl, UNEVEN)
    b = reference_torques(wl, wr, p3at, vinyl, swapped)
    for x, y in zip(a, b):
        assert abs(x - y) > 20 * (2e-3 * abs(x) + 2e-3)


def test_even_front_rear_split_is_the_chapters_one_pressure(p3at, vinyl):
    """Limit: with front = rear load on each side the two pressures coincide (the chapter's
    case), and the total torque depends only on each side's total load."""
    wl, wr = commanded_wheel_speeds(0.3, 0.8, p3at.r, p3at.B)
    even_lr = Loads(0.2, 0.2, 0.3, 0.3)
    ref_l, ref_r = reference_torques(wl, wr, p3at, vinyl, even_lr)
    tl, tr = resistance_torques(np.atleast_1d(wl), np.atleast_1d(wr), p3at, vinyl, contact=Contact(loads=even_lr))
    assert float(tl[0]) == pytest.approx(ref_l, rel=2e-3, abs=2e-3)
    assert float(tr[0]) == pytest.approx(ref_r, rel=2e-3, abs=2e-3)


@pytest.mark.parametrize("v,rc", [(0.3, 1.0), (0.5, -0.7), (0.2, 3.0), (0.4, 0.35)])
def test_reversing_with_front_and_rear_swapped_negates_the_torques(p3at, vinyl, v, rc):
    """Reflection y -> -y: drive backwards on the same arc with each side's front and rear
    loads exchanged; every resistance torque changes sign, magnitudes unchanged."""
    wl, wr = commanded_wheel_speeds(v, rc, p3at.r, p3at.B)
    fwd = resistance_torques(np.atleast_1d(wl), np.atleast_1d(wr), p3at, vinyl, contact=Contact(loads=UNEVEN))
    mirrored = Loads(front_left=UNEVEN.rear_left, rear_left=UNEVEN.front_left, front_right=UNEVEN.rear_right, rear_right=UNEVEN.front_right)
    rev = resistance_torques(-np.atleast_1d(wl), -np.atleast_1d(wr), p3at, vinyl, contact=Contact(loads=mirrored))
    for a, b in zip(fwd, rev):
        assert float(b[0]) == pytest.approx(-float(a[0]), rel=1e-9, abs=1e-12)
    # and reversing WITHOUT the swap is not a symmetry under uneven loads (the test can fail)
    plain = resistance_torques(-np.atleast_1d(wl), -np.atleast_1d(wr), p3at, vinyl, contact=Contact(loads=UNEVEN))
    assert max(abs(float(p[0]) + float(a[0])) for p, a in zip(plain, fwd)) > 1e-3


def test_default_loads_are_the_chapters_even_split(p3at, vinyl):
    """Without a load distribution the model is the chapter's: the CG at the centre, a
    quarter of the weight on each patch (the independent cubature with one pressure)."""
    wl, wr = commanded_wheel_speeds(0.3, 0.9, p3at.r, p3at.B)
    ref_l, ref_r = reference_torques(wl, wr, p3at, vinyl, Loads(0.25, 0.25, 0.25, 0.25))
    tl, tr = resistance_torques(np.atleast_1d(wl), np.atleast_1d(wr), p3at, vinyl)
    assert float(tl[0]) == pytest.approx(ref_l, rel=2e-3, abs=2e-3)
    assert float(tr[0]) == pytest.approx(ref_r, rel=2e-3, abs=2e-3)


def test_rolling_resistance_called_alone(p3at):
    """c_rr x (load fraction) x m g cos(pitch), opposing the rotation, zero at rest."""
    from skidsteer.model.dynamics import rolling_resistance

    f = rolling_resistance(np.array([2.0, -1.0, 0.0]), p3at, 0.05)
    assert f == pytest.approx(0.05 * 0.5 * p3at.m * G * np.array([1.0, -1.0, 0.0]))
    assert rolling_resistance(2.0, p3at, 0.05, 0.3, np.cos(0.2)) == pytest.approx(0.05 * 0.3 * p3at.m * G * np.cos(0.2))


def test_a_one_node_quadrature_is_allowed_and_zero_nodes_are_refused():
    """Gauss-Legendre with one node per direction is a valid (midpoint) rule; a rule with no
    node in a direction integrates nothing and is refused."""
    from skidsteer.model.friction import Quadrature

    assert (Quadrature(nx=1, ny=1).nx, Quadrature(nx=1, ny=1).ny) == (1, 1)
    for nx, ny in ((0, 8), (3, 0)):
        with pytest.raises(ValueError):
            Quadrature(nx=nx, ny=ny)


def test_loads_are_frozen():
    """A load split is a value (the style's small frozen dataclasses): the even split shared
    as ``EVEN_LOADS`` cannot be changed behind its users' backs."""
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        Loads().front_left = 0.5
