"""Files that appear whole or not at all.

Every file a command writes (logs, parameter files, plots, JSON, bags) goes through
:func:`atomic_write` or :func:`atomic_path`: the bytes go to a temporary file in the same
folder, which is renamed onto the target only when writing finished. An interrupted, failed
or concurrent run therefore never leaves a partial file at the output path (``os.replace`` is
atomic on POSIX and Windows within one file system).

Outputs are never inputs: :func:`check_outputs` compares every output path (and, for an
output folder, the names written in it) with every file a command reads, by real path and
by inode (symbolic and hard links), before any work is done. An output that exists and is
not a regular file (a device node such as ``/dev/full``, a FIFO, a socket, a folder where a
file is written) is refused: the rename would replace it by a regular file.
"""

from __future__ import annotations

import atexit
import contextlib
import fnmatch
import glob
import os
import secrets
import signal
import stat
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Iterable, Iterator, Mapping, Sequence

from .errors import InputError


def _tmp_name(target: Path) -> Path:
    """A fresh temporary name beside ``target`` (hidden, ``.part``)."""
    return target.parent / f".{target.name}.{secrets.token_hex(6)}.part"


def _create_exclusive(p: Path) -> None:
    """Create ``p`` empty; it must not exist (permissions as a plain ``open`` gives them)."""
    os.close(os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    For writers that want a file name (matplotlib's ``savefig``, rosbags writers, sqlite).
    On any exception (including ``KeyboardInterrupt``) the temporary file is removed and the
    target is left as it was. An ``OSError`` (read-only folder, full disk) becomes an
    :class:`InputError` naming the path.

    Parameters
    ----------
    path : str or Path
        The file to write.

    Yields
    ------
    Path
        The temporary file (created empty) to write instead.
    """
    target = Path(path)
    require_regular_target(target)
    tmp: Path | None = None
    with _sigterm_raises():
        try:
            # the name is registered before the file exists, so that a signal at any moment
            # (it may be handled between any two steps, even in a worker thread's stead)
            # leaves nothing that ``remove_pending`` or the handlers below do not remove
            for _attempt in range(100):
                tmp = _tmp_name(target)
                _PENDING.add(tmp)
                try:
                    _create_exclusive(tmp)
                    break
                except FileExistsError:
                    _PENDING.discard(tmp)
                    tmp = None
                except OSError as e:
                    _PENDING.discard(tmp)
                    tmp = None
                    raise InputError(f"{target}: cannot write here: {e.strerror or e}") from None
            else:
                raise InputError(f"{target}: cannot write here: no free temporary name")
            yield tmp
            os.replace(tmp, target)
            _PENDING.discard(tmp)
        except InputError:
            _remove(tmp)
            raise
        except OSError as e:
            _remove(tmp)
            raise InputError(f"{target}: cannot write: {e.strerror or e}") from None
        except BaseException:
            _remove(tmp)
            raise


class Terminated(KeyboardInterrupt):
    """SIGTERM while a file was being written: raised like Ctrl-C so the write is undone."""


_SIGTERM_DEPTH = [0]


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    """While a file is written (and only then, so that SIGTERM still ends a long computation
    at once), SIGTERM raises :class:`Terminated` instead of killing the process."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = None
    if _SIGTERM_DEPTH[0] == 0:

        def handler(signum, frame):  # noqa: ARG001
            raise Terminated()

        try:
            old = signal.signal(signal.SIGTERM, handler)
        except (ValueError, OSError):
            old = None
    _SIGTERM_DEPTH[0] += 1
    try:
        yield
    finally:
        _SIGTERM_DEPTH[0] -= 1
        if old is not None:
            signal.signal(signal.SIGTERM, old)


# Temporary files not yet renamed. A signal can interrupt Python between a context manager's
# ``__enter__`` and its block, where no ``except`` of ours runs; the command line removes
# whatever is left here when it stops (``remove_pending``), and so does the interpreter's exit.
_PENDING: set[Path] = set()


def remove_pending() -> None:
    """Remove every temporary file of an unfinished write (an interrupted run)."""
    for p in list(_PENDING):
        _remove(p)



atexit.register(remove_pending)


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", *, encoding: str | None = "utf-8", newline: str | None = None) -> Iterator[IO]:
    """Open a temporary file beside ``path`` for writing; rename it onto ``path`` on success.

    The data is flushed and synced before the rename so that a crash right after cannot
    leave an empty file in its place.

    Parameters
    ----------
    path : str or Path
        The file to write.
    mode : str
        ``"w"`` (text) or ``"wb"`` (bytes).
    encoding : str or None
        Text encoding (text mode only).
    newline : str or None
        As ``open``'s (text mode only).

    Yields
    ------
    file object
        Open for writing.
    """
    if mode not in ("w", "wb"):
        raise InputError(f"atomic_write: mode must be 'w' or 'wb', not {mode!r}", param="mode")
    with atomic_path(path) as tmp:
        kw = {} if "b" in mode else {"encoding": encoding, "newline": newline}
        with open(tmp, mode, **kw) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())


def write_text_atomic(path: str | Path, text: str) -> str:
    """Write a text file whole or not at all (UTF-8).

    Parameters
    ----------
    path : str or Path
        The file.
    text : str
        Its content.

    Returns
    -------
    str
        The path written.
    """
    with atomic_write(path) as fh:
        fh.write(text)
    return str(path)


def _remove(p: Path | None) -> None:
    if p is None:
        return
    _PENDING.discard(p)
    with contextlib.suppress(OSError):
        os.unlink(p)


# ---------------------------------------------------------------------------------------
# outputs are never inputs


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def require_regular_target(path: str | Path, what: str = "") -> None:
    """Refuse to write over anything but a regular file (or a path that does not exist yet).

    A device node (``/dev/full``, ``/dev/null``), a FIFO, a socket or a folder at ``path``
    would be replaced by a regular file by the atomic rename (or, as root, the device node
    lost), so it is refused rather than written in place.

    Parameters
    ----------
    path : str or Path
        The file to be written (a symbolic link is followed).
    what : str
        How the path is named in the error (default: the path).

    Raises
    ------
    InputError
        The path exists and is not a regular file.
    """
    try:
        mode = os.stat(path).st_mode
    except OSError:  # does not exist (or cannot be seen): the writer reports it
        return
    if not stat.S_ISREG(mode):
        raise InputError(f"{what or path}: is {_kind(mode)}, not a regular file; outputs are written to a temporary file and renamed, "
                         "which would replace it: give the path of a regular file")


@dataclass(frozen=True)
class Output:
    """One output of a command: a file, or a folder and the names written in it.

    Attributes
    ----------
    flag : str
        The flag that names it (``"--out"``), for messages.
    path : str
        The path given.
    folder : bool
        True for a folder the command writes files into.
    names : tuple of str
        For a folder: the relative names written in it, as shell patterns matched one path
        component at a time (``"*.png"``, ``"tasks/*.json"``).
    """

    flag: str
    path: str
    folder: bool = False
    names: tuple[str, ...] = ("*",)


def _real(p: str | Path) -> Path:
    return Path(os.path.realpath(os.path.expanduser(str(p))))


def read_set(path: str | Path) -> tuple[Path, ...]:
    """The real paths that reading ``path`` reads: the file, or a folder and all its files.

    A folder (a ROS 2 bag folder: ``metadata.yaml`` and its ``.mcap``/``.db3`` files) is
    searched recursively, symbolic links followed. A ``metadata.yaml`` stands for its whole
    bag folder. Paths that do not exist give nothing.

    Parameters
    ----------
    path : str or Path
        A file or folder a command reads.

    Returns
    -------
    tuple of Path
    """
    p = _real(path)
    if p.name == "metadata.yaml" and p.is_file():
        p = p.parent
    if not p.exists():
        return ()
    if not p.is_dir():
        return (p,)
    out = [p]
    for root, dirs, files in os.walk(p, followlinks=True):
        for f in files:
            out.append(_real(Path(root) / f))
        if len(out) > 100_000:  # a folder this large is no bag: its top level is enough
            break
    return tuple(out)


def _ident(p: Path) -> tuple[int, int] | None:
    try:
        st = os.stat(p)
    except OSError:
        return None
    return (st.st_dev, st.st_ino)


def _matches(rel: str, patterns: Iterable[str]) -> bool:
    parts = rel.split("/")
    for pat in patterns:
        pp = pat.split("/")
        if len(pp) == len(parts) and all(fnmatch.fnmatchcase(a, b) for a, b in zip(parts, pp)):
            return True
    return False


def check_outputs(inputs: Mapping[str, Sequence[str | Path]], outputs: Sequence[Output]) -> None:
    """Refuse (one line, before any work) an output that is, or would overwrite, an input.

    Every input path is expanded with :func:`read_set` (a folder to its files). A file
    output is refused when it resolves to an input (same real path or same inode: symbolic
    and hard links), lies inside an input folder (a bag folder, a folder of logs), or
    exists and is not a regular file (:func:`require_regular_target`). A folder output is
    refused when it is an input file, is or lies inside an input folder, exists and is not
    a folder, or when an input file lies in it under one of the names the command writes
    there (``Output.names``).

    Parameters
    ----------
    inputs : mapping of str to sequence of paths
        What the command reads, by the flag or argument that names it.
    outputs : sequence of Output
        What it writes (``path`` empty: not written).

    Raises
    ------
    InputError
        Naming the output's flag and path and the input it collides with.
    """
    files: list[tuple[str, str, Path]] = []  # (flag, as given, real path)
    folders: list[tuple[str, str, Path]] = []
    for flag, paths in inputs.items():
        for given in paths:
            if given is None or str(given) == "":
                continue
            for r in read_set(given):
                (folders if r.is_dir() else files).append((flag, str(given), r))
    ids: dict[Any, tuple[str, str]] = {}
    for flag, given, r in files:
        i = _ident(r)
        if i is not None:
            ids.setdefault(i, (flag, given))
    for o in outputs:
        if not o.path:
            continue
        if o.folder:
            _check_folder_output(o, files, folders)
        else:
            _check_file_output(o, files, folders, ids)


def _named(flag: str, given: str, r: Path) -> str:
    """An input as the message names it: its flag, the path given and, when it differs, the real path."""
    return f"{flag} {given}" + (f" ({r})" if str(r) != str(_real(given)) else "")


def _inside(child: Path, parent: Path) -> bool:
    return child == parent or parent in child.parents


def _check_file_output(o: Output, files: Sequence[tuple[str, str, Path]], folders: Sequence[tuple[str, str, Path]],
                       ids: Mapping[Any, tuple[str, str]]) -> None:
    """Refuse a file output that is an input (its real path or, for a link, its inode), lies
    inside an input folder, or exists and is not a regular file."""
    real = _real(o.path)
    label = f"{o.flag} {o.path}"
    for flag, given, r in files:
        if r == real:
            raise InputError(f"{label}: is also an input ({_named(flag, given, r)}); it would be overwritten: write to another file")
    hit = ids.get(_ident(real)) if real.exists() else None
    if hit is not None:
        raise InputError(f"{label}: is the same file as the input {hit[0]} {hit[1]} (a link to it); it would be overwritten: write to another file")
    for flag, given, r in folders:
        if _inside(real, r):
            raise InputError(f"{label}: lies inside the input folder {flag} {given}; write outside it")
    require_regular_target(real, label)


def _check_folder_output(o: Output, files: Sequence[tuple[str, str, Path]], folders: Sequence[tuple[str, str, Path]]) -> None:
    """Refuse a folder output that is an input file, is or lies inside an input folder,
    exists and is not a folder, holds something other than a regular file under a name the
    command writes, or holds an input under such a name."""
    real = _real(o.path)
    label = f"{o.flag} {o.path}"
    for flag, given, r in files:
        if r == real:
            raise InputError(f"{label}: is an input file ({flag} {given}), not an output folder")
    for flag, given, r in folders:
        if _inside(real, r):
            raise InputError(f"{label}: " + ("is" if real == r else "lies inside") + f" the input folder {flag} {given}; write the outputs outside it")
    if real.exists() and not real.is_dir():
        try:
            mode = os.stat(real).st_mode
        except OSError:
            mode = 0
        raise InputError(f"{label}: is {_kind(mode) if not stat.S_ISREG(mode) else 'a file'}, not a folder")
    if real.is_dir():  # what is already there under the names written: regular files only
        for pat in o.names:
            for hit in sorted(glob.glob(glob.escape(str(real)) + "/" + pat))[:10_000]:
                require_regular_target(hit, f"{label}: {Path(hit).relative_to(real).as_posix()}")
    for flag, given, r in files:
        if _inside(r, real) and r != real and _matches(r.relative_to(real).as_posix(), o.names):
            raise InputError(f"{label}: the input {_named(flag, given, r)} lies in this folder under a name the command writes there "
                             f"({', '.join(o.names)}); it would be overwritten: choose another folder")


__all__ = ["atomic_path", "atomic_write", "write_text_atomic", "remove_pending", "Terminated", "Output", "check_outputs", "read_set",
           "require_regular_target"]
