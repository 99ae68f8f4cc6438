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

# In a source checkout the sub-packages are the top-level folders model/, planner/ and
# scenarios/ beside this one (installed, they sit inside this package): let imports find them
# either way, so `python3 -m pytest` in a checkout tests the checkout.
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if _os.path.isfile(_os.path.join(_root, "model", "__init__.py")) and _os.path.isfile(_os.path.join(_root, "pyproject.toml")):
    __path__.append(_root)  # type: ignore[name-defined]  # noqa: F821

from skidsteer.model import _EXPORTS as _MODEL  # noqa: E402  (after __path__: model/ may be the checkout's)
from skidsteer.model._lazy import lazy_exports  # noqa: E402
from skidsteer.planner import _EXPORTS as _PLANNER  # noqa: E402

_EXPORTS = {
    **{k: "skidsteer.model" for k in _MODEL},
    **{k: "skidsteer.planner" for k in _PLANNER},
    "simulate": "skidsteer.model.simulate",
    "diagnose": "skidsteer.model.diagnose",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
