"""The model flags of the log commands (skidsteer/commands/_logmodel.py): the log's metadata
names its vehicle and terrain unless a flag overrides it; --effects adds effects with their
values (NAME=VALUE set, a bare name keeps a parameter file's value); the derivative filter
and standstill threshold are refused when not physical."""

from __future__ import annotations

import argparse

import pytest

from skidsteer.commands._logmodel import add_log_model_arguments, effects_and_values, filter_from, models_for
from skidsteer.model.errors import InputError


def _args(*argv):
    p = argparse.ArgumentParser()
    add_log_model_arguments(p)
    return p.parse_args(list(argv))


def test_the_logs_metadata_names_the_model_unless_a_flag_overrides_it():
    meta = {"vehicle": "husky-a200", "terrain": "asphalt"}
    v, t = models_for(_args(), meta, "log.csv")
    assert v.name == "husky-a200" and t.name == "asphalt"
    v, t = models_for(_args("--vehicle", "pioneer3at", "--terrain", "vinyl"), meta, "log.csv")
    assert v.name == "pioneer3at" and t.name == "vinyl"
    v, t = models_for(_args(), {}, "log.csv")
    assert v.name == "pioneer3at" and t.name == "vinyl"  # the defaults


def test_effects_come_with_their_values():
    effects, vals = effects_and_values(_args("--effects", "no-load-current=0.4"))
    assert [e.name for e in effects] == ["no-load-current"] and vals == {"i_0": 0.4}
    none, nv = effects_and_values(_args())
    assert none == [] and nv == {}


def test_the_filter_and_the_standstill_threshold_must_be_physical():
    filt, v_still = filter_from(_args("--filter-window", "0.2", "--v-still", "0.01"))
    assert filt.window_s == 0.2 and v_still == 0.01
    with pytest.raises(InputError, match="--filter-window 0.0: must be positive"):
        filter_from(_args("--filter-window", "0"))
    with pytest.raises(InputError, match="--v-still -0.1: must be >= 0"):
        filter_from(_args("--v-still", "-0.1"))
    with pytest.raises(InputError, match="--filter-window: NaN is not a value"):
        filter_from(_args("--filter-window", "nan"))
