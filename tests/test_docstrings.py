"""numpydoc docstrings on the public API, enforced as python-control does.

Walks the ``__all__`` of ``skidsteer``, ``skidsteer.model``, ``skidsteer.planner`` and of
every module in ``model/`` and ``planner/``, and checks each function and class defined in
the project (constants are skipped; a name re-exported in several places is checked once,
where it is defined):

* it has its own docstring (not one inherited, not the signature a dataclass writes);
* the docstring starts with a one-line summary, followed by a blank line or nothing;
* a function names every parameter of its signature in its
  ``Parameters`` (or ``Other Parameters``) section, and names none that it does not have
  (``self``/``cls``, ``*args`` and ``**kwargs`` aside). Entries such as ``a, b : float``
  document both names.

The sections are read by a small parser of numpydoc's layout (a title underlined with
dashes; in ``Parameters``, an entry is an unindented ``name : type`` line), so the suite
needs no Sphinx stack (numpydoc requires Sphinx). On the public docstrings it reads exactly
the parameter names ``numpydoc.docscrape`` reads (compared once, numpydoc 1.11).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

PACKAGES = ("skidsteer", "skidsteer.model", "skidsteer.planner")


def _public_objects():
    names = []
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        names += [(pkg, n) for n in mod.__all__]
        if pkg != "skidsteer":
            names += [(m.name, None) for m in pkgutil.walk_packages(mod.__path__, prefix=f"{pkg}.") if not m.name.rsplit(".", 1)[-1].startswith("_")]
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


_SECTION = re.compile(r"^(\S[^\n]*)\n-{3,}\s*$", re.M)


def _sections(doc: str) -> dict[str, str]:
    """``{title: body}`` of a numpydoc docstring (``cleandoc``-ed)."""
    heads = list(_SECTION.finditer(doc))
    return {m.group(1).strip(): doc[m.end():heads[i + 1].start() if i + 1 < len(heads) else len(doc)] for i, m in enumerate(heads)}


def _documented_parameters(doc: str) -> set[str]:
    names = set()
    for title in ("Parameters", "Other Parameters"):
        for line in _sections(doc).get(title, "").splitlines():
            if line.strip() and not line[0].isspace():
                names |= {n.strip().lstrip("*") for n in line.split(" : ")[0].rstrip(":").split(",") if n.strip()}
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
        var = {p.name for p in inspect.signature(obj).parameters.values() if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}
        unknown = sorted(documented - set(params) - var)
        assert not missing, f"Parameters section does not name: {', '.join(missing)}"
        assert not unknown, f"Parameters section names what the signature does not have: {', '.join(unknown)}"



def test_the_parser_reads_what_numpydoc_means():
    doc = inspect.cleandoc('''Summary.

    Parameters
    ----------
    a, b : float
        Two numbers [m], continued
        here: not a name.
    *args : object
    c

    Returns
    -------
    d : float
        Not a parameter.
    ''')
    assert _documented_parameters(doc) == {"a", "b", "args", "c"}

    class WithoutDoc:
        pass

    from dataclasses import dataclass

    @dataclass
    class DataWithoutDoc:
        x: float

    assert _own_doc(WithoutDoc) is None and _own_doc(DataWithoutDoc) is None
    assert _signature_parameters(lambda self, p, *a, q=1, **k: None) == ["p", "q"]
