"""OMPL's log around a solve: the messages the plug-in expects are counted with their reason,
any other one reaches stderr, stdout stays clean, and the level and handler are restored
(planner/search/ompl_messages.py)."""

from ompl import util as ou

from skidsteer.model import vehicle
from skidsteer.planner.world.maps import load_map
from skidsteer.planner.search.ompl_messages import EXPLAINED_MESSAGES, ompl_log, quiet_ompl
from skidsteer.planner.search.plan import solve


def test_informed_sampler_warning_is_counted_not_printed(capfd):
    r = solve(load_map("lab"), vehicle(), "energy", planner="bitstar", iterations=200, seed=1)
    out, err = capfd.readouterr()
    assert r.stats["ompl_messages"]["explained"].get("informed_sampler_without_cost_to_go") == 1
    assert "RejectionInfSampler" not in err and out == ""


def test_unexplained_ompl_messages_pass_through(capfd):
    from ompl import util as ou

    with ompl_log() as log:
        ou.OMPL_WARN("something new")
    assert log.passed == ["Warning: something new"]
    assert "OMPL warning: something new" in capfd.readouterr().err


def test_each_explained_message_is_counted_under_its_key(capfd):
    with ompl_log() as log:
        for needle in EXPLAINED_MESSAGES:
            ou.OMPL_WARN(f"Planner: {needle} (twice)")
            ou.OMPL_ERROR(f"{needle}")
    assert log.explained == {key: 2 for key, _ in EXPLAINED_MESSAGES.values()} and log.passed == []
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert log.to_dict() == {"explained": log.explained, "other": []}


def test_the_level_is_restored_and_debug_is_kept_out():
    before = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_DEBUG)
    try:
        with ompl_log() as log:
            ou.OMPL_DEBUG("a debug line")
            ou.OMPL_INFORM("an info line")
        assert log.passed == [] and ou.getLogLevel() == ou.LOG_DEBUG
        with quiet_ompl():
            assert ou.getLogLevel() == ou.LOG_WARN
        with quiet_ompl(ou.LOG_ERROR):
            assert ou.getLogLevel() == ou.LOG_ERROR
        assert ou.getLogLevel() == ou.LOG_DEBUG
    finally:
        ou.setLogLevel(before)
