"""Bounds on the sizes the profile commands (`profile`, `pareto`) ask for, and a line
before a build that takes long (the CasADi build and Ipopt solve print nothing until done)."""

from __future__ import annotations

from typing import Any

from skidsteer.model.errors import InputError

from ._common import say

__all__ = ["MAX_NODES", "SLOW_NODES", "check_nodes", "announce_build"]

#: most nodes ``--nodes`` asks for (bounded work: the NLP builds in ~0.1 s at any size, Ipopt takes ~1 s of CPU per
#: 1000 nodes and solve; 2000 nodes with refinements take tens of seconds on a loaded machine)
MAX_NODES = 2000
#: from this many nodes a line says the build may take a while
SLOW_NODES = 600


def check_nodes(nodes: int | None) -> None:
    """Refuse ``--nodes`` beyond :data:`MAX_NODES` (one line, before anything is built).

    Parameters
    ----------
    nodes : int or None
        The flag's value.
    """
    if nodes is not None and nodes > MAX_NODES:
        raise InputError(f"--nodes {nodes}: at most {MAX_NODES} (Ipopt's work grows with the node count and every "
                         f"refinement solves again: {MAX_NODES} nodes take tens of seconds on a shared machine); the default (one node per 5 cm, 50..400) and the refinement where a limit "
                         "is exceeded between nodes are usually enough")


def announce_build(pb: Any, command: str = "profile") -> None:
    """A progress line before a large NLP is built and solved.

    Parameters
    ----------
    pb : ProfileProblem
        The problem.
    command : str
        The command, for the line.
    """
    n = pb.nodes or getattr(pb.path, "default_nodes", lambda: 0)()
    if n >= SLOW_NODES:
        say(command)(f"building and solving the speed profile at {n} nodes (CasADi + Ipopt; this takes seconds to a minute)")
