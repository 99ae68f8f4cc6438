"""The ``skidsteer`` command: a thin layer over the library.

Each sub-command lives in ``skidsteer/commands/<name>.py`` and defines ``NAME`` (the file's
stem), ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``; they are found
automatically. A command line that starts with a command's name imports that command's module
alone (start-up: the others' libraries are never loaded); ``--help``, no command or an unknown
one build the whole list. A command module's top level stays light (heavy libraries such as
SciPy's optimisers, CasADi, OMPL, Matplotlib and Dask are imported where they are used). A command
may define ``FLAGS``, the library parameter names its flags stand for (``{"speed_mps":
"--speed"}``): a library ``InputError(..., param=NAME)`` is shown naming the flag the user
typed (by default ``--`` + NAME with dashes).
Exit status: 0 success (or feasible), 1 a negative answer (infeasible, no route), 2 bad
input (one line on stderr naming the file, field or value; never a traceback), 3 an
internal error (a bug: one line, the traceback only with ``SKIDSTEER_DEBUG=1``), 130
interrupted (Ctrl-C), 143 terminated (SIGTERM while a file is written; otherwise SIGTERM ends
the process at once, so a long computation stops without delay). Files are written whole or not at all, so an
interrupted run leaves no partial output. With ``--json`` every error (2, 3, 130, 143) is also
one JSON object on stdout (see :func:`json_error`); a negative answer (1) is the command's own
JSON report.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import pkgutil
import re
import sys
from typing import Sequence

from skidsteer.model.errors import InputError

EXIT_INTERNAL = 3  # never 1: for `check` 1 means infeasible
DEBUG_ENV = "SKIDSTEER_DEBUG"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own usage errors: exit 2, one line
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        e = SystemExit(2)
        e.usage_error = (self.prog, message)  # for the --json error object (main)
        raise e


def command_names() -> list[str]:
    """The names of the sub-commands: the public modules of ``skidsteer.commands``, sorted
    (found without importing them; each module's ``NAME`` is its file's stem).

    Returns
    -------
    list of str
    """
    import skidsteer.commands as pkg

    return sorted(i.name for i in pkgutil.iter_modules(pkg.__path__) if not i.name.startswith("_"))


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``skidsteer`` parser with one sub-parser per module of ``skidsteer.commands``.

    Parameters
    ----------
    command : str, optional
        A command's name: only its sub-parser is built, so the other commands' modules (and
        the libraries they load) are not imported. A command line that starts with that
        name parses as with the whole parser; ``--help``, no command or an unknown one need
        the whole list (the default).

    Returns
    -------
    argparse.ArgumentParser
    """
    from skidsteer.commands._io import checked_run

    parser = _Parser(prog="skidsteer", description="skidsteer: energy and time costs for skid-steered wheeled robots (Yu, Collins & Chuy power model).")
    from skidsteer import __version__

    parser.add_argument("--version", action="version", version=f"skidsteer {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    names = command_names()
    for name in ([command] if command in names else names):
        mod = importlib.import_module(f"skidsteer.commands.{name}")
        # argparse formats help strings with %: a literal "fit %" must not break --help
        text = mod.HELP.replace("%", "%%")
        p = sub.add_parser(mod.NAME, help=text, description=text)
        mod.add_arguments(p)
        # outputs are checked against inputs before the command runs (commands._common.check_io)
        p.set_defaults(_run=checked_run(mod, p), _flags=getattr(mod, "FLAGS", {}))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``skidsteer`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after ``skidsteer`` (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status (see the module's docstring).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    parsed = _parse(argv)
    if isinstance(parsed, int):
        return parsed
    parser, args = parsed
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    prog = f"skidsteer {args.command}"
    from skidsteer.model.fileio import Terminated, remove_pending

    as_json = bool(getattr(args, "json", False))
    try:
        # the report alone goes to stdout (emit writes it there): anything else printed while
        # the command runs (a print() in a user's --effects-from file) goes to stderr, so
        # `--json` output stays one JSON object
        args._stdout = sys.stdout
        with contextlib.redirect_stdout(sys.stderr):
            return int(args._run(args) or 0)
    except InputError as e:
        flags = getattr(args, "_flags", {})
        field = (flags.get(e.param, "--" + e.param.replace("_", "-")) if e.param else None)
        head = str(e).split(": ", 1)[0].strip()  # messages name their file first ("map.toml: ...")
        file = head if head and os.path.isfile(head) else None
        if field is None and head.startswith("--"):  # "--start '1,2': ..." names its flag first
            field = head.split()[0]
        return _fail(prog, f"error: {flag_message(e, flags)}", 2, as_json=as_json, field=field, file=file)
    except BrokenPipeError:  # output piped into `head` and closed: not an error of ours
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
    except Terminated:  # SIGTERM while writing a file (otherwise SIGTERM ends the process at once)
        return _fail(prog, "terminated", 143, as_json=as_json)
    except KeyboardInterrupt:
        return _fail(prog, "interrupted", 130, as_json=as_json)
    except SystemExit as e:  # argparse is done: this is a user's code (an effect) exiting
        where = _user_frame(e.__traceback__, args)
        return _fail(prog, f"error: {where or 'user code'} called sys.exit({e.code!r}) during the run; nothing was written", 2,
                     as_json=as_json, file=where)
    except MemoryError:
        return _fail(prog, "error: out of memory: the input is too large for this machine (reduce the log, window, map or resolution)", 2,
                     as_json=as_json)
    except OSError as e:  # the environment (disk full, permissions, a vanished file): one line
        name = f"{e.filename}: " if getattr(e, "filename", None) else ""
        return _fail(prog, f"error: {name}{e.strerror or e}", 2, e, as_json=as_json,
                     file=str(e.filename) if getattr(e, "filename", None) else None)
    except Exception as e:
        where = _user_frame(e.__traceback__, args)
        if where:  # raised in a user's --effects-from file: the user's input, not our bug
            return _fail(prog, f"error: {where}: {type(e).__name__}: {e}", 2, e, as_json=as_json, file=where)
        return _fail(prog, f"internal error: {type(e).__name__}: {_one_line(e)} (a bug; set {DEBUG_ENV}=1 for the traceback)", EXIT_INTERNAL, e,
                     as_json=as_json)
    finally:
        remove_pending()  # temporary files an interrupted write left (never the outputs)


def _parse(argv: list[str]) -> tuple[argparse.ArgumentParser, argparse.Namespace] | int:
    """The parser and the parsed command line, or the exit status when parsing ends the run
    (a usage error, ``--help``, ``--version``, a Ctrl-C while the commands load)."""
    mask = _hold_sigint()
    try:
        # a command line that starts with a command's name needs that command's module alone.
        # NumPy (and its BLAS threads) still loads here, under the hold; a library loaded later
        # starts its threads with SIGINT open, which is harmless while this thread takes the
        # Ctrl-C (the kernel gives a process's signal to its main thread unless that blocks it;
        # sweep_cluster, which blocks it while the cluster starts, loads no such library first)
        parser = build_parser(argv[0] if argv else None)
        try:
            return parser, parser.parse_args(argv)
        except SystemExit as e:  # argparse: usage errors (2, one line) and --help/--version (0)
            if getattr(e, "usage_error", None) and _wants_json(argv):
                prog, message = e.usage_error
                m = re.match(r"argument ([^:]+): ", message)
                json_error(f"{prog}: error: {message}", 2, field=m.group(1).split("/")[-1] if m else None)
            return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
        finally:
            _release_sigint(mask)  # a Ctrl-C while the commands loaded is raised here
    except KeyboardInterrupt:
        print("skidsteer: interrupted", file=sys.stderr)
        if _wants_json(argv):
            json_error("skidsteer: interrupted", 130)
        return 130


def _hold_sigint() -> object:
    """Block Ctrl-C in this thread while the commands' libraries load, so that the native
    threads they start (NumPy's BLAS pool, ...) inherit the block and never take a Ctrl-C
    meant for Python (one that arrives meanwhile waits; see ``sweep_cluster.dask_client``)."""
    import signal
    import threading

    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not threading.main_thread():
        return None
    return signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})


def _release_sigint(mask: object) -> None:
    import signal

    if mask is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # type: ignore[arg-type]


def flag_message(e: InputError, flags: dict[str, str]) -> str:
    """The message of a library error naming the command's flags instead of the library's parameters.

    Every parameter written in backticks (```dt```), else the first whole-word mention of
    the error's ``param``, becomes its flag.

    Parameters
    ----------
    e : InputError
        The library's error.
    flags : dict of str to str
        The command's ``FLAGS`` (library parameter -> flag); a name not in it becomes
        ``--`` + the name with dashes.

    Returns
    -------
    str
        The message to show.
    """
    text = str(e)

    def flag(name: str) -> str:
        return flags.get(name, "--" + name.replace("_", "-"))

    if "`" in text:
        text = re.sub(r"`([A-Za-z_][A-Za-z0-9_]*)`", lambda m: flag(m.group(1)), text)
        if e.param is None or flag(e.param) in text:
            return text
    if not e.param:
        return text
    return re.sub(rf"(?<![\w-]){re.escape(e.param)}(?![\w-])", flag(e.param), text, count=1)


def _one_line(e: BaseException) -> str:
    text = " ".join(str(e).split())
    return text if len(text) <= 300 else text[:297] + "..."


def _fail(prog: str, message: str, status: int, exc: BaseException | None = None, *, as_json: bool = False,
          field: str | None = None, file: str | None = None) -> int:
    if exc is not None and os.environ.get(DEBUG_ENV, "") not in ("", "0"):
        import traceback

        traceback.print_exception(exc)
    line = f"{prog}: {' '.join(message.split())}"
    print(line, file=sys.stderr)
    if as_json:
        json_error(line, status, field=field, file=file)
    return status


ERROR_STATUS = {1: "failed", 2: "bad_input", EXIT_INTERNAL: "internal_error", 130: "interrupted", 143: "terminated"}


def json_error(message: str, exit_status: int, *, field: str | None = None, file: str | None = None) -> None:
    """Print an error as one JSON object on stdout (``--json``), beside the line on stderr.

    A script that parses the output of ``--json`` gets an object on failure too:
    ``{"status": "bad_input" | "internal_error" | "interrupted" | "terminated" | "failed",
    "message": the stderr line, "exit_status": the process's exit status}``, plus ``field``
    (the flag or file field at fault) and ``file`` when they are known.

    Parameters
    ----------
    message : str
        The one-line error (as printed on stderr).
    exit_status : int
        The exit status the process ends with.
    field, file : str, optional
        The flag or field, and the file, the error is about.
    """
    import json

    obj: dict[str, object] = {"status": ERROR_STATUS.get(exit_status, "error"), "message": message, "exit_status": int(exit_status)}
    if field:
        obj["field"] = field
    if file:
        obj["file"] = file
    try:
        sys.stdout.write(json.dumps(obj) + "\n")
        sys.stdout.flush()
    except (OSError, ValueError):  # stdout closed (a pipe's reader gone): the stderr line stands
        pass


def _wants_json(argv: Sequence[str]) -> bool:
    """``--json`` among the arguments (before ``--``; argparse's unique prefixes such as ``--js`` too)."""
    for tok in argv:
        if tok == "--":
            return False
        if len(tok) >= 3 and "--json".startswith(tok):
            return True
    return False


def _user_frame(tb, args: argparse.Namespace) -> str | None:
    """``FILE:LINE`` of the innermost traceback frame in a user's ``--effects-from`` file."""
    files = [os.path.realpath(f) for f in (getattr(args, "effects_from", None) or [])]
    if not files:
        return None
    found = None
    while tb is not None:
        fn = os.path.realpath(tb.tb_frame.f_code.co_filename)
        if fn in files:
            found = f"{tb.tb_frame.f_code.co_filename}:{tb.tb_lineno}"
        tb = tb.tb_next
    return found


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
