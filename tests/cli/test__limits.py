"""Bounds of the profile commands (skidsteer/commands/_limits.py): --nodes beyond the bound
is refused before anything is built, in one line naming the bound; a large build is
announced on stderr before it starts, a small one is not."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from skidsteer.commands._limits import MAX_NODES, SLOW_NODES, announce_build, check_nodes
from skidsteer.model.errors import InputError


def test_nodes_beyond_the_bound_are_refused_naming_it():
    check_nodes(None)
    check_nodes(MAX_NODES)
    with pytest.raises(InputError) as e:
        check_nodes(MAX_NODES + 1)
    assert str(e.value).startswith(f"--nodes {MAX_NODES + 1}: at most {MAX_NODES}") and "\n" not in str(e.value)


def test_the_profile_command_refuses_them_before_building(cli_run):
    r = cli_run("profile", "lab", "--nodes", str(MAX_NODES + 1))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and f"at most {MAX_NODES}" in r.stderr


def test_a_large_build_is_announced_and_a_small_one_is_not(capsys):
    announce_build(SimpleNamespace(nodes=SLOW_NODES - 1, path=None))
    assert capsys.readouterr().err == ""
    announce_build(SimpleNamespace(nodes=None, path=SimpleNamespace(default_nodes=lambda: SLOW_NODES)), command="pareto")
    err = capsys.readouterr().err
    assert err.startswith(f"skidsteer pareto: building and solving the speed profile at {SLOW_NODES} nodes") and err.count("\n") == 1
