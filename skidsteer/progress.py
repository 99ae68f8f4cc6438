"""Progress of long computations on stderr (never on stdout, where ``--json`` goes)."""

from __future__ import annotations

import os
import sys
import time
from typing import Any


class Progress:
    """Progress on stderr for anything longer than a few seconds, with an ETA.

    On a terminal: a tqdm bar, redrawn at most twice a second. Otherwise (a log file, CI):
    a plain line (tqdm's text) at most every ``every_s`` seconds (30 by default), because
    tqdm itself joins its updates with carriage returns into one ever-growing line of a
    file. ``SKIDSTEER_PROGRESS=0`` silences it; ``total`` None counts without an end.

    Parameters
    ----------
    label : str
        What progresses (the start of each line).
    total : int or None
        The number of steps.
    force : bool
        Show it even with ``SKIDSTEER_PROGRESS=0``.
    every_s : float, optional
        Least time between two lines [s] (default 0.5 on a terminal, else 30).
    unit : str
        What a step is (``"messages read"``), shown after the count.
    """

    def __init__(self, label: str, total: int | None, force: bool = False, every_s: float | None = None, unit: str = "") -> None:
        self.label, self.total, self.unit = label, (None if total is None else max(total, 1)), unit
        self.tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
        self.enabled = force or os.environ.get("SKIDSTEER_PROGRESS", "1") != "0"
        self.every = every_s if every_s is not None else (0.5 if self.tty else 30.0)
        self.t0 = self.last = time.monotonic()
        self.bar: Any = None
        self.state: tuple[int, str] = (0, "")
        self.printed: int | None = None  # the count of the last plain line

    def _line(self, done: int, note: str, now: float) -> str:
        from tqdm import tqdm

        total = "/{total_fmt}" if self.total else ""
        eta = ", ETA {remaining})" if self.total and done < self.total else ")"
        note = note.replace("{", "{{").replace("}", "}}")
        fmt_ = "{desc}: {n_fmt}" + total + (f" {self.unit}" if self.unit else "") + note + " ({elapsed}" + eta
        return tqdm.format_meter(done, self.total, now - self.t0, prefix=self.label, bar_format=fmt_)

    def update(self, done: int, note: str = "") -> None:
        """Report ``done`` steps of ``total`` (an absolute count) with a short ``note``."""
        if not self.enabled:
            return
        done = done if self.total is None else min(done, self.total)
        if self.tty:
            if self.bar is None:
                from tqdm import tqdm

                self.bar = tqdm(total=self.total, desc=self.label, unit=f" {self.unit}" if self.unit else "it", file=sys.stderr,
                                mininterval=self.every, leave=True, dynamic_ncols=True)
            self.bar.set_postfix_str(note, refresh=False)
            self.bar.update(done - self.bar.n)
            return
        self.state = (done, note)
        now = time.monotonic()
        if now - self.last < self.every:
            return
        self._write(now)

    def _write(self, now: float) -> None:
        done, note = self.state
        self.last, self.printed = now, done
        sys.stderr.write(self._line(done, f" {note}" if note else "", now) + "\n")
        sys.stderr.flush()

    def done(self) -> None:
        """End the progress: a terminal's bar stays on its own line; off a terminal, a run
        long enough to have printed a line ends with a line of its final count."""
        # the work is done: a total that was an upper bound (an evaluation budget a fit did not
        # need) becomes the count reached, so the bar ends at 100 %, never at 48 %
        if self.bar is not None:
            if self.bar.total and self.bar.n and self.bar.n < self.bar.total:
                self.bar.total = self.bar.n
                self.bar.refresh()
            self.bar.close()
            self.bar = None
        elif self.printed is not None and self.printed != self.state[0]:
            if self.total and 0 < self.state[0] < self.total:
                self.total = self.state[0]
            self._write(time.monotonic())


class FirstUse:
    """A :class:`Progress` made at its first ``update``, so its clock and ETA start with the
    work, not when it was set up.

    Parameters
    ----------
    make : callable
        ``make()`` -> Progress.
    """

    def __init__(self, make: Any) -> None:
        self.make, self.bar = make, None

    def update(self, done: int, note: str = "") -> None:
        """Report ``done`` steps (:meth:`Progress.update`), making the bar first."""
        if self.bar is None:
            self.bar = self.make()
        self.bar.update(done, note)

    def done(self) -> None:
        """End it (:meth:`Progress.done`), when it was made."""
        if self.bar is not None:
            self.bar.done()


class Phases:
    """One :class:`Progress` per phase of a computation told ``(phase, k, n, what)``: made
    when the phase first reports (``k = 0`` as it begins), ended at ``k = n``.

    Parameters
    ----------
    label : str
        The start of each bar's label (``"fit"`` gives ``"fit: scoring"``).
    every_s : float, optional
        :class:`Progress`'s least time between two lines.
    before : dict of str to object, optional
        Something with ``done()`` to end when a phase begins (the solver's bar, ended when
        scoring starts).
    """

    def __init__(self, label: str, every_s: float | None = None, before: dict[str, Any] | None = None) -> None:
        self.label, self.every, self.before, self.bars = label, every_s, dict(before or {}), {}

    def __call__(self, phase: str, k: int, n: int, what: str) -> None:
        """Report step ``k`` of the phase's ``n`` with a note ``what``."""
        if phase in self.before:
            self.before.pop(phase).done()
        if phase not in self.bars:
            self.bars[phase] = Progress(f"{self.label}: {phase}", n, every_s=self.every, unit="steps")
        self.bars[phase].update(k, what)
        if k >= n:
            self.bars[phase].done()


__all__ = ["Progress", "FirstUse", "Phases"]
