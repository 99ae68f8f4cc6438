"""Branch and bound over a connection's candidate words: each word's admissible lower bound
from its geometry alone (metres driven, radians an arc turns, radians turned in place, each
at a price no sample of the edge tables undercuts); the word of the least bound is costed
first, then only the words whose bound does not exceed the cheapest feasible cost found.

The answer is the one costing every word gives (``WordCosting.evaluate``): a skipped word
costs more than the one kept, so it could neither win nor tie, and among the words costed
the first of equal costs in the order of ``LocalPlanner.words`` wins, as there. A word's
cost does not depend on the other words costed with it (its samples' sums run in its own
order), so costing a subset gives each word the same cost to the last digit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from .local_costing import WordCosting
from .local_words import BLOCKED_END, Connection, WordTuple

Pose3 = tuple[float, float, float]

#: relative slack of a bound before it prunes (the bound's and the costing's sums round
#: differently, by ~1e-15 relative)
SLACK = 1e-9


@dataclass(frozen=True)
class WordBound:
    """Prices of an admissible lower bound of a word's cost from its geometry.

    Every sample a feasible word drives costs at least ``per_m + per_rad_arc |kappa|`` per
    metre (``kappa`` its curvature [1/m]) and every radian turned in place at least
    ``per_rad_tip``, in the objective's unit.

    Attributes
    ----------
    per_m : float
        Per metre driven [unit/m].
    per_rad_arc : float
        Per radian an arc turns [unit/rad].
    per_rad_tip : float
        Per radian turned in place [unit/rad].
    """

    per_m: float
    per_rad_arc: float
    per_rad_tip: float

    def of(self, word: WordTuple) -> float:
        """The bound of one word.

        Parameters
        ----------
        word : (str, tuple of float, float)
            Types, amounts (length [m] or signed angle [rad]) and radius [m].

        Returns
        -------
        float
            In the objective's unit.
        """
        types, amts, r = word
        metres = arc = tip = 0.0
        for t, a in zip(types, amts):
            if t == "T":
                tip += abs(a)
            else:
                metres += a
                if t not in "Ss":
                    arc += a / r
        return self.per_m * metres + self.per_rad_arc * arc + self.per_rad_tip * tip


def evaluate_pruned(costing: WordCosting, queries: Sequence[tuple[Pose3, Pose3, Sequence[WordTuple]]], bound: WordBound) -> list[Connection]:
    """What ``costing.evaluate(queries)`` gives, costing fewer words.

    Two passes over the batch: each query's word of the least bound (the first of equal
    ones), then the words whose bound is within the cheapest feasible cost of the first
    pass (every word where the first pass found none feasible).

    Parameters
    ----------
    costing : WordCosting
    queries : sequence of (pose, pose, words)
        Start, goal (at least 1e-6 m apart) and candidate words.
    bound : WordBound
        Admissible for ``costing``'s objective and tables.

    Returns
    -------
    list of Connection
        One per query, in order.
    """
    bounds = [[bound.of(w) for w in ws] for _, _, ws in queries]
    lead = [min(range(len(bs)), key=bs.__getitem__) for bs in bounds]
    # an end off the free cells: every word is infeasible, for this reason
    open_end = [costing.tables.free_at(b[0], b[1]) for _, b, _ in queries]
    first = [BLOCKED_END] * len(queries)
    todo = [q for q, ok in enumerate(open_end) if ok]
    for q, c in zip(todo, costing.evaluate([(queries[q][0], queries[q][1], [queries[q][2][lead[q]]]) for q in todo]) if todo else []):
        first[q] = c
    again: list[tuple[int, list[int]]] = []
    for q, ((_, _, ws), bs, i, c) in enumerate(zip(queries, bounds, lead, first)):
        if not open_end[q]:
            continue
        if not c.feasible:  # every word: the reason is the full pass's
            again.append((q, list(range(len(ws)))))
            continue
        top = c.cost * (1.0 + SLACK) + SLACK
        keep = [j for j, b in enumerate(bs) if j != i and b <= top]
        if keep:
            again.append((q, keep))
    out = list(first)
    if not again:
        return out
    second = costing.evaluate([(queries[q][0], queries[q][1], [queries[q][2][j] for j in keep]) for q, keep in again])
    for (q, keep), c in zip(again, second):
        if not first[q].feasible or not c.feasible:
            out[q] = c if not first[q].feasible else first[q]
            continue
        # the first of equal costs in the words' order, as one pass over every word
        ws = queries[q][2]
        w = c.word
        j = next(k for k in keep if ws[k][0] == w.types and tuple(ws[k][1]) == w.amounts and ws[k][2] == w.radius_m)
        if c.cost < first[q].cost or (c.cost == first[q].cost and j < lead[q]):
            out[q] = c
    return out


def word_bound(objective: str, *, energy_line: tuple[float, float] | None, weight_w: float, speed_ub_mps: float, yaw_rate_ub: float) -> WordBound | None:
    """The word bound of an objective, or None where none prunes.

    Parameters
    ----------
    objective : {"energy", "time", "weighted", "length"}
    energy_line : (float, float) or None
        ``(A [J/m], tau [J/rad])``: every feasible driving sample costs at least
        ``A + tau |kappa|`` J per metre and a turn in place ``tau`` J per radian; None
        where no such line holds.
    weight_w : float
        For ``weighted``: the price of one second [J/s].
    speed_ub_mps : float
        No chunk is driven faster [m/s].
    yaw_rate_ub : float
        No turn in place turns faster [rad/s] (``inf``: no bound).

    Returns
    -------
    WordBound or None
    """
    t_m, t_tip = 1.0 / speed_ub_mps, (1.0 / yaw_rate_ub if math.isfinite(yaw_rate_ub) else 0.0)
    if objective == "time":
        return WordBound(t_m, 0.0, t_tip)
    if objective == "energy":
        return None if energy_line is None or max(energy_line) <= 0.0 else WordBound(energy_line[0], energy_line[1], energy_line[1])
    if objective == "weighted" and energy_line is not None and max(energy_line) > 0.0:
        return WordBound(energy_line[0] + weight_w * t_m, energy_line[1], energy_line[1] + weight_w * t_tip)
    return None


__all__ = ["WordBound", "evaluate_pruned", "word_bound", "SLACK"]
