"""The chapter's numbers calibrate only the robot and floor they were measured on."""

from dataclasses import replace

import pytest

from skidsteer.model import params as P
from skidsteer.model.chapter import require_chapter_model
from skidsteer.model.errors import InputError


def test_the_chapters_pioneer_on_vinyl_is_accepted_and_its_unpublished_values_may_differ():
    v, t = P.vehicle("pioneer3at"), P.terrain("vinyl")
    require_chapter_model(v, t)
    require_chapter_model(replace(v, L=0.5, C=0.1, m=30.0), replace(t, mu=0.9))  # assumed values: free to differ


def test_another_robot_or_floor_is_refused_naming_what_differs():
    with pytest.raises(InputError, match=r"vehicle 'husky-a200' is not that robot \(B 0.555 vs 0.39|vehicle 'husky-a200' is not that robot"):
        require_chapter_model(P.vehicle("husky-a200"), P.terrain("vinyl"))
    v = replace(P.vehicle("pioneer3at"), R_e=1.0)
    with pytest.raises(InputError, match=r"R_e 1 vs 0.74"):
        require_chapter_model(v, P.terrain("vinyl"))
    require_chapter_model(v, P.terrain("vinyl"), free=("R_e",))  # fitted: its start may differ
    with pytest.raises(InputError, match="terrain 'ice' is another floor"):
        require_chapter_model(P.vehicle("pioneer3at"), P.terrain("ice"))
