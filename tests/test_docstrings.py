"""numpydoc docstrings on the public API, enforced as python-control does.

Walks the ``__all__`` of ``skidsteer``, ``skidsteer.model``, ``skidsteer.planner`` and of
every module in ``model/`` and ``planner/``, and checks each function and class defined in
the project (constants are skipped; a name re-exported in several places is checked once,
where it is defined):

* it has its own docstring (not one inherited, not the signature a dataclass writes);
* the docstring starts with a one-line summary, followed by a blank line or nothing;
* a function (or method-less callable) names every parameter of its signature in its
  ``Parameters`` (or ``Other Parameters``) section, and names none that it does not have
  (``self``/``cls``, ``*args`` and ``**kwargs`` aside). Entries such as ``a, b : float``
  document both names.

The sections are parsed by ``numpydoc.docscrape`` (numpydoc's own parser).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import warnings

import pytest

docscrape = pytest.importorskip("numpydoc.docscrape")

PACKAGES = ("skidsteer", "skidsteer.model", "skidsteer.planner")


def _public_objects():
    names = []
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        names += [(pkg, n) for n in mod.__all__]
        if pkg != "skidsteer":
            names += [(f"{pkg}.{m.name}", None) for m in pkgutil.iter_modules(mod.__path__) if not m.name.startswith("_")]
    seen, out = set(), []
    for modname, name in names:
        mod = importlib.import_module(modname)
        for n in [name] if name else list(getattr(mod, "__all__", ())):
            obj = getattr(mod, n, None)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)) or id(obj) in seen:
                continue
            if not getattr(obj, "__module__", "").startswith("skidsteer"):
                continue
            seen.add(id(obj))
            out.append(pytest.param(obj, id=f"{obj.__module__}.{obj.__qualname__}"))
    return out


OBJECTS = _public_objects()


def _own_doc(obj) -> str | None:
    doc = obj.__doc__
    if inspect.isclass(obj):
        # a dataclass without a docstring gets its signature as __doc__
        if doc and doc.startswith(f"{obj.__name__}(") or any(doc is getattr(b, "__doc__", None) for b in obj.__mro__[1:]):
            return None
    return inspect.cleandoc(doc) if doc and doc.strip() else None


def _documented_parameters(doc: str) -> set[str]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an unknown section is not this test's business
        nd = docscrape.NumpyDocString(doc)
    names = set()
    for section in ("Parameters", "Other Parameters"):
        for p in nd[section]:
            names |= {n.strip().lstrip("*") for n in p.name.split(",") if n.strip()}
    return names


def _signature_parameters(obj) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values() if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD) and p.name not in ("self", "cls")]


@pytest.mark.parametrize("obj", OBJECTS)
def test_public_definition_has_a_numpydoc_docstring(obj):
    doc = _own_doc(obj)
    assert doc, "no docstring"
    lines = doc.splitlines()
    assert lines[0].strip(), "no summary line"
    assert len(lines) == 1 or not lines[1].strip(), "the summary is more than one line (end it, then a blank line)"
    if inspect.isfunction(obj):
        params = _signature_parameters(obj)
        documented = _documented_parameters(doc)
        missing = [p for p in params if p not in documented]
        unknown = sorted(documented - set(params) - {"args", "kwargs"})
        assert not missing, f"Parameters section does not name: {', '.join(missing)}"
        assert not unknown, f"Parameters section names what the signature does not have: {', '.join(unknown)}"
