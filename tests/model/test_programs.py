"""Program files: every key checked against the schema (a misspelt key is refused with the
nearest valid name, not ignored with its default used), and a program is either segments
or [random], never both silently."""

import math

import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.programs import available_programs, program, program_from_dict

SEG = {"duration": 2.0, "speed": 0.5, "radius": 1.0}


@pytest.mark.parametrize(
    "data, where, near",
    [
        ({"segments": [{"duration": 2.0, "speed": 0.5, "radus": 1.0}]}, "segments[0]", "radius"),
        ({"accell": 2.0, "segments": [SEG]}, "", "accel"),
        ({"segment": [SEG]}, "", "segments"),
        ({"random": {"duraton": 30.0}}, "[random]", "duration"),
        ({"random": {"speed_mx": 0.5}}, "[random]", "speed_max"),
    ],
)
def test_misspelt_keys_are_refused_with_the_nearest_name(data, where, near):
    with pytest.raises(InputError) as e:
        program_from_dict(data, "prog.toml")
    msg = str(e.value)
    assert msg.startswith("prog.toml") and where in msg and f"did you mean {near!r}" in msg


def test_an_unrelated_key_lists_the_valid_ones():
    with pytest.raises(InputError, match=r"unknown key 'zzz'; known: .*segments"):
        program_from_dict({"zzz": 1, "segments": [SEG]}, "p.toml")


def test_segments_and_random_together_are_refused():
    # before, [random] won and the segments were dropped without a word
    with pytest.raises(InputError, match="both 'segments' and a \\[random\\]"):
        program_from_dict({"segments": [SEG], "random": {"duration": 20.0}}, "p.toml")


def test_valid_programs_still_load():
    for name in available_programs():
        assert program(name).duration > 0
    p = program_from_dict({"name": "x", "description": "d", "accel": 0.5, "segments": [SEG, {"duration": 1.0, "speed": 0.0}]})
    assert p.accel == 0.5 and p.segments[1].radius == math.inf
