"""CSV time stamps in ns, us or ms (ROS stamps) and epoch times: converted with a repair
note or refused in one line, never a crash."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer.model.errors import InputError
from skidsteer.model.logs import read_log

N = 300


def _write(path, t_cells):
    w = np.sin(np.arange(N) / 30.0).tolist()
    lines = ["t,omega_l,omega_r,i_l,i_r"] + [f"{c},{w[k]!r},{w[k]!r},{w[k]!r},{w[k]!r}" for k, c in enumerate(t_cells)]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("unit,div", [("ns", 10**9), ("us", 10**6), ("ms", 10**3)])
def test_epoch_stamps_in_units(tmp_path, unit, div):
    start_ns = 1_700_000_000_020_000_000
    cells = [str((start_ns + k * 10_000_000) // (10**9 // div)) for k in range(N)]
    log = read_log(_write(tmp_path / f"{unit}.csv", cells))
    # exact: 10 ms steps from 0, not the float64 rounding of a 1.7e18 stamp (256 ns)
    np.testing.assert_allclose(log.t, np.arange(N) * 0.01, rtol=0, atol=1e-12)
    assert log.meta["time_offset_s"] == "1700000000.020000000"
    rep = [r for r in log.repairs if r.rule == "time-unit"][0]
    assert f"in {unit}" in rep.detail and "time_offset_s" in rep.detail and rep.action == "converted"


def test_epoch_seconds_shifted_relative_ms_converted(tmp_path):
    log = read_log(_write(tmp_path / "s.csv", [f"{1700000000.02 + k * 0.01:.3f}" for k in range(N)]))
    np.testing.assert_allclose(log.t, np.arange(N) * 0.01, atol=1e-9)
    assert log.meta["time_offset_s"].startswith("1700000000.02")
    log = read_log(_write(tmp_path / "ms.csv", [str(10 * k) for k in range(N)]))  # 10 ms steps from 0
    np.testing.assert_allclose(log.t, np.arange(N) * 0.01, atol=1e-12)
    assert "time_offset_s" not in log.meta


def test_seconds_untouched(tmp_path):
    log = read_log(_write(tmp_path / "ok.csv", [repr(k * 0.01) for k in range(N)]))
    assert not any(r.rule == "time-unit" for r in log.repairs)


def test_implausible_time_is_one_line(tmp_path):
    with pytest.raises(InputError, match=r"column 't' .* not a time in s, ms, us or ns") as e:
        read_log(_write(tmp_path / "bad.csv", [repr(k * 1e12) for k in range(N)]))
    assert "\n" not in str(e.value)


def test_compare_on_ros_stamps_exits_2_or_runs(tmp_path, capsys):
    from skidsteer.cli import main

    start_ns = 1_700_000_000_020_000_000
    p = _write(tmp_path / "ros.csv", [str(start_ns + k * 10_000_000) for k in range(N)])
    assert main(["compare", str(p), "--no-rollout"]) == 0
    assert "time-unit" in capsys.readouterr().out
