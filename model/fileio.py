"""Files that appear whole or not at all.

Every file a command writes (logs, parameter files, plots, JSON, bags) goes through
:func:`atomic_write` or :func:`atomic_path`: the bytes go to a temporary file in the same
folder, which is renamed onto the target only when writing finished. An interrupted, failed
or concurrent run therefore never leaves a partial file at the output path (``os.replace`` is
atomic on POSIX and Windows within one file system).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import secrets
from pathlib import Path
from typing import IO, Iterator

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
    import signal
    import threading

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


__all__ = ["atomic_path", "atomic_write", "write_text_atomic", "remove_pending", "Terminated"]
