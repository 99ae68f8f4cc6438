"""skidsteer: energy and time costs for skid-steered wheeled robots.

Sub-packages: ``skidsteer.model`` (the chapter's physics), ``skidsteer.planner`` (OMPL and
CasADi adapters), ``skidsteer.scenarios`` (vehicles, terrains, maps as data files).
"""

import os as _os

__version__ = "0.1.0"

# In a source checkout the sub-packages are the top-level folders model/, planner/ and
# scenarios/ beside this one (installed, they sit inside this package): let imports find them
# either way, so `python3 -m pytest` in a checkout tests the checkout.
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if _os.path.isfile(_os.path.join(_root, "model", "__init__.py")) and _os.path.isfile(_os.path.join(_root, "pyproject.toml")):
    __path__.append(_root)  # type: ignore[name-defined]  # noqa: F821
