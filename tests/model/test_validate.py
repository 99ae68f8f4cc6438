"""The one number check of the file readers (model/validate.py)."""

import math

import pytest
from skidsteer.model import validate as V
from skidsteer.model.errors import InputError


@pytest.mark.parametrize(
    "value,kw,match",
    [
        ("1.5", {}, "lab.toml: radii_m '1.5' is not a number"),
        (True, {}, "radii_m True is not a number"),
        (None, {}, "radii_m None is not a number"),
        ("abc", {"text": True}, "radii_m 'abc' is not a number"),
        (math.nan, {"finite": False}, "radii_m nan is not a finite number"),
        (math.inf, {}, "radii_m inf is not a finite number"),
        (0.0, {"positive": True}, "radii_m 0.0 is not > 0"),
        (-1, {"positive": True}, "radii_m -1 is not > 0"),
        (200.0, {"lo": 0.0, "hi": 100.0}, "radii_m 200.0 is outside [0, 100]"),
    ],
)
def test_bad_numbers_are_refused_naming_the_field_and_the_value(value, kw, match):
    with pytest.raises(InputError) as e:
        V.number(value, "lab.toml: radii_m", param="radii_m", **kw)
    assert match in str(e.value)
    assert e.value.param == "radii_m"


def test_good_numbers_pass_unchanged():
    assert V.number(3, "x") == 3.0 and isinstance(V.number(3, "x"), float)
    assert V.number("-2.5e-3", "x", text=True) == -2.5e-3
    assert V.number(-math.inf, "radius", finite=False) == -math.inf
    assert V.number(100.0, "x", lo=0.0, hi=100.0) == 100.0  # bounds are inclusive


def test_every_file_reader_checks_its_numbers_with_the_one_helper(monkeypatch, tmp_path):
    from skidsteer.model import programs
    from skidsteer.planner.routes import ground_path_plan
    from skidsteer.planner.world import maps, worldmap_occupancy

    for mod in (programs, ground_path_plan, maps, worldmap_occupancy):
        assert mod.number is V.number, mod.__name__
    seen: set[str] = set()
    real = V.number

    def spy(mod):
        def f(*a, **k):
            seen.add(mod.__name__)
            return real(*a, **k)

        return f

    for mod in (programs, ground_path_plan, maps, worldmap_occupancy):
        monkeypatch.setattr(mod, "number", spy(mod))
    programs.program_from_dict({"segments": [{"duration": 1.0, "speed": 0.3, "radius": 1.0}]})
    maps.map_from_dict({"bounds_m": [0, 0, 5, 5], "default_terrain": "vinyl"})
    ground_path_plan.from_plan({"segments": [{"start": {"x": 0, "y": 0, "heading": 0}, "length_m": 1.0, "radius_m": "inf", "terrain": "vinyl"}]})
    with pytest.raises(InputError, match="resolution 'fine' is not a number"):
        worldmap_occupancy._num("map.yaml", {"resolution": "fine"}, "resolution")
    assert seen == {programs.__name__, ground_path_plan.__name__, maps.__name__, worldmap_occupancy.__name__}
