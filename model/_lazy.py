"""Lazy re-exports for the packages' public API (PEP 562 module ``__getattr__``).

``import skidsteer`` must stay cheap (no NumPy, SciPy, CasADi or OMPL until a name that needs
them is used), while ``skidsteer.steady_state`` and ``from skidsteer.planner import
load_map`` work as if the packages imported everything.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable, Mapping


def lazy_exports(package: str, table: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A module ``__getattr__`` and ``__dir__`` that import each public name on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__`` (relative module names resolve against it).
    table : mapping of str to str
        Public name -> module that defines it (absolute, or relative such as ``".steady"``).

    Returns
    -------
    getattr, dir : callable
        To assign to the package's ``__getattr__`` and ``__dir__``; the first caches each
        resolved name in the package's namespace.
    """
    import sys

    def __getattr__(name: str) -> Any:
        where = table.get(name)
        if where is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(where, package), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(table))

    return __getattr__, __dir__
