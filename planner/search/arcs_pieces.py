"""Curvature pieces and their samples: straight and circular pieces of known signed
curvature (or a turn in place), and their midpoint (or end-point) samples along the length,
grouped into the chunks a route plans at one speed.

A piece's curvature is *geometric*: the path the vehicle's centre follows on the ground
(``arcs`` commands the wheels ``alpha`` times it). Sampling is vectorised: it runs inside
OMPL's callbacks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from skidsteer.model.kinematics import arc_pose

from .dubins import propagate

DEFAULT_DS_M = 0.2  # sample spacing along pieces inside the planner [m] (the report uses 0.05)
DEFAULT_CHUNK_M = 1.0  # longest stretch planned at one speed [m]


@dataclass(frozen=True)
class Piece:
    """A constant-curvature piece, or a turn in place.

    Attributes
    ----------
    start : (float, float, float)
        Start pose: x [m], y [m], heading [rad].
    curvature : float
        Signed geometric curvature [1/m] (left positive, 0 straight).
    length_m : float
        Length [m] (0 for a turn in place).
    angle_rad : float
        A turn in place's signed angle [rad] (CCW positive; ``length_m == 0``,
        ``curvature == 0``).
    reverse : bool
        Driven backwards (negative speed): the centre follows the curve of ``curvature``
        (signed in the direction of travel) with the vehicle's heading opposite to it.
    """

    start: tuple[float, float, float]
    curvature: float
    length_m: float
    angle_rad: float = 0.0
    reverse: bool = False

    @property
    def travel_start(self) -> tuple[float, float, float]:
        """Start pose in the direction of travel (heading + pi when reversing)."""
        x, y, h = self.start
        return (x, y, h + math.pi) if self.reverse else self.start

    @property
    def turn_in_place(self) -> bool:
        """Whether the piece is a turn in place (no length, a non-zero angle)."""
        return self.length_m == 0.0 and self.angle_rad != 0.0

    @property
    def kind(self) -> str:
        """``"straight"``, ``"arc"`` or ``"turn-in-place"`` (the segment JSON's ``kind``)."""
        return "turn-in-place" if self.turn_in_place else "straight" if self.curvature == 0 else "arc"

    @property
    def radius_m(self) -> float:
        """Signed geometric radius [m] (``inf`` straight, 0 for a turn in place)."""
        if self.turn_in_place:
            return 0.0
        return math.inf if self.curvature == 0 else 1.0 / self.curvature

    def end(self) -> tuple[float, float, float]:
        """End pose in the vehicle's frame: (x [m], y [m], heading [rad]).

        Returns
        -------
        tuple of 3 float
        """
        x, y, h = propagate(self.travel_start, self.curvature, self.length_m)
        return x, y, h + self.angle_rad - (math.pi if self.reverse else 0.0)


@dataclass
class Samples:
    """Midpoint samples of pieces.

    Attributes
    ----------
    x, y, heading : ndarray (N,)
        Position [m] and vehicle heading [rad].
    curvature : ndarray (N,)
        Geometric curvature [1/m].
    ds : ndarray (N,)
        Length each sample stands for [m].
    s : ndarray (N,)
        Arc length of the sample from the start of the first piece [m].
    piece : ndarray of int (N,)
        Index of the piece.
    chunk_starts : ndarray of int
        Index of the first sample of each chunk.
    chunk_piece : ndarray of int
        Piece of each chunk.
    end_x, end_y : ndarray (pieces,)
        Piece end points [m].
    dpsi : ndarray (N,)
        Turn-in-place angle per sample [rad] (0 moving).
    reverse : ndarray of bool (N,)
        Driven backwards.
    """

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray  # geometric [1/m]
    ds: np.ndarray  # length each sample stands for [m]
    s: np.ndarray  # arc length of the sample from the start of the first piece [m]
    piece: np.ndarray  # index of the piece
    chunk_starts: np.ndarray  # index of the first sample of each chunk
    chunk_piece: np.ndarray  # piece of each chunk
    end_x: np.ndarray = field(default_factory=lambda: np.zeros(0))  # piece end points
    end_y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    dpsi: np.ndarray = field(default_factory=lambda: np.zeros(0))  # turn-in-place angle per sample [rad] (0 moving)
    reverse: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))  # driven backwards


#: largest heading step between the samples of a turn in place [rad] (its grade along the
#: heading changes as it turns)
TURN_DPSI_RAD = 0.1


def sample_pieces(pieces: Sequence[Piece], ds: float = DEFAULT_DS_M, chunk_m: float = DEFAULT_CHUNK_M, dpsi: float = TURN_DPSI_RAD, *,
                  wheel_offset_m: float = 0.0, endpoints: bool = False) -> Samples:
    """Sample pieces at the midpoints of equal sub-intervals no longer than ``ds``.

    A turn in place is sampled every ``dpsi`` of heading (``ds = 0``). Consecutive samples of
    one piece are grouped into chunks no longer than ``chunk_m`` (a turn in place is one
    chunk: one yaw rate). Vectorised: this runs inside OMPL callbacks.

    Parameters
    ----------
    pieces : sequence of Piece
    ds : float
        Largest sample spacing [m]: of the centre, or of the outer wheel's travel when
        ``wheel_offset_m`` is given.
    chunk_m : float
        Longest chunk [m].
    dpsi : float
        Largest heading step of a turn in place [rad].
    wheel_offset_m : float
        Distance of the outer wheel from the centre line, in the sense of its travel
        ``L (1 + |kappa| wheel_offset_m)`` on an arc [m] (0: space the centre's travel).
    endpoints : bool
        Sample both ends of every sub-interval (``n + 1`` points a piece, the piece's ends
        included; ``ds`` then holds trapezoid weights) instead of the midpoints: for
        verification, where a limit at a piece's end must not fall between samples.

    Returns
    -------
    Samples
    """
    P = len(pieces)
    x0 = np.fromiter((p.start[0] for p in pieces), float, P)
    y0 = np.fromiter((p.start[1] for p in pieces), float, P)
    rev = np.fromiter((p.reverse for p in pieces), bool, P)
    # geometry in the direction of travel; the heading of the samples is the vehicle's
    h0 = np.fromiter((p.travel_start[2] for p in pieces), float, P)
    kap = np.fromiter((p.curvature for p in pieces), float, P)
    L = np.fromiter((p.length_m for p in pieces), float, P)
    ang = np.fromiter((p.angle_rad if p.turn_in_place else 0.0 for p in pieces), float, P)
    tip = ang != 0.0
    travel = L * (1.0 + np.abs(kap) * wheel_offset_m)
    n = np.where(tip, np.maximum(1, np.ceil(np.abs(ang) / dpsi - 1e-9)), np.maximum(1, np.ceil(travel / ds - 1e-9))).astype(np.intp)
    nc = np.where(tip, 1, np.minimum(np.maximum(1, np.ceil(L / chunk_m - 1e-9)).astype(np.intp), n))
    m = n + 1 if endpoints else n  # points a piece
    offsets = np.concatenate([[0], np.cumsum(m)[:-1]])
    pid = np.repeat(np.arange(P), m)
    idx = np.arange(int(m.sum())) - offsets[pid]
    h = (L / n)[pid]
    u = idx.astype(float) if endpoints else idx + 0.5  # position in steps from the piece's start
    loc = u * h
    k = kap[pid]
    dps = (ang / n)[pid]
    x, y, hh = arc_pose(x0[pid], y0[pid], h0[pid], loc, k * loc + u * dps)
    s = (np.concatenate([[0.0], np.cumsum(L)[:-1]]))[pid] + loc
    w = h
    if endpoints:  # trapezoid weights: the piece's two ends stand for half a step each
        w = np.where((idx == 0) | (idx == n[pid]), 0.5 * h, h)
    # chunk of each sample within its piece: equal shares of the piece's samples
    # geometric chunk boundaries (k L/nc), so any sampling assigns a point to the same chunk
    cidx = np.minimum((loc / np.where(tip | (L <= 0), 1.0, L / nc)[pid]).astype(np.intp), nc[pid] - 1)
    key = np.concatenate([[-1], pid * (int(nc.max()) + 1) + cidx])
    starts = np.flatnonzero(np.diff(key) != 0)
    ex, ey, _ = arc_pose(x0, y0, h0, L, kap * L)
    return Samples(x, y, hh - np.where(rev[pid], math.pi, 0.0), k, w, s, pid, starts.astype(np.intp), pid[starts], ex, ey, dps, rev[pid])



__all__ = ["Piece", "Samples", "sample_pieces", "DEFAULT_DS_M", "DEFAULT_CHUNK_M", "TURN_DPSI_RAD"]
