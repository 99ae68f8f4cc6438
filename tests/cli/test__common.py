"""The commands' shared pieces (skidsteer/commands/_common.py): number flags parsed with
their flag named in every refusal (NaN never a value, inf spelt as a straight line), seeds
within what numpy and OMPL take, reports printed as JSON or text, --out checked before
anything runs."""

from __future__ import annotations

import argparse
import io
import json
import math
import os

import pytest

from skidsteer.commands._common import SEED_MAX, emit, finite_arg, out_dir, parse_float_list, refuse_out, seed_type
from skidsteer.model.errors import InputError


def test_number_lists_take_inf_as_a_straight_line_and_refuse_nan_naming_the_flag():
    assert parse_float_list("0.5, straight,-inf, 2", "--radius") == [0.5, math.inf, -math.inf, 2.0]
    for text, why in (("1,nan", "--radius: NaN is not a value"), ("1,x", "--radius: 'x' is not a number"), (" , ", "--radius: no values given")):
        with pytest.raises(InputError, match=why):
            parse_float_list(text, "--radius")
    assert finite_arg("3.5", "--speed") == 3.5
    for bad in ("inf", "1,2"):
        with pytest.raises(InputError, match="--speed: expected one finite number"):
            finite_arg(bad, "--speed")


def test_seeds_are_whole_numbers_in_the_unsigned_32_bit_range():
    parse = seed_type(1)
    assert parse(" 7 ") == 7 and parse(str(SEED_MAX)) == SEED_MAX == 2**32 - 1
    for bad in ("0", str(SEED_MAX + 1), "1e30", "1.5"):
        with pytest.raises(argparse.ArgumentTypeError):
            parse(bad)
    p = argparse.ArgumentParser(prog="x", exit_on_error=False)
    p.add_argument("--seed", type=seed_type())
    with pytest.raises(argparse.ArgumentError, match=r"argument --seed: -1 is outside \[0, 4294967295\]"):
        p.parse_args(["--seed", "-1"])


def test_emit_prints_json_or_the_text_to_the_commands_stdout():
    out = io.StringIO()
    emit(argparse.Namespace(json=True, _stdout=out), {"x": math.inf, "status": "ok"}, "never")
    assert json.loads(out.getvalue()) == {"x": "inf", "status": "ok"}  # strict JSON: no bare Infinity
    out = io.StringIO()
    emit(argparse.Namespace(json=False, _stdout=out), {}, lambda: "text  \n\n")
    assert out.getvalue() == "text\n"


def test_out_is_made_or_refused_in_one_line(tmp_path):
    assert out_dir(argparse.Namespace(out=None)) is None
    d = tmp_path / "a" / "b"
    assert out_dir(argparse.Namespace(out=str(d))) == d and d.is_dir()
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InputError, match=f"--out {f}/sub: cannot create directory"):
        out_dir(argparse.Namespace(out=str(f / "sub")))
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        with pytest.raises(InputError, match="not writable"):
            out_dir(argparse.Namespace(out=str(ro)))
    with pytest.raises(InputError, match="--out x: nothing to write"):
        refuse_out(argparse.Namespace(out="x"), "nothing to write")
    refuse_out(argparse.Namespace(out=None), "nothing to write")
