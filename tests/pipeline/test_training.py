"""train_valve_model: the one training of `valvewatch train` and `fleet train`.

Both front ends give the same model from the same record and options; the healthy
valve's physical fit is stored when the valve model fits, and a one-line reason
otherwise.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from valvewatch.cli import main
from valvewatch.data import Dataset, Mapping, ReadOptions
from valvewatch.diagnosis import PhysicalFit
from valvewatch.excitation import band_limited_uniform
from valvewatch.fleet import train_valve
from valvewatch.fleet._manifest import ValveRow
from valvewatch.pipeline import (
    MIN_PHYSICAL_FIT_PCT,
    TrainingSettings,
    fit_blocks,
    physical_fit_of,
    train_valve_model,
)
from valvewatch.valve import ValveParams, simulate

FAST = TrainingSettings(
    na=1, nb=1, nk=1, n_du=0, sigmoids=2, starts=1, average=1, references=2, seed=0
)
TRUE = ValveParams(3.0, 0.6, 0.08)


def _record(n: int = 2400, seed: int = 1, params: ValveParams = TRUE) -> Dataset:
    u = band_limited_uniform(n, rng=seed)
    y = simulate(u, params, dt=0.1, noise_std=0.002, rng=seed + 100)
    return Dataset(u=u, y=y, dt=0.1, time_s=0.1 * np.arange(n))


def test_stores_the_healthy_physical_fit() -> None:
    ds = _record()
    train, val = ds.hold_out(0.25, FAST.min_piece)
    t = train_valve_model(train, val, FAST, notes={"valve": "V9"})
    assert t.physical is not None
    assert abs(t.physical.friction - TRUE.friction) < 0.005
    assert abs(t.physical.stroke_time_s / TRUE.stroke_time_s - 1) < 0.1
    assert abs(t.physical.offset_kpa) < 0.5
    assert PhysicalFit.from_dict(t.model.physical_fit) == t.physical
    assert t.physical.n_samples == train.n_samples  # fitted on the training part only
    assert "friction 8.0" in t.physical_note and "free-run fit" in t.physical_note
    notes = t.predictor.fit_result_.notes
    assert notes["valve"] == "V9" and notes["dt"] == 0.1
    assert notes["data_check"]["validation_free_run_fit_pct"] == t.fit_check.fit_pct
    assert "physical_fit" not in notes
    assert t.calibration.rule is not None and t.model.detector == t.calibration.config


def test_no_fit_for_a_record_the_valve_model_does_not_describe() -> None:
    ds = _record()
    g = np.random.default_rng(5)
    unrelated = replace(ds, y=np.clip(0.5 + 0.1 * g.standard_normal(ds.n_samples), 0, 1))
    fit, why = physical_fit_of(unrelated)
    assert fit is None and f"{MIN_PHYSICAL_FIT_PCT:g} % needed" in why and "\n" not in why
    percent = replace(ds, input_map=Mapping(0.0, 100.0, "%"))
    fit, why = physical_fit_of(percent)
    assert fit is None and "not a pressure range in kPa" in why
    short = ds.take(0, 150, ((0, 150),))
    fit, why = physical_fit_of(short)
    assert fit is None and "at least 200" in why


def test_a_model_without_a_fit_says_why_in_its_notes() -> None:
    ds = replace(_record(), input_map=Mapping(0.0, 100.0, "%"))
    train, val = ds.hold_out(0.25, FAST.min_piece)
    t = train_valve_model(train, val, FAST)
    assert t.physical is None and t.model.physical_fit is None
    assert t.predictor.fit_result_.notes["physical_fit"].startswith("not stored: the input is")
    off = train_valve_model(train, val, replace(FAST, physical=False))
    assert off.physical is None and "switched off" in off.physical_note


def test_cli_and_fleet_train_the_same_model(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    csv = tmp_path / "v.csv"
    assert (
        main(
            [
                "simulate",
                "--out",
                str(csv),
                "--samples",
                "2400",
                "--seed",
                "3",
                "--noise-std",
                "0.002",
                "--friction",
                "0.08",
            ]
        )
        == 0
    )
    out = tmp_path / "cli.json"
    assert (
        main(
            [
                "train",
                str(csv),
                "--out",
                str(out),
                "--sigmoids",
                "2",
                "--na",
                "1",
                "--nb",
                "1",
                "--nk",
                "1",
                "--n-du",
                "0",
                "--starts",
                "1",
                "--average",
                "1",
                "--references",
                "2",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "healthy valve (physical model): friction 8.0" in text
    row = ValveRow(
        valve="V1",
        files=(str(csv),),
        read=ReadOptions(),
        train=TrainingSettings(
            na=1, nb=1, nk=1, n_du=0, sigmoids=2, starts=1, average=1, references=2
        ),
    )
    fleet = train_valve(row)
    cli = json.loads(out.read_text())
    doc = fleet.model.to_state()
    assert np.array_equal(np.asarray(cli["weights"]["linear"]), doc.members[0][1:3])
    assert cli["detector"] == json.loads(json.dumps(doc.detector))
    assert cli["physical"] == json.loads(json.dumps(doc.physical))
    assert fleet.summary()["friction_pct"] == pytest.approx(100 * cli["physical"]["friction"])
    checks = ("data_check", "input_map", "output_map", "dt", "false_alarm_rate")
    for k in checks:
        assert cli["training"][k] == json.loads(json.dumps(doc.training[k])), k


def test_extra_input_settings_set_the_piece_length_and_the_regressors() -> None:
    assert (FAST.min_piece, FAST.extra_regressors) == (3, 0)
    lagged = replace(FAST, nk=4, extra_input_col=("supply", "p2"), extra_input_lags=3)
    assert lagged.min_piece == 4 + 3 - 1 + 2 and lagged.extra_regressors == 6
    same = replace(FAST, nb="auto", extra_input_col=("supply",), extra_input_lags="same")
    assert same.extra_nb == same.largest_orders()[1] > 1


def test_trains_a_multi_input_model_from_the_extra_columns() -> None:
    g = np.random.default_rng(7)
    n = 2400
    u, v = band_limited_uniform(n, rng=g), band_limited_uniform(n, rng=g)
    x = np.empty(n)
    x[0] = 0.5
    for k in range(1, n):
        z = 0.7 * (x[k - 1] - 0.5) + 0.6 * (u[k - 1] - 0.5) + 0.6 * (v[k - 1] - 0.5)
        x[k] = 0.5 + 0.4 * np.tanh(2.5 * z)
    y = x + 0.002 * g.standard_normal(n)
    ds = Dataset(u=u, y=y, dt=1.0, time_s=np.arange(n) * 1.0, extra={"supply_kpa": 200 + 200 * v})
    settings = replace(FAST, physical=False, extra_input_col=("supply_kpa",))
    train, val = ds.hold_out(0.25, settings.min_piece)
    multi = train_valve_model(train, val, settings)
    single = train_valve_model(train, val, replace(settings, extra_input_col=()))
    assert multi.predictor.orders_.extra == ((1, 1),) and single.predictor.orders_.extra == ()
    assert multi.extra is not None and single.extra is None
    assert multi.extra[0].names == ("supply_kpa",) and multi.extra[0].ranges[0][0] >= 200
    assert multi.fit_check.fit_pct > 97.0 > 70.0 > single.fit_check.fit_pct
    assert multi.calibration.rule is not None  # calibrated with the validation's extra input


def test_settings_from_values_take_names_and_keep_defaults_for_none():
    ns = dict(
        na=2, nb=None, sigmoid_grid=[0, 4], references="3", extra_input_range=[[0, 1]], other=5
    )
    s = TrainingSettings.from_values(ns)
    assert (s.na, s.nb, s.sigmoid_grid, s.references) == (2, "auto", (0, 4), 3)
    assert s.extra_input_range == ((0, 1),)
    assert s == TrainingSettings(
        na=2, sigmoid_grid=(0, 4), references=3, extra_input_range=((0, 1),)
    )


def test_fit_blocks_keep_a_short_record_and_bound_a_long_one() -> None:
    ds = _record(n=5000)
    assert fit_blocks(ds, 5000) is ds
    b = fit_blocks(ds, 2000)
    assert b.n_samples == 2000 and len(b.segments) == 10
    assert b.segments[0] == (0, 200) and b.segments[-1] == (1800, 2000)
    # evenly spread from the first sample to the last, each block the record's samples
    assert np.array_equal(b.u[:200], ds.u[:200]) and np.array_equal(b.u[-200:], ds.u[-200:])
    assert np.array_equal(b.time_s[-200:], ds.time_s[-200:])
    assert np.array_equal(b.require_output()[200:400], ds.require_output()[533:733])


def test_fit_blocks_cut_at_gaps_and_count_only_segment_samples() -> None:
    ds = replace(_record(n=3000), segments=((0, 1000), (1500, 3000)))
    # 2500 segment samples: blocks of 300 at 0, 733, 1467 and 2200 of them
    b = fit_blocks(ds, 1200, n_blocks=4)
    assert b.n_samples == 1200
    assert b.segments == ((0, 300), (300, 567), (567, 600), (600, 900), (900, 1200))
    assert np.array_equal(b.u[300:567], ds.u[733:1000])  # the second block, cut at the gap
    assert np.array_equal(b.u[567:600], ds.u[1500:1533])
    assert np.array_equal(b.u[-300:], ds.u[-300:])


def test_a_physical_fit_on_the_blocks_of_a_long_record_finds_the_valve() -> None:
    ds = _record(n=6000)
    fit, note = physical_fit_of(fit_blocks(ds, 3000))
    assert fit is not None, note
    assert fit.n_samples == 3000
    assert abs(fit.friction - TRUE.friction) < 0.005
    assert abs(fit.stroke_time_s / TRUE.stroke_time_s - 1) < 0.1
