"""The figures of a log comparison (skidsteer/figures/log_figures.py, `compare` and `fit`): time
series, residuals and predicted against measured, each readable; the residuals are the
prediction less the measurement, and the scatter's reference line is y = x."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skidsteer.figures.log_figures import plot_comparison
from skidsteer.model.measurement.compare import compare_log
from skidsteer.model.measurement.compare_metrics import measured_channels, predicted_for_comparison
from skidsteer.model.measurement.logs import read_log
from skidsteer.figures.plots import figure_problems, use_agg


@pytest.fixture(scope="module")
def comparison(simulated_log, pioneer):
    v, t = pioneer
    path, _, _ = simulated_log()
    return compare_log(read_log(path, vehicle=v), v, t, rollout=False)


def test_three_readable_figures_residuals_prediction_less_measurement_scatter_on_y_equals_x(tmp_path, saved, comparison):
    use_agg()
    files = plot_comparison(comparison, tmp_path)  # drawn once: three figures of every sample
    log = Path(comparison.log.path)
    names = [f.rsplit("/", 1)[1] for f in files]
    assert names == [f"{log.parent.name}_{log.stem}_{k}.png" for k in ("timeseries", "residuals", "scatter")]
    for n in names:
        assert figure_problems(saved[n]) == [], n
    L, mask = comparison.log, comparison.one_step.mask
    meas = measured_channels(L)
    chans = [k for k in ("i_l", "i_r", "u_l", "u_r", "P_l", "P_r") if k in comparison.channels]
    for ax, k in zip(saved[names[1]].get_axes(), chans):
        want = np.where(mask, predicted_for_comparison(comparison.one_step, L, k) - meas[k], np.nan)
        assert np.array_equal(ax.get_lines()[0].get_ydata(), want, equal_nan=True), k
    for ax in saved[names[2]].get_axes():
        if ax.axison:
            ref = ax.get_lines()[1].get_xydata()
            assert np.array_equal(ref[:, 0], ref[:, 1])  # the identity line
