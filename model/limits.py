"""Motor and drive limits: per-side power (51 W each on the chapter's robot), voltage,
current and speed, and what is violated by how much."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Iterable

import numpy as np

from .params import Vehicle
from .power import MotorState


@dataclass(frozen=True)
class Violation:
    """One limit exceeded by one motor.

    ``motor`` is ``"left"`` or ``"right"`` (``side`` adds ``inner``/``outer`` in a turn),
    ``quantity`` one of ``power``, ``voltage``, ``current``, ``speed``, ``total-power``;
    ``required`` and ``limit`` in SI units; ``at`` where (time [s], arc length [m], or an
    index), ``None`` for a steady state.
    """

    motor: str
    quantity: str
    required: float
    limit: float
    at: float | None = None
    role: str | None = None  # inner / outer / None (straight)
    unit: str = ""

    @property
    def excess(self) -> float:
        return self.required - self.limit

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


_UNITS = {"power": "W", "voltage": "V", "current": "A", "speed": "rad/s", "total-power": "W"}


def side_margins(state: MotorState, vehicle: Vehicle) -> dict[str, Any]:
    """Required value and limit of each limited quantity of one side (arrays).

    Power limits what the drive supplies (P); a drive that recovers power is also limited in
    what it takes back (-P).
    """
    P = np.asarray(state.P, float)
    req_P = np.abs(P) if vehicle.recover_regen else P
    return {
        "power": (req_P, vehicle.P_max),
        "voltage": (np.abs(np.asarray(state.U, float)), vehicle.U_max),
        "current": (np.abs(np.asarray(state.i, float)), vehicle.i_max),
        "speed": (np.abs(np.asarray(state.omega, float)), vehicle.omega_max),
    }


def check_limits(
    left: MotorState,
    right: MotorState,
    vehicle: Vehicle,
    at: Iterable[float] | None = None,
    roles: tuple[Any, Any] | None = None,
    rtol: float = 1e-9,
    first_only: bool = True,
) -> list[Violation]:
    """Every limit violated by either motor.

    With array states, ``at`` labels the samples (time or arc length); with ``first_only``
    each (motor, quantity) is reported once, at its worst sample.
    """
    out: list[Violation] = []
    at_arr = None if at is None else np.asarray(list(at) if not isinstance(at, np.ndarray) else at, float)
    for motor, st in (("left", left), ("right", right)):
        for q, (req, lim) in side_margins(st, vehicle).items():
            if not math.isfinite(lim):
                continue
            req = np.atleast_1d(req)
            bad = req > lim * (1 + rtol)
            if not bad.any():
                continue
            idx = np.flatnonzero(bad)
            picks = [int(idx[np.argmax(req[idx])])] if first_only else list(map(int, idx))
            for k in picks:
                role = None
                if roles is not None:
                    rr = np.atleast_1d(roles[0 if motor == "left" else 1])
                    role = str(rr[k if rr.size > 1 else 0]) if rr.size else None
                where = None if at_arr is None else float(at_arr[k])
                out.append(Violation(motor, q, float(req[k]), float(lim), where, role, _UNITS[q]))
    # the whole vehicle's limit (102 W on the chapter's robot)
    from .power import total_power

    tot = np.atleast_1d(total_power(np.asarray(left.P, float), np.asarray(right.P, float), vehicle))
    lim = vehicle.total_power_limit
    bad = tot > lim * (1 + rtol) if math.isfinite(lim) else np.zeros(tot.shape, bool)
    for k in ([int(np.argmax(tot))] if first_only else list(map(int, np.flatnonzero(bad)))) if bad.any() else []:
        out.append(Violation("both", "total-power", float(tot[k]), float(lim), None if at_arr is None else float(at_arr[k]), None, "W"))
    return out


def roles_from_speeds(omega_l: Any, omega_r: Any) -> tuple[np.ndarray, np.ndarray]:
    """Inner/outer labels of the left and right motors ("" for straight motion)."""
    wl = np.abs(np.asarray(omega_l, float))
    wr = np.abs(np.asarray(omega_r, float))
    left = np.where(wr > wl, "inner", np.where(wr < wl, "outer", ""))
    right = np.where(wr > wl, "outer", np.where(wr < wl, "inner", ""))
    return left, right


__all__ = ["Violation", "check_limits", "side_margins", "roles_from_speeds"]
