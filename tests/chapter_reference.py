"""Physics references for the tests, written from the chapter's printed equations and
independent of the project's closed forms (one place, imported by the tests that need them;
``tests/`` is on ``sys.path`` through ``tests/conftest.py``)."""

from __future__ import annotations

import math

from scipy.integrate import dblquad

from skidsteer.model.params import G


def chapter_patch_friction(wl, wr, side, veh, ter, p_front, p_rear):
    """Sliding friction F_f [N] of one side, forward tread, by eqs (10)-(19), (22) with the
    front patch at pressure ``p_front`` [Pa] and the rear one at ``p_rear`` [Pa]."""
    r, B, alpha, L, C, b = veh.r, veh.B, ter.alpha, veh.L, veh.C, veh.b
    vy = r * (wl + wr) / 2
    phidot = r * (wr - wl) / (alpha * B)
    R = vy / phidot
    w = wr if side > 0 else wl
    assert w > 0, "the printed equations are for a forward-moving tread"
    off = B / 2 if side > 0 else -B / 2

    def stress(x, y, front):
        rho = R + off + x
        ye = L / 2 if front else -C / 2  # the leading edge of this patch
        phi = (ye - y) * phidot / (r * w)
        jX = rho * (math.cos(phi) - 1) - y * math.sin(phi)  # (14), (17)
        jY = rho * math.sin(phi) - ye + y * math.cos(phi)  # (15), (18)
        j = math.hypot(jX, jY)
        vx_s = -y * phidot  # (11)
        vy_s = rho * phidot - r * w
        gamma = math.pi + math.atan(vy_s / vx_s) if front else math.atan(vy_s / vx_s)  # (12), (16)
        p = p_front if front else p_rear
        return p * ter.mu * (1 - math.exp(-j / ter.K)) * math.sin(math.pi + gamma)

    f = dblquad(lambda x, y: stress(x, y, True), C / 2, L / 2, -b / 2, b / 2, epsabs=1e-9, epsrel=1e-7)[0]
    rr = dblquad(lambda x, y: stress(x, y, False), -L / 2, -C / 2, -b / 2, b / 2, epsabs=1e-9, epsrel=1e-7)[0]
    return f + rr


def straight_power(veh, ter, v, pitch, accel=0.0):
    """Power [W] each side's drive supplies on a straight line, from the chapter directly:
    no sliding friction on a straight line (eq 19 vanishes), rolling resistance
    c_rr m g cos(pitch)/2 per side, gravity m g sin(pitch)/2 per side, inertia m a/2 per side;
    i = tau/(K_T gear eta) (37), P = tau omega/eta + R_e i^2 (39)."""
    force = ter.c_rr * veh.m * G * math.cos(pitch) / 2 + veh.m * G * math.sin(pitch) / 2 + veh.m * accel / 2
    tau = veh.r * force
    i = tau / (veh.K_T * veh.gear * veh.eta)
    return tau * (v / veh.r) / veh.eta + veh.R_e * i * i
