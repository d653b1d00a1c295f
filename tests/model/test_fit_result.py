"""FitResult, the parameters read from the signature, their one check table, progress lines."""

from __future__ import annotations

import dataclasses
import inspect
import json
from pathlib import Path

import numpy as np
import pytest

from valvewatch import ParameterError
from valvewatch.excitation import band_limited_uniform
from valvewatch.metrics import fit_percent, nrmse
from valvewatch.model import FitResult, NarxPredictor, load_model
from valvewatch.valve import simulate

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def fitted() -> tuple[NarxPredictor, list[str], tuple[np.ndarray, ...]]:
    g = np.random.default_rng(11)
    u = band_limited_uniform(700, rng=g)
    y = simulate(u, y0=0.5, noise_std=0.002, rng=g)
    uv = band_limited_uniform(300, rng=g)
    yv = simulate(uv, y0=0.5, noise_std=0.002, rng=g)
    lines: list[str] = []
    m = NarxPredictor(
        sigmoid_grid=(0, 2),
        n_starts=2,
        max_iter=15,
        selection="nrmse",
        rng=4,
        progress=lines.append,
    )
    return m.fit(u, y, uv, yv), lines, (u, y, uv, yv)


def test_fit_result_is_typed_and_frozen(fitted) -> None:
    m, _, _ = fitted
    fr = m.fit_result_
    assert isinstance(fr, FitResult)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fr.validation_nrmse = 0.0  # type: ignore[misc]
    assert fr.n_train == 700 and fr.n_val == 300 and fr.validation == "given"
    assert fr.seed == 4 and fr.n_starts == 2 and fr.n_lm_fits == 2 + 2
    assert [p.n_sigmoids for p in fr.cv_curve] == [0, 2]
    assert [p.as_tuple() for p in fr.cv_curve] == m.cv_curve_
    assert len(fr.seconds.lm_fits) == 2 and fr.seconds.total >= fr.seconds.final


def test_validation_errors_are_the_metrics_over_the_predicted_samples(fitted) -> None:
    m, _, (_, _, uv, yv) = fitted
    fr = m.fit_result_
    yhat = m.predict(uv, y_init=yv[: m.max_lag_])
    lag = m.max_lag_
    assert fr.validation_nrmse == nrmse(yv[lag:], yhat[lag:])
    assert fr.validation_fit_pct == pytest.approx(fit_percent(yv[lag:], yhat[lag:]), abs=1e-12)
    assert fr.validation_fit_pct == pytest.approx(m.score(uv, yv), abs=1e-12)


def test_progress_gets_one_line_per_step(fitted) -> None:
    _, lines, _ = fitted
    assert lines[0].startswith("analysis: ")
    assert [ln.split(":")[0] for ln in lines[1:3]] == ["N =  0", "N =  2"]
    assert sum(ln.startswith("final fit ") for ln in lines) == 2


def test_to_dict_round_trip_with_notes(fitted) -> None:
    m, _, _ = fitted
    fr = m.fit_result_.with_notes(data="x.csv", dt=0.1)
    d = fr.to_dict()
    json.dumps(d)  # JSON-serialisable
    assert d["validation_nrmse"] == fr.validation_nrmse and d["data"] == "x.csv"
    assert "val_nrmse" not in d
    back = FitResult.from_dict(d, fr.cv_curve)
    assert back == fr


def test_saved_model_keeps_its_fit_result(fitted, tmp_path) -> None:
    m, _, _ = fitted
    m.fit_result_ = m.fit_result_.with_notes(false_alarm_rate=0.02)
    again = load_model(m.save(tmp_path / "m.json"))
    assert again.fit_result_ == m.fit_result_
    assert again.training_ == m.training_
    assert again.get_params()["rng"] == 4 and again.progress is None


def test_old_summary_names_are_read() -> None:
    doc = json.loads((DATA / "model_v1_single.json").read_text())
    old = doc["training"]
    fr = load_model(DATA / "model_v1_single.json").fit_result_
    assert fr is not None
    assert fr.validation_nrmse == old["val_nrmse"]
    assert fr.validation_fit_pct == old["val_fit_pct"]
    assert fr.best_single_validation_nrmse == old["best_single_val_nrmse"]
    assert fr.notes == {}


def test_incomplete_summary_gives_no_fit_result() -> None:
    assert FitResult.from_dict({"n_train": 3}) is None


def test_parameters_come_from_the_signature() -> None:
    names = list(inspect.signature(NarxPredictor.__init__).parameters)[1:]
    m = NarxPredictor(nb=3, alpha=0.5)
    assert list(m.get_params()) == names
    assert m.get_params()["nb"] == 3 and m.get_params()["alpha"] == 0.5
    # every parameter has exactly one declared check
    assert set(NarxPredictor._parameter_constraints) == set(names)
    assert m.set_params(cv_tol=0.1) is m and m.cv_tol == 0.1
    with pytest.raises(ParameterError, match="no parameter 'bogus'"):
        m.set_params(bogus=1)


@pytest.mark.parametrize(
    ("param", "value", "words"),
    [
        ("na", 0, "'auto' or an integer 1..50"),
        ("nk", -1, "'auto' or an integer 0..50"),
        ("n_sigmoids", "many", "'auto' or an integer 0..200"),
        ("sigmoid_grid", (), "a non-empty sequence of integers 0..200"),
        ("n_starts", 0, "a positive integer"),
        ("prefit_iter", -1, "an integer >= 0"),
        ("alpha", float("nan"), "a number >= 0"),
        ("stall_tol", -0.1, "a number >= 0"),
        ("val_fraction", 1.0, r"a fraction in \(0, 1\)"),
        ("init_along", 1.5, r"a fraction in \[0, 1\]"),
        ("analysis", "yes", "True or False"),
        ("progress", 3, "None or a callable"),
    ],
)
def test_bad_parameter_is_named(param: str, value: object, words: str) -> None:
    u = np.linspace(0, 1, 100)
    m = NarxPredictor(**{param: value})  # type: ignore[arg-type]
    with pytest.raises(
        ParameterError, match=f"The '{param}' parameter of NarxPredictor must be {words}"
    ):
        m.fit(u, u)
