"""Progress on stderr (skidsteer/progress.py): never on stdout, plain lines off a terminal
(at most one per interval, the final count once), a tqdm bar on one that ends full,
silenced by SKIDSTEER_PROGRESS=0; FirstUse starts its clock with the work, Phases gives
each phase its own bar."""

from __future__ import annotations

import io

from skidsteer.progress import FirstUse, Phases, Progress


def test_a_finished_progress_bar_ends_full(monkeypatch):
    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    monkeypatch.setattr("sys.stderr", tty)
    monkeypatch.setenv("SKIDSTEER_PROGRESS", "1")
    q = Progress("fit", 100, every_s=0.0)
    q.update(48, "model evaluations")
    q.done()  # converged within 48 of up to 100 evaluations
    assert "48/48" in tty.getvalue() and "100%" in tty.getvalue()


def test_progress_goes_to_stderr_only_plain_lines_off_a_terminal_and_a_tqdm_bar_on_one(capsys, monkeypatch):
    monkeypatch.delenv("SKIDSTEER_PROGRESS", raising=False)
    p = Progress("convert", None, every_s=0.0, unit="messages read")
    p.update(5000)
    p.done()
    out, err = capsys.readouterr()
    assert out == "" and err == "convert: 5000 messages read (00:00)\n"

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    monkeypatch.setattr("sys.stderr", tty)
    q = Progress("fit", 10, every_s=0.0)
    q.update(4, "model evaluations")
    q.update(10)
    q.done()
    assert "\r" in tty.getvalue() and "10/10" in tty.getvalue()  # tqdm redraws one line in place
    assert capsys.readouterr().out == ""


def test_progress_off_a_terminal_ends_with_the_final_count_once_it_has_printed(capsys, monkeypatch):
    monkeypatch.delenv("SKIDSTEER_PROGRESS", raising=False)
    p = Progress("sweep x stage 1", 4, every_s=0.0)
    p.update(1, "done")
    p.every = 3600.0  # the next updates fall between two lines
    p.update(3, "done")
    p.update(4, "done")
    p.done()
    lines = capsys.readouterr().err.splitlines()
    assert [ln.split(" done")[0] for ln in lines] == ["sweep x stage 1: 1/4", "sweep x stage 1: 4/4"]
    quiet = Progress("short", 4)  # never printed (shorter than its interval): stays quiet at the end
    quiet.update(4)
    quiet.done()
    assert capsys.readouterr().err == ""


def test_skidsteer_progress_0_silences_it_unless_forced(capsys, monkeypatch):
    monkeypatch.setenv("SKIDSTEER_PROGRESS", "0")
    p = Progress("quiet", 3, every_s=0.0)
    p.update(1)
    p.done()
    assert capsys.readouterr().err == ""
    f = Progress("loud", 3, force=True, every_s=0.0)
    f.update(2, "steps")
    assert capsys.readouterr().err.startswith("loud: 2/3 steps (")


def test_a_count_beyond_the_total_is_shown_as_the_total(capsys, monkeypatch):
    monkeypatch.delenv("SKIDSTEER_PROGRESS", raising=False)
    p = Progress("x", 4, every_s=0.0)
    p.update(9)
    assert capsys.readouterr().err.startswith("x: 4/4 (")


def test_first_use_makes_its_bar_at_the_first_update_only(capsys, monkeypatch):
    monkeypatch.delenv("SKIDSTEER_PROGRESS", raising=False)
    made = []
    f = FirstUse(lambda: made.append(1) or Progress("late", 2, every_s=0.0))
    f.done()  # never used: nothing made, nothing printed
    assert made == [] and capsys.readouterr().err == ""
    f.update(1)
    f.update(2)
    assert made == [1]
    assert capsys.readouterr().err.splitlines()[0].startswith("late: 1/2")


def test_phases_end_the_bar_before_them_and_each_phase_at_its_end(capsys, monkeypatch):
    monkeypatch.delenv("SKIDSTEER_PROGRESS", raising=False)

    class Bar:
        ended = False

        def done(self):
            self.ended = True

    solver = Bar()
    ph = Phases("fit", every_s=0.0, before={"scoring": solver})
    ph("scoring", 0, 2, "windows")
    assert solver.ended and "scoring" in ph.bars
    ph("scoring", 2, 2, "windows")
    ph("reading", 1, 1, "rows")
    lines = capsys.readouterr().err.splitlines()
    assert [ln.split(" (")[0] for ln in lines] == ["fit: scoring: 0/2 steps windows", "fit: scoring: 2/2 steps windows", "fit: reading: 1/1 steps rows"]
