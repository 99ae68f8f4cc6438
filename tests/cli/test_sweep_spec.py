"""A sweep's spec (skidsteer/sweeps/sweep_spec.py): every problem a spec can have is refused with one
line naming the file, the key and the value (exit 2) before anything runs; paths resolve
beside the spec; the embedded specs load; logs group by robot and day."""

from __future__ import annotations

from pathlib import Path

import pytest

from skidsteer import cli
from skidsteer.model.errors import InputError
from skidsteer.sweeps.sweep_spec import available_specs, load_spec, log_groups, spec_input_files
from skidsteer.sweeps.sweep_tasks import expand

REPO = Path(__file__).resolve().parents[2]


def _write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "body, needle",
    [
        ('[sweep]\ntask = "check"\n[set]\nspeed = 0.2\nradius = 1.0\ncolour = "red"\n', "unknown key(s) colour"),
        ('[sweep]\ntask = "check"\n[set]\nspeed = 0.2\n[grid]\nradius = []\n', "radius is an empty list"),
        ('[sweep]\ntask = "check"\n[set]\nspeed = 0.2\nradius = 1.0\nparams = "nope.toml"\n', "nope.toml: no such file"),
        ('[sweep]\ntask = "dance"\n', "task 'dance'"),
        ('[sweep]\ntask = "plan"\n[grid]\nmap = ["lab", "atlantis"]\n', "atlantis"),
        ('[sweep]\ntask = "plan"\n[set]\nseed = "one"\n', "'one' is not an integer"),
        ('[sweep]\ntask = "check"\n[set]\nspeed = 0.2\n', "needs radius"),
        ('[sweep]\ntask = "fit"\n[set]\nlogs = "."\n', "no *.csv logs"),
        ('[sweep]\ntask = "check"\n[gird]\n', "unknown section(s) gird"),
        ('[sweep]\ntask = "check"\n[set]\nspeed = 0.2\nradiuss = 1.0\n', "did you mean 'radius'"),
    ],
)
def test_bad_spec_refused_before_anything_runs(tmp_path, capsys, body, needle):
    spec = _write(tmp_path, "bad.toml", body)
    out = tmp_path / "out"
    code = cli.main(["sweep", str(spec), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err
    assert not out.exists()  # nothing ran, nothing written


def test_embedded_specs_load(tmp_path, monkeypatch):
    assert {"route-uncertainty", "planner-benchmark", "fleet-fit"} <= set(available_specs())
    ru = load_spec("route-uncertainty")
    assert len(expand(ru)) == 3 and ru.samples["n"] == 100
    pb = load_spec("planner-benchmark")
    assert len(expand(pb)) == 2 * 2 * 3 * (2 * 2 + 1) + 2 * 3 and pb.arena  # tests/cli/test_sweep_tasks.py
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="fleet-logs: no such file or folder"):
        load_spec("fleet-fit")




@pytest.mark.parametrize("body, needle", [
    ('[sweep]\ntask = "plan"\n[set]\nmap = "lab"\n[samples]\nn = 3\n', "[samples] is for task route-uncertainty, not plan"),
    ('[sweep]\ntask = "check"\narena = true\n[set]\nspeed = 0.2\nradius = 1.0\n', "arena must be true or false, and only for task plan"),
    ('[sweep]\ntask = "check"\n[set]\nspeed = inf\nradius = 1.0\n', "inf must be finite"),
    ('[sweep]\ntask = "check"\n[set]\nspeed = 0.2\n[grid]\nspeed = [0.1]\nradius = [1.0]\n', "speed in both [set] and [grid]"),
    ('[sweep]\ntask = "check"\n[set]\nspeed = 0.2\n[grid]\nradius = 1.0\n', "[grid] radius must be a list"),
    ('[sweep]\ntask = "route-uncertainty"\n[set]\nparams = "fit.toml"\n[samples]\nn = 0\n', "[samples] n must be an integer >= 1"),
    ('[sweep]\ntask = "route-uncertainty"\n[set]\nparams = "fit.toml"\n[grid]\nnodes = [10, 20]\n[samples]\nn = 2\n', "takes one fit and one profile setting"),
    ('[sweep]\ntask = "check"\n[set]\nspeed = 0.2\nradius = 1.0\nfriction = "sticky"\n', "friction 'sticky'"),
    ('[sweep\ntask = "check"\n', "not valid TOML"),
])
def test_more_bad_specs_are_one_line_errors_naming_the_key(tmp_path, body, needle):
    (tmp_path / "fit.toml").write_text((REPO / "scenarios" / "sweeps" / "data" / "outdoor-asphalt-fit.toml").read_text())
    spec = _write(tmp_path, "bad.toml", body)
    with pytest.raises(InputError) as e:
        load_spec(spec)
    msg = str(e.value)
    assert needle in msg and str(spec) in msg and "\n" not in msg, msg


def test_a_name_that_is_neither_a_file_nor_embedded_lists_the_embedded_specs(tmp_path):
    with pytest.raises(InputError, match="no such spec file, and not an embedded spec .known: .*planner-benchmark"):
        load_spec(tmp_path / "absent")


def test_relative_paths_resolve_beside_the_spec_and_infinite_radius_is_a_straight_line(tmp_path, monkeypatch):
    d = tmp_path / "specs"
    d.mkdir()
    (d / "fit.toml").write_text((REPO / "scenarios" / "sweeps" / "data" / "outdoor-asphalt-fit.toml").read_text())
    spec = load_spec(_write(d, "s.toml", '[sweep]\ntask = "check"\n[set]\nparams = "fit.toml"\nspeed = 0.2\n[grid]\nradius = [1.0, inf]\n'))
    monkeypatch.chdir(tmp_path)  # not the spec's folder: the path is still the one beside the spec
    assert spec.fixed["params"] == str((d / "fit.toml").resolve())
    assert spec.grid["radius"] == (1.0, float("inf")) and spec.name == "s" and spec.task == "check"
    files = spec_input_files(spec)
    assert files[0] == str(d / "s.toml") and str((d / "fit.toml").resolve()) in files


def test_a_specs_map_files_are_its_inputs(tmp_path):
    spec = load_spec(_write(tmp_path, "p.toml", '[sweep]\ntask = "plan"\n[grid]\nmap = ["lab"]\n'))
    assert any(Path(f).name == "lab.toml" for f in spec_input_files(spec))


def test_logs_group_by_metadata_else_by_folders(tmp_path):
    a = tmp_path / "r1" / "d1" / "a.csv"
    b = tmp_path / "r1" / "d2" / "b.csv"
    c = tmp_path / "elsewhere" / "c.csv"
    for f in (a, b, c):
        f.parent.mkdir(parents=True, exist_ok=True)
    a.write_text("t\n0\n")
    b.write_text("t\n0\n")
    c.write_text("# robot: r2\n# date: 2026-12-01\nt\n0\n")  # metadata name the group, not the folders
    assert log_groups(str(tmp_path)) == {("r1", "d1"): [str(a)], ("r1", "d2"): [str(b)], ("r2", "2026-12-01"): [str(c)]}
    assert log_groups([str(a), str(b)]) == {("r1", "d1"): [str(a)], ("r1", "d2"): [str(b)]}
