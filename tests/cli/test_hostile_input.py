"""Hostile input to every command (issue 11): one line and exit 2 for what the user did,
exit 3 for a bug, no traceback, no hang, and never a partial file at an output path.

In-process (``skidsteer.cli.main``) wherever possible; real subprocesses only for signals
and concurrent runs. Fixtures are made here (small simulated logs, broken files).
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from skidsteer.cli import EXIT_INTERNAL, main
from skidsteer.model.measurement.logs import read_log, write_log

ROOT = Path(__file__).resolve().parents[2]
MODEL = ["--vehicle", "pioneer3at", "--terrain", "vinyl"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def json_error_only(out: str) -> bool:
    """With ``--json``, stdout of a refused run is one JSON error object and nothing else."""
    obj = json.loads(out)
    return isinstance(obj, dict) and obj.get("status") == "bad_input" and obj.get("exit_status") == 2


def one_line(err: str) -> bool:
    """One error line (progress lines of a long command aside) and no traceback."""
    errors = [s for s in err.strip().splitlines() if ": error:" in s or "internal error" in s]
    return len(errors) == 1 and "Traceback" not in err


def no_leftovers(d: Path) -> list[str]:
    """Temporary files of the atomic writers left in ``d`` (must be none)."""
    return [p.name for p in d.rglob("*.part")]


@pytest.fixture(scope="module")
def log(simulated_log):
    """The 14 s Fig. 18 run (an arc with the outer drive at its limit), with noise."""
    return simulated_log("", seed=2, prog="fig18")[0]


def _variant(src: Path, dst: Path, change) -> Path:
    L = read_log(src)
    cols = {c: np.array(L[c], float) for c in L.columns if c in L.data}
    change(cols)
    write_log(dst, cols, dict(L.meta))
    return dst


def _zero(c):
    for k in c:
        if k != "t":
            c[k][:] = 0.0
    c["cmd_radius"][:] = np.inf


def _still(c):  # the robot never moves, but the drives draw current
    for k in ("omega_l", "omega_r", "x", "y", "heading", "cmd_v"):
        c[k][:] = 0.0
    c["i_l"][:] = 0.5
    c["i_r"][:] = 0.5


def _nan_every_other(c):
    for k in ("omega_l", "i_l"):
        c[k][::2] = np.nan


# --- no usable sample: compare, fit and diagnose refuse alike --------------------------


@pytest.mark.parametrize("cmd", ["compare", "fit", "diagnose"])
@pytest.mark.parametrize(
    "change,extra",
    [(_zero, []), (_still, []), (_nan_every_other, []), (None, ["--v-still", "1e9"]), (None, ["--filter-window", "100"]),
     (None, ["--filter-window", "1e9"]), (None, ["--filter-window", "1e5"]), (None, ["--filter-window", "1e308"])],
    ids=["all-zero", "never-moves", "nan-every-other-row", "v-still-1e9", "window-100", "window-1e9", "window-1e5", "window-1e308"],
)
def test_no_usable_sample_is_a_clean_refusal(capsys, tmp_path, log, cmd, change, extra):
    f = _variant(log, tmp_path / "v.csv", change) if change else log
    code, out, err = run(capsys, cmd, f, *MODEL, *extra)
    assert code == 2 and one_line(err), err
    assert f.name in err  # the refusal names the file, for every command


# --- the terrain column, absurd magnitudes --------------------------------------------


@pytest.mark.parametrize("cmd", ["compare", "fit", "diagnose"])
@pytest.mark.parametrize("labels,match", [("ice", "says 'ice'"), ("lava", "says 'lava'"), ("vinyl|asphalt", "changes along")])
def test_terrain_column_is_never_ignored(capsys, tmp_path, log, cmd, labels, match):
    text = log.read_text().splitlines()
    k = next(i for i, s in enumerate(text) if not s.startswith("#"))
    rows = text[k + 1:]
    names = labels.split("|")
    lab = [names[min(j * len(names) // len(rows), len(names) - 1)] for j in range(len(rows))]
    f = tmp_path / "t.csv"
    f.write_text("\n".join(text[:k] + [text[k] + ",terrain"] + [r + "," + x for r, x in zip(rows, lab)]) + "\n")
    code, _, err = run(capsys, cmd, f, *MODEL)
    assert code == 2 and one_line(err) and match in err


def test_terrain_column_names_the_terrain_when_nothing_else_does(capsys, tmp_path, log):
    text = [s for s in log.read_text().splitlines() if not s.startswith("# terrain")]
    k = next(i for i, s in enumerate(text) if not s.startswith("#"))
    f = tmp_path / "t.csv"
    f.write_text("\n".join(text[:k] + [text[k] + ",terrain"] + [r + ",asphalt" for r in text[k + 1:]]) + "\n")
    code, out, _ = run(capsys, "compare", f, "--no-rollout", "--json")
    assert code == 0 and json.loads(out)["logs"][0]["terrain"] == "asphalt"


@pytest.mark.parametrize("cmd", ["compare", "fit", "diagnose"])
@pytest.mark.parametrize("col,value", [("i_l", 1e308), ("i_r", -1e300), ("omega_r", 1e6)])
def test_absurd_magnitudes(capsys, tmp_path, log, cmd, col, value):
    def big(c):
        c[col][len(c[col]) // 3:] = value

    f = _variant(log, tmp_path / "big.csv", big)
    code, _, err = run(capsys, cmd, f, *MODEL)
    assert code == 2 and one_line(err) and "implausible" in err and col in err


# --- model files: binary, malformed, out of range, another vehicle's fit ---------------


BAD_TOML = {
    "binary": bytes(range(256)) * 2,
    "utf16": "name = 'x'\n".encode("utf-16"),
    "malformed": b"r = { value = 0.1\n",
    "directory": None,
}


@pytest.fixture(params=sorted(BAD_TOML))
def bad_toml(request, tmp_path):
    p = tmp_path / f"{request.param}.toml"
    if BAD_TOML[request.param] is None:
        p.mkdir()
    else:
        p.write_bytes(BAD_TOML[request.param])
    return p


@pytest.mark.parametrize(
    "argv",
    [
        ["steady", "--speed", "0.5", "--radius", "1", "--vehicle", "{f}"],
        ["steady", "--speed", "0.5", "--radius", "1", "--terrain", "{f}"],
        ["check", "--speed", "0.5", "--radius", "2", "--params", "{f}"],
        ["calibrate", "--vehicle", "{f}"],
        ["reproduce", "--terrain", "{f}"],
        ["simulate", "--program", "{f}", "--out", "{d}/x.csv"],
        ["simulate", "{f}", "--program", "straight", "--out", "{d}/x.csv"],
        ["compare", "{log}", "--params", "{f}"],
        ["fit", "{log}", "--params", "{f}"],
        ["plan", "lab", "--params", "{f}"],
    ],
    ids=lambda a: " ".join(a[:1] + [x for x in a if x.startswith("--")][:2]),
)
def test_bad_toml_everywhere(capsys, tmp_path, log, bad_toml, argv):
    args = [a.format(f=bad_toml, d=tmp_path, log=log) for a in argv]
    code, _, err = run(capsys, *args)
    assert code == 2 and one_line(err) and bad_toml.name in err, err
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("value", ["nan", "-5", "0"])
@pytest.mark.parametrize("cmd", [["steady", "--speed", "0.5", "--radius", "1"], ["check", "--speed", "0.5", "--radius", "1"]])
def test_vehicle_limits_out_of_range(capsys, tmp_path, cmd, value):
    src = (ROOT / "scenarios" / "vehicles" / "pioneer3at.toml").read_text().splitlines()
    f = tmp_path / "v.toml"
    f.write_text("\n".join(f'P_total_max = {{ value = {value}, unit = "W" }}' if s.startswith("P_total_max") else s for s in src) + "\n")
    code, _, err = run(capsys, *cmd, "--vehicle", f)
    assert code == 2 and one_line(err) and "P_total_max" in err


@pytest.fixture()
def husky_params(tmp_path):
    f = tmp_path / "husky_fit.toml"
    f.write_text('[fit]\nvehicle = "husky-a200"\nterrain = "vinyl"\n\n[parameters]\nmu = { value = 0.5, unit = "1" }\nR_e = { value = 0.46, unit = "ohm" }\n')
    return f


@pytest.mark.parametrize(
    "argv",
    [["compare", "{log}"], ["steady", "--speed", "0.5", "--radius", "1"],
     ["check", "--speed", "0.5", "--radius", "2"], ["plan", "lab"], ["simulate", "--program", "straight", "--out", "{d}/x.csv"]],
    ids=lambda a: a[0],
)
def test_params_of_another_vehicle_are_refused(capsys, tmp_path, log, husky_params, argv):
    # the file names its vehicle: the commands take it from there, and a --vehicle that
    # names another one is refused (one line, exit 2, nothing written)
    args = [a.format(log=log, d=tmp_path) for a in argv] + ["--vehicle", "pioneer3at", "--params", str(husky_params)]
    code, _, err = run(capsys, *args)
    assert code == 2 and one_line(err) and "husky-a200" in err and "fitted on" in err
    assert not (tmp_path / "x.csv").exists()


# --- seeds and rates -------------------------------------------------------------------


@pytest.mark.parametrize("seed", ["-1", "-5", "1e30", "x", "4294967296", "1.5"])
def test_simulate_seed_refused(capsys, tmp_path, seed):
    code, _, err = run(capsys, "simulate", "--program", "straight", "--duration", "1", "--seed", seed, "--out", tmp_path / "x.csv")
    assert code == 2 and one_line(err) and "--seed" in err and not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("seed", ["0", "-5", "1e30"])
def test_plan_seed_refused(capsys, seed):
    # OMPL would silently use its default for seeds below 1: seed 1's route under another name
    code, _, err = run(capsys, "plan", "lab", "--seed", seed)
    assert code == 2 and one_line(err) and "--seed" in err


@pytest.mark.parametrize("seed", ["-3", "1e30", '"x"'])
def test_random_program_seed_in_toml_is_checked(tmp_path, seed):
    from skidsteer.model.errors import InputError
    from skidsteer.model.programs import program

    f = tmp_path / "r.toml"
    f.write_text(f"[random]\nduration = 5.0\nseed = {seed}\n")
    with pytest.raises(InputError, match="random.seed"):
        program(f)


@pytest.mark.parametrize("rate", ["1e-6", "0.1"])
def test_simulate_rate_too_low_for_a_log(capsys, tmp_path, rate):
    code, _, err = run(capsys, "simulate", "--program", "straight", "--duration", "5", "--rate", rate, "--out", tmp_path / "x.csv")
    assert code == 2 and one_line(err) and "--rate" in err and not (tmp_path / "x.csv").exists()


# --- user code: sys.exit, exceptions, NaN ------------------------------------------------


EFFECT = '''
import numpy as np
from skidsteer.model.effect_api import EffectBase


class Hostile(EffectBase):
    name = "hostile"
    explain = "misbehaves"
    params = {{}}

    def torques(self, ctx, values):
        {body}
'''


@pytest.mark.parametrize(
    "body,match",
    [
        ("import sys; sys.exit(7)", "called sys.exit(7)"),
        ("return 1 / 0, 0.0", "ZeroDivisionError"),
        ("x = np.full(np.size(ctx.t), np.nan); return x, x", "NaN"),
        ("x = np.zeros(np.size(ctx.t)); x[::2] = np.nan; return x, x", "NaN"),
        ("return 'a', 'b'", "hostile"),
    ],
    ids=["sys-exit", "raises", "nan-everywhere", "nan-half", "not-numbers"],
)
@pytest.mark.parametrize("cmd", ["compare", "fit"])
def test_user_effect_misbehaving(capsys, tmp_path, log, body, match, cmd):
    f = tmp_path / "eff.py"
    f.write_text(EFFECT.format(body=body))
    argv = [cmd, log, *MODEL, "--effects-from", f, "--effects", "hostile", "--json"]
    code, out, err = run(capsys, *argv)
    assert code == 2 and one_line(err) and match in err, err
    # never "converged", never "-100 %": only the --json error object (issue 25)
    obj = json.loads(out)
    assert (obj["status"], obj["message"], obj["exit_status"]) == ("bad_input", err.strip(), 2)
    assert set(obj) <= {"status", "message", "exit_status", "field", "file"}


def test_internal_error_is_one_line_exit_3_and_debug_shows_the_traceback(capsys, monkeypatch):
    import skidsteer.commands.steady as steady

    def boom(args):
        raise TypeError("unsupported operand")

    monkeypatch.setattr(steady, "run", boom)
    code, _, err = run(capsys, "steady", "--speed", "0.5", "--radius", "1")
    assert code == EXIT_INTERNAL and code not in (0, 1, 2) and one_line(err) and "internal error" in err and "SKIDSTEER_DEBUG" in err
    monkeypatch.setenv("SKIDSTEER_DEBUG", "1")
    code, _, err = run(capsys, "steady", "--speed", "0.5", "--radius", "1")
    assert code == EXIT_INTERNAL and "Traceback" in err


# --- outputs: unwritable, full, not a folder; nothing partial ---------------------------


@pytest.fixture()
def path_json(tmp_path):
    f = tmp_path / "wp.csv"
    f.write_text("x,y\n0,0\n1,0\n2,0.5\n3,1.5\n")
    return f


OUTPUTS = [
    ("simulate", ["simulate", "--program", "straight", "--duration", "2", "--out", "{o}/run.csv"]),
    ("simulate-plots", ["simulate", "--program", "straight", "--duration", "2", "--out", "{t}/run.csv", "--plots", "{o}"]),
    ("compare", ["compare", "{log}", "--no-rollout", "--out", "{o}"]),
    ("fit-out", ["fit", "{log}", "--free", "mu", "--max-nfev", "3", "--out", "{o}/p.toml"]),
    ("fit-plots", ["fit", "{log}", "--free", "mu", "--max-nfev", "3", "--plots", "{o}"]),
    ("check", ["check", "{log}", "--out", "{o}"]),
    ("plan", ["plan", "lab", "--time", "0.5", "--out", "{o}"]),
    ("profile", ["profile", "{wp}", "--nodes", "20", "--out", "{o}"]),
    ("pareto", ["pareto", "{wp}", "--points", "2", "--nodes", "20", "--out", "{o}"]),
    ("reproduce", ["reproduce", "--out", "{o}"]),
]


def _args(argv, o, t, log, wp):
    return [a.format(o=o, t=t, log=log, wp=wp) for a in argv]


@pytest.mark.parametrize("name,argv", OUTPUTS, ids=[n for n, _ in OUTPUTS])
@pytest.mark.parametrize("failure", ["read-only", "disk-full"])
def test_unwritable_output_is_one_line_and_leaves_nothing(capsys, monkeypatch, tmp_path, log, path_json, name, argv, failure):
    import skidsteer.model.fileio as fio

    o = tmp_path / "out"
    o.mkdir()
    if failure == "read-only":  # root ignores chmod: fail where the writer creates its file
        def create(p):
            raise PermissionError(errno.EROFS, "Read-only file system")

        monkeypatch.setattr(fio, "_create_exclusive", create)
    else:  # the bytes are written, then the disk is full when they are committed
        def replace(src, dst):
            raise OSError(errno.ENOSPC, "No space left on device")

        monkeypatch.setattr(fio.os, "replace", replace)
    code, out, err = run(capsys, *_args(argv, o, tmp_path, log, path_json))
    assert code == 2 and one_line(err), err
    assert ("Read-only" in err) if failure == "read-only" else ("No space" in err)
    assert list(o.iterdir()) == [], "nothing may appear at an output path"


@pytest.mark.parametrize("name,argv", [x for x in OUTPUTS if x[0] != "simulate"], ids=[n for n, _ in OUTPUTS if n != "simulate"])
def test_output_folder_that_is_a_file(capsys, tmp_path, log, path_json, name, argv):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code, _, err = run(capsys, *_args(argv, blocker / "sub", tmp_path, log, path_json))
    assert code == 2 and one_line(err)
    assert blocker.read_text() == "not a folder"


def test_interrupted_write_keeps_the_old_file_and_leaves_no_temporary(capsys, monkeypatch, tmp_path):
    import skidsteer.model.simulate as S

    out = tmp_path / "run.csv"
    out.write_text("previous run\n")
    calls = [0]
    real = S._fmt

    def slow_fmt(v):  # Ctrl-C half-way through writing the rows
        calls[0] += 1
        if calls[0] == 600:
            raise KeyboardInterrupt
        return real(v)

    monkeypatch.setattr(S, "_fmt", slow_fmt)
    code, _, err = run(capsys, "simulate", "--program", "straight", "--duration", "4", "--out", out)
    assert code == 130 and "interrupted" in err
    assert out.read_text() == "previous run\n" and no_leftovers(tmp_path) == []


def test_check_out_for_an_arc_is_refused(capsys, tmp_path):
    code, _, err = run(capsys, "check", "--speed", "0.5", "--radius", "2", "--out", tmp_path / "plots")
    assert code == 2 and one_line(err) and "--out" in err and not (tmp_path / "plots").exists()


def test_reproduce_writes_nothing_unless_asked(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(capsys, "reproduce", "--json")
    assert code == 0 and json.loads(out)["figures"] == [] and list(tmp_path.iterdir()) == []


def test_help_texts_point_to_the_repository_docs(capsys):
    from skidsteer.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.choices and isinstance(a.choices, dict))
    for name, p in sub.choices.items():
        text = p.format_help()
        assert "shared/" not in text, name
    assert (ROOT / "docs" / "measurement-log.md").exists()


# --- progress off a terminal -------------------------------------------------------------


def test_progress_off_a_terminal_prints_plain_lines_with_an_eta(capsys, monkeypatch):
    from skidsteer.commands._common import Progress

    monkeypatch.delenv("SKIDSTEER_PROGRESS", raising=False)
    p = Progress("fit", 10, every_s=0.0)
    p.update(2, "round 1")
    p.update(5, "round 2")
    p.done()
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 2 and "\r" not in err and "ETA" in lines[0] and lines[1].startswith("fit: 5/10")
    monkeypatch.setenv("SKIDSTEER_PROGRESS", "0")
    q = Progress("fit", 10, every_s=0.0)
    q.update(5)
    assert capsys.readouterr().err == ""


def test_progress_default_rate_off_a_terminal_is_low():
    from skidsteer.commands._common import Progress

    assert Progress("x", 5).every >= 10.0  # pytest's stderr is not a terminal


# --- real processes: signals and concurrent runs -----------------------------------------


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT))


@pytest.mark.parametrize("sig,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_while_the_log_is_written_leaves_no_partial_file(tmp_path, sig, status):
    """The signal arrives while the rows are being written (the temporary file exists):
    the old log stays as it was and the temporary file is removed."""
    out = tmp_path / "long.csv"
    out.write_text("previous run\n")
    p = subprocess.Popen([sys.executable, "-m", "skidsteer", "simulate", "--program", "mixed", "--duration", "120", "--rate", "1000",
                          "--out", str(out)], cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not no_leftovers(tmp_path) and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.002)
    assert p.poll() is None, "the run ended before its log was being written"
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == status, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert out.read_text() == "previous run\n" and no_leftovers(tmp_path) == []


@pytest.mark.parametrize("sig,status", [(signal.SIGINT, 130), (signal.SIGTERM, -signal.SIGTERM)])
def test_signal_while_simulating_writes_nothing(tmp_path, sig, status):
    """Before the write, Ctrl-C is "interrupted" (130) and SIGTERM ends the process at once
    (no delay in a long computation); either way nothing appears."""
    out = tmp_path / "long.csv"
    p = subprocess.Popen([sys.executable, "-m", "skidsteer", "simulate", "--program", "mixed", "--duration", "900", "--out", str(out)],
                         cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)  # simulating (a signal during the imports is handled alike: 130, or killed)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == status and not out.exists() and no_leftovers(tmp_path) == []


def test_concurrent_runs_with_the_same_out_leave_one_whole_run(tmp_path):
    out = tmp_path / "same.csv"
    cmds = [[sys.executable, "-m", "skidsteer", "simulate", "--program", prog, "--duration", "20", "--out", str(out)]
            for prog in ("straight", "mixed-short")]
    procs = [subprocess.Popen(c, cwd=tmp_path, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for c in cmds]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    refs = []
    for k, c in enumerate(cmds):  # each run alone, in-process (deterministic)
        ref = tmp_path / f"ref{k}.csv"
        assert main(c[3:-1] + [str(ref)]) == 0
        refs.append(ref.read_bytes())
    assert out.read_bytes() in refs and no_leftovers(tmp_path) == []


# --- sizes that would exhaust memory or time -----------------------------------------------


@pytest.mark.parametrize(
    "extra,match",
    [(["--duration", "1e9"], "steps"), (["--dt", "1e-9"], "steps"), (["--duration", "inf"], "--duration"),
     (["--noise", "omega=1e308"], "--noise"), (["--noise", "i=1e9"], "--noise")],
)
def test_simulate_sizes_and_levels_refused(capsys, tmp_path, extra, match):
    code, _, err = run(capsys, "simulate", "--program", "straight", "--out", tmp_path / "x.csv", *extra)
    assert code == 2 and one_line(err) and match in err and not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("window", ["1e-9", "0.01"])
def test_compare_charge_window_shorter_than_the_samples(capsys, log, window):
    code, _, err = run(capsys, "compare", log, "--no-rollout", "--window", window)
    assert code == 2 and one_line(err) and "--window" in err


# --- every field checked against its meaning (issue 21) --------------------------------

NON_PSD = """[fit]
vehicle = "pioneer3at"
terrain = "vinyl"

[parameters]
mu = { value = 0.5, unit = "1", stderr = 0.01 }
K = { value = 0.003, unit = "m", stderr = 0.0001 }

[uncertainty]
names = ["mu", "K"]
covariance = [[1e-4, 2e-6], [2e-6, 1e-8]]

[uncertainty.noise]
sigma_a = 0.3
rho1 = 0.3
q_a2s = 0.02
run_rel_sd = 0.05
n_runs = 3
"""


@pytest.mark.parametrize("argv", [["plan", "lab"], ["check", "--speed", "0.5", "--radius", "2"], ["compare", "{log}"]], ids=lambda a: a[0])
def test_a_covariance_no_distribution_has_is_a_clean_refusal(capsys, tmp_path, log, argv):
    f = tmp_path / "cal.toml"
    f.write_text(NON_PSD)
    model = ["--vehicle", "pioneer3at"] if argv[0] == "plan" else MODEL
    code, out, err = run(capsys, *[a.format(log=log) for a in argv], *model, "--params", f, "--json")
    assert code == 2 and one_line(err) and "not positive semi-definite" in err and "cal.toml" in err, err
    assert json_error_only(out), out


@pytest.mark.parametrize("argv", [["plan", "lab"], ["check", "--speed", "0.5", "--radius", "2"], ["compare", "{log}"]], ids=lambda a: a[0])
@pytest.mark.parametrize("effects, words", [
    ('names = ["no-load-curent"]\n[effects.values]\ni_0 = 0.1', "did you mean 'no-load-current'"),
    ('names = ["no-load-current"]\n[effects.values]\ni0 = 0.1', "did you mean 'i_0'"),
], ids=["effect", "parameter"])
def test_a_params_files_effects_are_checked_not_ignored(capsys, tmp_path, log, argv, effects, words):
    f = tmp_path / "cal.toml"
    f.write_text(f'[fit]\nvehicle = "pioneer3at"\nterrain = "vinyl"\n[parameters]\nmu = 0.5\n[effects]\n{effects}\n')
    model = ["--vehicle", "pioneer3at"] if argv[0] == "plan" else MODEL
    code, _, err = run(capsys, *[a.format(log=log) for a in argv], *model, "--params", f)
    assert code == 2 and one_line(err) and words in err, err


def test_a_sweep_with_a_correlation_beyond_one_is_refused_before_running(capsys, tmp_path):
    src = ROOT / "scenarios" / "sweeps" / "data" / "outdoor-asphalt-fit.toml"
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "outdoor-asphalt-fit.toml").write_text(src.read_text().replace("mu.K = 0.9604949195513439", "mu.K = 1.5"))
    spec = tmp_path / "s.toml"
    spec.write_text((ROOT / "scenarios" / "sweeps" / "route-uncertainty.toml").read_text())
    code, _, err = run(capsys, "sweep", spec, "--out", tmp_path / "out", "--json")
    assert code == 2 and one_line(err) and "mu.K = 1.5 is outside [-1, 1]" in err, err
    assert not (tmp_path / "out" / "results.jsonl").exists()


@pytest.mark.parametrize("argv, words", [
    (["--vehicle", "husky-a200", "--terrain", "ice"], "vehicle 'husky-a200' is not that robot"),
    (["--vehicle", "pioneer3at", "--terrain", "asphalt"], "terrain 'asphalt' is another floor"),
])
def test_calibrate_only_the_chapters_robot_on_its_floor(capsys, argv, words):
    code, out, err = run(capsys, "calibrate", *argv, "--json")
    assert code == 2 and one_line(err) and words in err and "skidsteer fit" in err, err
    assert json_error_only(out), out


def test_a_print_in_a_user_effect_does_not_land_in_json_stdout(capsys, tmp_path, log):
    f = tmp_path / "chatty.py"
    f.write_text(EFFECT.format(body="print('hello from the effect'); z = np.zeros(np.size(ctx.t)); return z, z")
                 .replace("import numpy as np", "import numpy as np\nprint('imported')"))
    code, out, err = run(capsys, "compare", log, *MODEL, "--effects-from", f, "--effects", "hostile", "--json")
    assert code == 0, err
    json.loads(out)  # one JSON object, nothing else
    assert "hello from the effect" in err and "imported" in err


def test_diagnose_on_all_zero_currents_refuses_naming_the_columns(capsys, tmp_path, log):
    def zero_currents(c):
        c["i_l"][:] = 0.0
        c["i_r"][:] = 0.0

    f = _variant(log, tmp_path / "z.csv", zero_currents)
    code, out, err = run(capsys, "diagnose", f, *MODEL, "--json")
    assert code == 2 and one_line(err) and "i_l, i_r are 0 in every row" in err, err
    assert json_error_only(out), out
