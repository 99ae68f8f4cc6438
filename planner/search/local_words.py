"""What the local planner returns for two poses: the :class:`Word` a connection drives
(Dubins words, turns in place, words driven backwards) and the :class:`Connection` (its
word, cost, energy, time and chunk speeds, or why none is feasible).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


from .arcs_pieces import Piece

Pose3 = tuple[float, float, float]
#: a candidate word as a plain tuple ``(types, amounts, radius_m)`` (see :class:`Word`)
WordTuple = tuple[str, tuple[float, ...], float]


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-pi, pi): the shorter way round for a turn in place.

    Parameters
    ----------
    a : float
        Angle [rad].

    Returns
    -------
    float
        ``a`` plus a multiple of 2 pi, in [-pi, pi) [rad].
    """
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Word:
    """A local planner word: its pieces' types and amounts at one turning radius.

    ``L``/``R`` arcs and ``S`` straights at ``radius_m``, ``T`` turns in place; lower case
    ``l``/``s``/``r`` driven backwards, the curvature signed in the direction of travel.
    Dubins words are ``LSL`` etc.; ``TST`` is turn-straight-turn; ``TLSR``/``LSRT`` turn in
    place to or from the bearing of the line between the poses and join it with a Dubins
    word; ``lsr`` etc. is a Dubins word driven backwards, ``TsT`` turn-reverse-turn.

    Attributes
    ----------
    types : str
    amounts : tuple of float
        Per piece: length [m] of an arc or a straight, signed angle [rad] (CCW positive) of a
        turn in place.
    radius_m : float
        Turning radius of the arcs [m] (``inf`` for words without arcs).
    """

    types: str
    amounts: tuple[float, ...]
    radius_m: float

    @property
    def length_m(self) -> float:
        """Distance driven [m] (turns in place: 0)."""
        return sum(a for t, a in zip(self.types, self.amounts) if t != "T")

    @property
    def lengths_m(self) -> tuple[float, ...]:
        """Distance driven by each piece [m] (turns in place: 0)."""
        return tuple(0.0 if t == "T" else a for t, a in zip(self.types, self.amounts))

    def pieces(self, start: Pose3) -> list[Piece]:
        """The word's pieces driven from ``start``.

        Parameters
        ----------
        start : (float, float, float)
            Start pose (x [m], y [m], heading [rad]).

        Returns
        -------
        list of Piece
            One piece per arc, straight or turn in place (pieces shorter than 1e-9 left out),
            each starting where the one before ends.
        """
        out = []
        pose = start
        for t, amt in zip(self.types, self.amounts):
            if t == "T":
                if abs(amt) > 1e-9:
                    out.append(Piece(pose, 0.0, 0.0, amt))
                    pose = (pose[0], pose[1], pose[2] + amt)
                continue
            back = t.islower()
            T_ = t.upper()
            kap = 1.0 / self.radius_m if T_ == "L" else -1.0 / self.radius_m if T_ == "R" else 0.0
            p = Piece(pose, kap, amt, reverse=back)
            if amt > 1e-9:
                out.append(p)
            pose = p.end()
        return out


@dataclass(frozen=True)
class Connection:
    """The local planner's answer for one ordered pair of poses.

    Attributes
    ----------
    feasible : bool
    cost : float
        In the objective's unit (J, s, J + W*s, or m); ``inf`` when infeasible.
    energy_j, time_s, length_m : float
        By the fast path [J, s, m].
    word : Word or None
        The cheapest feasible word.
    speeds : tuple of float
        One per chunk [m/s] (a turn in place's: its yaw rate magnitude [rad/s]).
    reason : str
        Why the last candidate failed (infeasible connections).
    """

    feasible: bool
    cost: float
    energy_j: float = math.inf
    time_s: float = math.inf
    length_m: float = math.inf
    word: Word | None = None
    speeds: tuple[float, ...] = ()
    reason: str = ""

    def pieces(self, start: Pose3) -> list[Piece]:
        """The connection's pieces from ``start`` (none when infeasible).

        Parameters
        ----------
        start : (float, float, float)
            The pose the connection starts at (x [m], y [m], heading [rad]).

        Returns
        -------
        list of Piece
        """
        if self.word is None:
            return []
        return self.word.pieces(start)


INFEASIBLE = Connection(False, math.inf, reason="no candidate")

#: why no word reaches an end off the free cells (or crosses one); the connection that says so
BLOCKED_REASON = "blocked by an obstacle or the map edge"
BLOCKED_END = Connection(False, math.inf, reason=BLOCKED_REASON)


__all__ = ["Word", "Connection", "INFEASIBLE", "BLOCKED_REASON", "BLOCKED_END", "wrap_angle"]
