"""`skidsteer convert`: a ROS bag (ROS 1 .bag, ROS 2 bag folder in sqlite3 or MCAP storage, or
an .mcap file) written as the project's measurement log, through a topic mapping."""

from __future__ import annotations

import argparse

from skidsteer.model.measurement.bags import convert_bag

from skidsteer.model.measurement.bags import require_mapping

from ._common import Progress, add_mapping_argument, emit

#: outputs checked against the inputs before the run (``_common.check_io``)
WRITES = {"out": None}  # a file
NAME = "convert"
HELP = "write a ROS bag / MCAP file as a measurement log (CSV) through a topic mapping"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the command's flags to its parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command's parser.
    """
    p.add_argument("bag", metavar="BAG", help="ROS 1 .bag, .mcap file, or ROS 2 bag folder (with metadata.yaml)")
    add_mapping_argument(p)
    p.add_argument("--out", required=True, metavar="LOG.csv", help="the measurement log to write (whole or not at all)")
    p.add_argument("--json", action="store_true", help="print one JSON object for machines instead of text")


def run(args: argparse.Namespace) -> int:
    """Run the command on its parsed flags and print the report (text, or JSON with ``--json``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed flags.

    Returns
    -------
    int
        The exit status: 0 done, 1 a negative answer (infeasible, no route, failed), 2 bad input.
    """
    prog = Progress("convert", None, unit="messages read")
    rep = convert_bag(args.bag, require_mapping(args.bag, args.mapping), args.out, progress=prog.update)
    prog.done()

    def text() -> str:
        lines = [f"{rep['bag']} -> {rep['out']}: {rep['rows']} rows, columns {', '.join(rep['columns'])} (mapping {rep['mapping']})"]
        lines += [f"  {k}: {v}" for k, v in rep["meta"].items()]
        lines += [f"  repair: {r['rule']}/{r['column']}: {r['detail']}" for r in rep["repairs"]]
        return "\n".join(lines)

    emit(args, rep, text)
    return 0
