"""Figures are written as PNG files of the expected size; JSON is strict."""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch.detection import OneClassThreshold, detect
from valvewatch.evaluation import (
    PhysicalPredictor,
    fig3_data,
    fig5_data,
    roc_curve,
    simulate_trials,
    trial_energies,
)
from valvewatch.excitation import band_limited_uniform
from valvewatch.report import (
    dumps,
    plot_fig3,
    plot_fig5,
    plot_residual_trace,
    plot_roc,
    to_jsonable,
    write_json,
)
from valvewatch.valve import FaultSpec, ValveParams, simulate

MODEL = PhysicalPredictor(ValveParams(friction=0.045))


def _png_size(path):
    b = path.read_bytes()
    assert b[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(b[16:20], "big"), int.from_bytes(b[20:24], "big")


def test_fig3_and_fig5(tmp_path):
    w, h = _png_size(plot_fig3(fig3_data(MODEL, seed=1), tmp_path / "f3.png"))
    assert w > 1500 and h > 600
    w, h = _png_size(plot_fig5(fig5_data(MODEL, samples=200), tmp_path / "f5.png"))
    assert w > 1200 and h > 700


def test_residual_trace_and_roc(tmp_path):
    u = band_limited_uniform(960, rng=2)
    y = simulate(u, faults=[FaultSpec("friction", 0.1, start_sample=480)], noise_std=0.002, rng=3)
    rule = OneClassThreshold().fit(trial_energies(MODEL, simulate_trials(500, 0, None, rng=4)))
    res = detect(MODEL, u, y, rule)
    _png_size(plot_residual_trace(res, y, tmp_path / "r.png", title="t", fault_start_s=48.0))
    g = np.random.default_rng(0)
    curves = {"a": roc_curve(g.normal(size=100), g.normal(2, 1, size=100))}
    _png_size(plot_roc(curves, tmp_path / "roc.png", operating_far=0.01))


def test_json_is_strict_and_plain(tmp_path):
    obj = {
        "a": np.float64(1.5),
        "b": np.arange(3),
        "c": float("nan"),
        "d": np.bool_(True),
        "e": (np.int64(2), np.inf),
    }
    assert to_jsonable(obj) == {"a": 1.5, "b": [0, 1, 2], "c": None, "d": True, "e": [2, None]}
    assert json.loads(dumps(obj))["c"] is None
    p = write_json(obj, tmp_path / "x.json")
    assert json.loads(p.read_text())["b"] == [0, 1, 2]
    assert [f.name for f in tmp_path.iterdir()] == ["x.json"]  # no temporary file left


def test_figure_functions_are_loaded_lazily():
    import valvewatch.report as report

    with pytest.raises(AttributeError):
        _ = report.no_such_plot


def _dated(res, origin="2026-12-20T08:00:00+00:00"):
    from dataclasses import replace

    from valvewatch.detection import TimeAxis

    return replace(res, time=TimeAxis(np.arange(res.prediction.size) * 0.1, 0.1, origin=origin))


@pytest.fixture(scope="module")
def faulty_result():
    u = band_limited_uniform(960, rng=2)
    y = simulate(u, faults=[FaultSpec("friction", 0.1, start_sample=480)], noise_std=0.002, rng=3)
    rule = OneClassThreshold().fit(trial_energies(MODEL, simulate_trials(500, 0, None, rng=4)))
    return detect(MODEL, u, y, rule), y


def test_a_dated_record_is_drawn_against_dates_and_times(faulty_result):
    from valvewatch.report import residual_trace_figure

    res, y = faulty_result
    fig = residual_trace_figure(_dated(res), y, fault_start_s=48.0)
    fig.canvas.draw()
    axe = fig.axes[2]
    assert axe.get_xlabel() == "date and time (UTC)"
    labels = [t.get_text() for t in axe.get_xticklabels() if t.get_text()]
    assert labels[0] == "08:00" and "08:01" in labels, labels  # times of day, not seconds
    assert "2026-Dec-20" in axe.xaxis.get_major_formatter().get_offset()
    from matplotlib.dates import num2date

    x = fig.axes[0].lines[0].get_xdata()  # the measured position, 96 s from 08:00 UTC
    assert num2date(x[0]).isoformat() == "2026-12-20T08:00:00+00:00"
    assert (x[-1] - x[0]) * 86400 == pytest.approx(95.9)
    plain = residual_trace_figure(res, y, fault_start_s=48.0)
    assert plain.axes[2].get_xlabel() == "time (s)"


def test_no_legend_covers_a_panel_of_data(faulty_result):
    from valvewatch.report import residual_trace_figure

    res, y = faulty_result
    for r in (res, _dated(res)):
        fig = residual_trace_figure(r, y, fault_start_s=48.0)
        fig.canvas.draw()
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is None:
                continue
            box, panel = legend.get_window_extent(), ax.get_window_extent()
            assert box.y0 >= panel.y1 - 1, ax.get_ylabel()  # above the panel
