"""skidsteer: energy and time costs for skid-steered wheeled robots.

Sub-packages: ``skidsteer.model`` (the chapter's physics, logs, fits), ``skidsteer.planner``
(OMPL and CasADi adapters, checks), ``skidsteer.scenarios`` (vehicles, terrains, maps as
data files). The public API of both is re-exported here, each name imported on first use
(``import skidsteer`` loads neither NumPy nor OMPL nor CasADi), with ``simulate`` and
``diagnose`` besides::

    import skidsteer as ss

    s = ss.steady_state(ss.vehicle("pioneer3at"), ss.terrain("vinyl"), speed=0.5, radius=2.0)
"""

import os as _os

__version__ = "0.1.0"

# model/, planner/ and scenarios/ are top-level folders of the repository that install as
# skidsteer.model, ... (pyproject's package-dir). A source checkout has no such mapping, and
# the installed copy would shadow it: adding the checkout's root to this package's path is
# what makes `python3 -m skidsteer` and `pytest` in a checkout run the checkout's code.
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if _os.path.isfile(_os.path.join(_root, "model", "__init__.py")) and _os.path.isfile(_os.path.join(_root, "pyproject.toml")):
    __path__.append(_root)  # type: ignore[name-defined]  # noqa: F821

from skidsteer.model import _EXPORTS as _MODEL  # noqa: E402  (after __path__: model/ may be the checkout's)
from skidsteer.model._lazy import lazy_exports  # noqa: E402
from skidsteer.planner import _EXPORTS as _PLANNER  # noqa: E402


def _home(package: str, module: str) -> str:
    """The absolute name of a sub-package table's module (``".steady"`` of ``skidsteer.model``)."""
    return package + module if module.startswith(".") else module


# one table of every public name and the module that defines it: a name is imported from
# its own module, not through the sub-package's table
_EXPORTS = {
    **{k: _home("skidsteer.model", v) for k, v in _MODEL.items()},
    **{k: _home("skidsteer.planner", v) for k, v in _PLANNER.items()},
    "simulate": "skidsteer.model.simulate",
    "diagnose": "skidsteer.model.measurement.diagnose",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
