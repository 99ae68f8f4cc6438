"""OMPL's log for the plug-in: quiet (warnings and errors on stderr) for a solve, or sorted
into the messages this plug-in expects (counted, with why) and the others (passed on).

OMPL logs debug messages on stdout by default, which would corrupt ``--json`` output; its
log is process-global, so each block restores the level and handler it found.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from dataclasses import dataclass, field
from typing import Any, Iterator

from ompl import util as ou


@contextlib.contextmanager
def quiet_ompl(level: Any = None) -> Iterator[None]:
    """OMPL's log at ``LOG_WARN`` (warnings and errors, on stderr) inside the block.

    Parameters
    ----------
    level : ompl.util.LogLevel, optional
        The lowest level kept (default ``LOG_WARN``).

    Yields
    ------
    None
    """
    old = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_WARN if level is None else level)
    try:
        yield
    finally:
        ou.setLogLevel(old)


#: OMPL messages this plug-in expects, with why (docs/planner.md, "OMPL traps"): they are
#: counted in the result's ``stats["ompl_messages"]`` instead of being printed; any other
#: warning or error is passed through to stderr.
EXPLAINED_MESSAGES = {
    "does not have a cost-to-go heuristic defined": (
        "informed_sampler_without_cost_to_go",
        "the 2.0.1 wheel cannot pass a Python cost-to-go to setCostToGoHeuristic, so BIT*'s informed "
        "sampler rejects samples on the admissible cost-to-come heuristic alone (BIT*'s queue still uses "
        "the full motionCostHeuristic)",
    ),
    "Failed to find any neighbours for a state": (
        "aorrtc_sample_without_neighbour",
        "AORRTC's radius search assumes a metric; Dubins distance violates the triangle inequality, so "
        "some samples find no neighbour and are dropped",
    ),
}


@dataclass
class OmplLog:
    """OMPL's messages of one solve.

    Attributes
    ----------
    explained : dict of str to int
        Counts of the expected messages by key.
    passed : list of str
        The others (also written to stderr).
    """

    explained: dict[str, int] = field(default_factory=dict)
    passed: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The counts and messages as a JSON-ready dict."""
        return {"explained": dict(self.explained), "other": list(self.passed)}


@contextlib.contextmanager
def ompl_log(level: Any = None) -> Iterator[OmplLog]:
    """OMPL's log sorted into explained counts and passed-on messages for the block.

    OMPL's log (warnings and errors by default; OMPL's default is debug on stdout) goes
    through OMPL's own ``OutputHandlerFile`` into a temporary file, then is sorted: messages
    in ``EXPLAINED_MESSAGES`` are counted, every other one is written to stderr as
    ``OMPL <level>: <text>``. stdout stays clean for ``--json``.

    Parameters
    ----------
    level : ompl.util.LogLevel, optional
        The lowest level kept (default ``LOG_WARN``).

    Yields
    ------
    OmplLog
        Filled when the block exits.
    """
    log = OmplLog()
    fd, path = tempfile.mkstemp(prefix="ompl-", suffix=".log")
    os.close(fd)
    old = ou.getLogLevel()
    handler = ou.OutputHandlerFile(path)
    ou.useOutputHandler(handler)
    ou.setLogLevel(ou.LOG_WARN if level is None else level)
    try:
        yield log
    finally:
        ou.setLogLevel(old)
        ou.restorePreviousOutputHandler()
        del handler  # closes the file
        try:
            with open(path, encoding="utf-8", errors="replace") as fh:
                text = fh.read()
        finally:
            os.unlink(path)
        _sort_messages(text, log)


def _sort_messages(text: str, log: OmplLog) -> None:
    for m in re.finditer(r"^(Debug|Info|Warning|Error|DevMsg\d?):\s*(.*?)\n\s+at line \d+ in \S+$", text, flags=re.M | re.S):
        kind, msg = m.group(1), " ".join(m.group(2).split())
        for needle, (key, _why) in EXPLAINED_MESSAGES.items():
            if needle in msg:
                log.explained[key] = log.explained.get(key, 0) + 1
                break
        else:
            log.passed.append(f"{kind}: {msg}")
            sys.stderr.write(f"OMPL {kind.lower()}: {msg}\n")


__all__ = ["quiet_ompl", "ompl_log", "OmplLog", "EXPLAINED_MESSAGES"]
