"""Outputs are never inputs: the check every command runs before its work (the CLI wraps
each command's ``run`` with :func:`checked_run`). A command module declares ``WRITES`` and,
where reading an argument finds more files, ``READS``; see :func:`checked_run`."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any, Callable

from skidsteer.model.errors import InputError

__all__ = ["FILE", "add_html_argument", "check_io", "checked_run", "html_path"]


#: ``WRITES`` value of an output that is one file (a folder output lists the names it writes)
FILE = None


def _labels(parser: argparse.ArgumentParser) -> dict[str, str]:
    out = {}
    for a in parser._actions:
        if a.option_strings:
            out[a.dest] = max(a.option_strings, key=len)
        else:
            out[a.dest] = a.metavar if isinstance(a.metavar, str) else a.dest.upper()
    return out


def checked_run(mod: Any, parser: argparse.ArgumentParser) -> Callable[[argparse.Namespace], int]:
    """The command's ``run`` preceded by :func:`check_io` with its declarations.

    A command module declares ``WRITES`` (destination of an output flag -> ``FILE`` for a
    file, or the tuple of names it writes in a folder: ``("*.png", "route.mcap")``) and
    may declare ``READS`` (destination -> ``"map"`` or ``"spec"`` for an argument whose
    files are found by reading it). Every other argument that names an existing file or
    folder is an input as it is.

    Parameters
    ----------
    mod : module
        The command module (``run``, optional ``READS`` and ``WRITES``).
    parser : argparse.ArgumentParser
        Its sub-parser (the flags' names for messages).

    Returns
    -------
    callable
    """
    io = (_labels(parser), dict(getattr(mod, "READS", {})), dict(getattr(mod, "WRITES", {})))

    def run(args: argparse.Namespace) -> int:
        args._io = io
        check_io(args)
        return mod.run(args)

    run.__name__ = f"{mod.__name__}.run"
    return run


def _as_list(v: Any) -> list[str]:
    if v is None or isinstance(v, bool):
        return []
    if isinstance(v, (list, tuple)):
        return [str(x) for x in v if isinstance(x, (str, os.PathLike))]
    return [str(v)] if isinstance(v, (str, os.PathLike)) else []


def check_io(args: argparse.Namespace) -> None:
    """Refuse, before any work, an output that is or would overwrite an input, or that is
    not a regular file (``model.fileio.check_outputs``).

    Inputs: every argument naming an existing path (a folder: all its files), maps with
    the files they name (``READS`` ``"map"``) and sweep specs with their tasks' files
    (``"spec"``). Outputs: ``WRITES``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags (``args._io`` set by :func:`checked_run`).
    """
    from skidsteer.model.fileio import Output, check_outputs

    labels, reads, writes = getattr(args, "_io", ({}, {}, {}))
    inputs: dict[str, list[str]] = {}
    for dest, value in vars(args).items():
        if dest.startswith("_") or dest in writes:
            continue
        vals = _as_list(value)
        kind = reads.get(dest)
        found: list[str] = [v for v in vals if os.path.lexists(v)]
        if kind == "map":
            from skidsteer.planner.world.worldmap import map_input_files

            for v in vals:
                found += [str(f) for f in map_input_files(v)] if not os.path.isfile(v) or v.endswith(".toml") else []
        elif kind == "spec":
            from skidsteer.sweeps.sweep_spec import load_spec, spec_input_files

            for v in vals:
                try:
                    found += spec_input_files(load_spec(v))
                except InputError:  # the command reports it
                    pass
        if found:
            inputs[labels.get(dest, dest)] = found
    outputs = [Output(labels.get(dest, "--" + dest.replace("_", "-")), str(getattr(args, dest)), names is not FILE, tuple(names or ("*",)))
               for dest, names in writes.items() if getattr(args, dest, None)]
    check_outputs(inputs, outputs)


def add_html_argument(p: argparse.ArgumentParser, shows: str) -> None:
    """Add ``--html PATH``: one self-contained interactive HTML file (``skidsteer.figures.html_view``)."""
    p.add_argument("--html", default=None, metavar="PATH",
                   help=f"write one self-contained interactive HTML file (no network needed to open it): {shows} (none by default)")


def html_path(args: argparse.Namespace, out_names: tuple[str, ...] = ()) -> Path | None:
    """The ``--html`` file, checked before the work: its folder exists and is writable, and it
    is not a file the command also writes into ``--out`` (``out_names``); None without it."""
    import fnmatch

    given = getattr(args, "html", None)
    if not given:
        return None
    path = Path(given)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"--html {given}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"--html {given}: the folder {parent} is not writable")
    out = getattr(args, "out", None)
    if out and parent.resolve() == Path(out).resolve() and any(fnmatch.fnmatch(path.name, n) for n in out_names):
        raise InputError(f"--html {given}: is a file the command also writes into --out {out} ({', '.join(out_names)}): name another file")
    return path
