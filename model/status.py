"""One status type per kind of result.

Every result object of the library carries a ``status`` that is a member of one of these
enums. They are ``StrEnum``: a member equals its string value (``FitStatus.CONVERGED ==
"converged"``) and serialises to it in JSON, so reports and users' scripts that compare with
the strings keep working, while code in the library compares with the members and a typo is
an ``AttributeError`` instead of a silently false comparison.
"""

from __future__ import annotations

from enum import StrEnum


class FitStatus(StrEnum):
    """Outcome of a least-squares fit (``fitting.fit``, ``logfit.fit_logs``)."""

    CONVERGED = "converged"
    MAX_EVALUATIONS = "max-evaluations"
    FAILED = "failed"


class IdentStatus(StrEnum):
    """Whether a fit's free parameters are identified by its data (``FitResult.identification``)."""

    IDENTIFIED = "identified"
    NOT_IDENTIFIED = "not identified"


class SanityStatus(StrEnum):
    """Outcome of one sanity check of a log (``sanity.check_log``)."""

    OK = "ok"
    FLAGGED = "flagged"
    REFUSED = "refused"
    NOT_CHECKED = "not checked"


class SimStatus(StrEnum):
    """Outcome of a closed-loop simulation."""

    OK = "ok"
    DIVERGED = "diverged"


class PlanStatus(StrEnum):
    """Outcome of a route plan."""

    OK = "ok"
    NO_FEASIBLE_ROUTE = "no feasible route"


class ProfileStatus(StrEnum):
    """Outcome of a velocity-profile optimisation.

    Ipopt's verdict, checked by the exact model. A solver failure is reported as ``FAILED``
    with Ipopt's own words in the result's ``message`` (JSON ``status`` stays
    ``"failed: <reason>"`` for compatibility).
    """

    OPTIMAL = "optimal"
    ACCEPTABLE = "acceptable"
    INFEASIBLE = "infeasible"
    FAILED = "failed"
    OK = "ok"
    NO_ROUTE = "no route"
    NOT_PROFILED = "not profiled"


class Verdict(StrEnum):
    """``diagnose``'s verdict on a set of logs."""

    EXPLAINED = "explained"
    UNEXPLAINED = "unexplained"
    INCONCLUSIVE = "inconclusive"


class CoverageStatus(StrEnum):
    """Whether a log or route lies inside the calibration's operating region."""

    COVERED = "covered"
    OUTSIDE = "outside"
    NOT_COVERED = "not covered"


class IntervalStatus(StrEnum):
    """Outcome of a prediction interval."""

    OK = "ok"
    NOT_IDENTIFIED = "not identified"
    TOO_WIDE = "too wide"
    NOT_COVERED = "not covered"
    NO_SAMPLES = "no samples"


class DesignStatus(StrEnum):
    """Outcome of a calibration-experiment design."""

    OK = "ok"
    NOT_IDENTIFIED = "not identified"


class CheckStatus(StrEnum):
    """Outcome of a feasibility check."""

    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"

    @classmethod
    def of(cls, feasible: bool) -> "CheckStatus":
        """The status of a check whose verdict is ``feasible``.

        Parameters
        ----------
        feasible : bool
            Whether every limit holds.

        Returns
        -------
        CheckStatus
        """
        return cls.FEASIBLE if feasible else cls.INFEASIBLE


__all__ = ["FitStatus", "IdentStatus", "SanityStatus", "SimStatus", "PlanStatus", "ProfileStatus", "Verdict", "CoverageStatus", "IntervalStatus", "DesignStatus", "CheckStatus"]
