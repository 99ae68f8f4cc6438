"""The public API: every name in each ``__all__`` resolves, the packages re-export the
objects of their modules (not copies), and ``import skidsteer`` stays cheap."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

import pytest

import skidsteer
import skidsteer.model
import skidsteer.planner

PACKAGES = ("skidsteer", "skidsteer.model", "skidsteer.planner")


def _modules(pkg):
    mod = importlib.import_module(pkg)
    return [m.name for m in pkgutil.walk_packages(mod.__path__, prefix=f"{pkg}.") if not m.name.rsplit(".", 1)[-1].startswith("_")]


MODULES = _modules("skidsteer.model") + _modules("skidsteer.planner")


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_package_name_resolves(pkg):
    mod = importlib.import_module(pkg)
    assert mod.__all__ and len(set(mod.__all__)) == len(mod.__all__)
    missing = [n for n in mod.__all__ if getattr(mod, n, None) is None]
    assert not missing, f"{pkg}.__all__ names that do not resolve: {missing}"
    assert set(mod.__all__) <= set(dir(mod))


@pytest.mark.parametrize("name", MODULES)
def test_every_module_all_resolves(name):
    mod = importlib.import_module(name)
    missing = [n for n in getattr(mod, "__all__", ()) if not hasattr(mod, n)]
    assert not missing, f"{name}.__all__ names that do not exist: {missing}"


@pytest.mark.parametrize("pkg", PACKAGES)
def test_no_exported_name_is_also_a_submodule(pkg):
    """``import skidsteer.model.simulate`` would replace a re-exported function ``simulate``
    by the module: a name that depends on what was imported before is refused."""
    mod = importlib.import_module(pkg)
    subs = {m.name for m in pkgutil.iter_modules(mod.__path__)}
    assert not subs & set(mod.__all__)


def test_top_level_names_are_the_modules_objects():
    from skidsteer.model.measurement import diagnose as diagnose_mod
    from skidsteer.model import simulate as simulate_mod
    from skidsteer.model import steady
    from skidsteer.planner.search import plan

    assert skidsteer.steady_state is skidsteer.model.steady_state is steady.steady_state
    assert skidsteer.solve is skidsteer.planner.solve is plan.solve
    assert skidsteer.simulate is simulate_mod.simulate and skidsteer.diagnose is diagnose_mod.diagnose
    for n in skidsteer.model.__all__:
        assert getattr(skidsteer, n) is getattr(skidsteer.model, n), n
    for n in skidsteer.planner.__all__:
        assert getattr(skidsteer, n) is getattr(skidsteer.planner, n), n


def test_an_effects_file_imports_what_it_needs_from_the_effect_api():
    from skidsteer.model.effect_api import EffectBase, param

    assert EffectBase is skidsteer.EffectBase and param is skidsteer.param


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'steady_stat'"):
        skidsteer.steady_stat  # noqa: B018


def test_import_skidsteer_loads_no_numerical_library():
    code = ("import sys, skidsteer, skidsteer.model, skidsteer.planner; "
            "print(sorted(m for m in ('numpy', 'scipy', 'casadi', 'ompl', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True).stdout
    assert out.strip() == "[]"
