"""Array back ends: the physics is written once and evaluated by numpy or built by CasADi.

Every equation of the model takes a ``Backend`` (``NUMPY`` or ``CASADI``) and uses only
the operations below, so the same function evaluates numbers on numpy arrays and builds
symbolic CasADi expressions that the optimiser differentiates. ``backend_of`` picks the
right one from the arguments, so callers rarely pass it.

Broadcasting convention
-----------------------
numpy: operating points have shape ``(N, 1)`` against quadrature nodes of shape ``(M,)``;
``sum_nodes`` reduces the last axis.  CasADi: operating points are scalars (1x1 ``SX``/``MX``)
against nodes as a column ``DM``; ``sum_nodes`` is ``sum1``. Use ``casadi.Function.map`` to
evaluate many points.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np


@dataclass(frozen=True)
class Backend:
    """The operations the model's equations use, for one array library.

    Attributes
    ----------
    name : str
        ``"numpy"`` or ``"casadi"``.
    sin, cos, exp, expm1, sqrt, fabs, sign, atan2, tanh, fmax, fmin : callable
        Elementwise functions (``expm1``: ``exp(x) - 1`` without cancellation for small x).
    where : callable
        ``where(cond, a, b)``, elementwise, both branches evaluated.
    sum_nodes : callable
        Reduce the quadrature-node axis.
    nodes : callable
        Turn a 1-D numpy array of node values into this back end's form.
    points : callable
        Turn operating-point inputs into this back end's form.
    """
    name: str
    sin: Callable
    cos: Callable
    exp: Callable
    expm1: Callable  # exp(x) - 1 without cancellation for small x
    sqrt: Callable
    fabs: Callable
    sign: Callable
    where: Callable  # where(cond, a, b), elementwise, both branches evaluated
    atan2: Callable
    tanh: Callable
    fmax: Callable
    fmin: Callable
    sum_nodes: Callable  # reduce the quadrature-node axis
    nodes: Callable  # turn a 1-D numpy array of node values into this back end's form
    points: Callable  # turn operating-point inputs into this back end's form


def _np_points(x: Any) -> Any:
    return np.asarray(x, dtype=float)[..., None]


NUMPY = Backend(
    name="numpy",
    sin=np.sin,
    cos=np.cos,
    exp=np.exp,
    expm1=np.expm1,
    sqrt=np.sqrt,
    fabs=np.abs,
    sign=np.sign,
    where=np.where,
    atan2=np.arctan2,
    tanh=np.tanh,
    fmax=np.maximum,
    fmin=np.minimum,
    sum_nodes=lambda a: np.sum(a, axis=-1),
    nodes=lambda a: np.asarray(a, dtype=float),
    points=_np_points,
)


def _make_casadi() -> Backend:
    import casadi as ca

    return Backend(
        name="casadi",
        sin=ca.sin,
        cos=ca.cos,
        exp=ca.exp,
        expm1=ca.expm1,
        sqrt=ca.sqrt,
        fabs=ca.fabs,
        sign=ca.sign,
        where=lambda c, a, b: ca.if_else(c, a, b),
        atan2=ca.atan2,
        tanh=ca.tanh,
        fmax=ca.fmax,
        fmin=ca.fmin,
        sum_nodes=lambda a: ca.sum1(a),
        nodes=lambda a: ca.DM(np.asarray(a, dtype=float).reshape(-1, 1)),
        points=lambda x: x,
    )


_CASADI: Backend | None = None


def casadi_backend() -> Backend:
    """The CasADi back end (imported lazily: numpy-only users never load CasADi).

    Returns
    -------
    Backend
    """
    global _CASADI
    if _CASADI is None:
        _CASADI = _make_casadi()
    return _CASADI


def is_symbolic(x: Any) -> bool:
    """Whether ``x`` is a CasADi object (SX, MX, DM or a CasADi expression).

    Parameters
    ----------
    x : object

    Returns
    -------
    bool
    """
    mod = type(x).__module__
    return mod.startswith("casadi")


def backend_of(*args: Any) -> Backend:
    """The CasADi back end if any argument is a CasADi object, else numpy's.

    Parameters
    ----------
    *args : object

    Returns
    -------
    Backend
    """
    return casadi_backend() if any(is_symbolic(a) for a in args) else NUMPY


def sinc(xp: Backend, z: Any) -> Any:
    """``sin(z)/z``, exact 1 at z = 0, no 0/0 (series below ``|z| < 1e-4``).

    Parameters
    ----------
    xp : Backend
    z : array_like or CasADi expression

    Returns
    -------
    like ``z``
    """
    small = xp.fabs(z) < 1e-4
    zs = xp.where(small, 1.0, z)
    return xp.where(small, 1.0 - z * z / 6.0, xp.sin(zs) / zs)


def safe_div(xp: Backend, num: Any, den: Any, fill: float = 0.0) -> Any:
    """``num/den`` where ``den != 0``, else ``fill``; no division by zero is ever evaluated.

    Parameters
    ----------
    xp : Backend
    num, den : array_like or CasADi expression
    fill : float
        The value where ``den == 0``.

    Returns
    -------
    like ``num / den``
    """
    zero = den == 0
    return xp.where(zero, fill, num / xp.where(zero, 1.0, den))

