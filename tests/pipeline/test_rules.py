"""What a record is scored with (:mod:`valvewatch.pipeline._rules`), from Python."""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch import DataError, ModelFileError, ParameterError
from valvewatch.data import Dataset
from valvewatch.detection import CommonThreshold, OneClassThreshold, detector_config
from valvewatch.model import ValveModel
from valvewatch.pipeline import check_record_windows, choose_rule, read_rule_file


@pytest.fixture(scope="module")
def one_class(small_model) -> ValveModel:
    """The small predictor with a one-class rule calibrated on 200 made-up windows."""
    m, _ = small_model
    energies = np.column_stack([np.ones(200), np.ones(200), np.linspace(0.01, 0.02, 200)])
    rule = OneClassThreshold(0.05).fit(energies)
    return ValveModel(m, detector=detector_config(rule, window=160, dt=0.1))


def test_the_stored_rule_is_the_default_and_says_its_calibration(one_class) -> None:
    c = choose_rule(one_class)
    assert c.rule.kind == "one-class" and (c.window, c.restart) == (160, "segment")
    assert c.description.startswith("one-class: residual energy above ")
    assert "calibrated to 5 % false alarms on 200 healthy windows" in c.description
    assert choose_rule(one_class, restart="window").restart == "window"


def test_a_threshold_makes_its_rule_for_any_window(one_class) -> None:
    c = choose_rule(one_class, rule="threshold", threshold=0.02, window=100)
    assert isinstance(c.rule, CommonThreshold) and c.rule.threshold_ == 0.02
    assert (c.window, c.description) == (100, "residual energy above 0.02")


def test_the_rule_options_that_do_not_go_together_are_refused(one_class) -> None:
    with pytest.raises(ParameterError, match="--threshold applies to --rule threshold only"):
        choose_rule(one_class, threshold=0.02)
    with pytest.raises(ParameterError, match="--rule threshold needs --threshold E"):
        choose_rule(one_class, rule="threshold")
    with pytest.raises(ParameterError, match="calibrated on 160-sample windows"):
        choose_rule(one_class, window=100)
    with pytest.raises(ModelFileError, match=r"^v\.json: the model has no calibrated tolerance"):
        choose_rule(one_class, rule="tolerance", model_name="v.json")


def test_a_rule_file_is_a_rule_or_a_model_files_detector(one_class, small_model, tmp_path):
    path = tmp_path / "m.json"
    ValveModel(small_model[0], detector=detector_config(CommonThreshold(0.03), window=160)).save(
        path
    )
    assert json.loads(path.read_text())["detector"]["rule"] == "threshold"
    rule = read_rule_file(path)
    assert isinstance(rule, CommonThreshold) and rule.threshold_ == 0.03
    c = choose_rule(one_class, rule_file=path, rule="one-class")
    assert c.rule.kind == "threshold" and c.description == f"threshold rule from {path}"
    with pytest.raises(DataError, match="no such rule file"):
        read_rule_file(tmp_path / "none.json")
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ModelFileError, match=r"bad\.json: not a JSON rule description"):
        read_rule_file(tmp_path / "bad.json")


def _record(segments: tuple[tuple[int, int], ...], n: int) -> Dataset:
    return Dataset(u=np.zeros(n), y=np.zeros(n), dt=0.1, segments=segments, source="r.csv")


def test_a_record_no_window_fits_in_is_refused_with_its_segments() -> None:
    check_record_windows(_record(((0, 160),), 160), 160)
    with pytest.raises(DataError, match=r"^r.csv: no window of 160 samples fits .*\(100 samples\)"):
        check_record_windows(_record(((0, 100),), 100), 160)
    msg = "300 samples in 2 segments split by gaps, the longest 150 samples"
    with pytest.raises(DataError, match=msg):
        check_record_windows(_record(((0, 150), (150, 300)), 300), 160, name="r.csv")


def test_window_copies_beyond_the_memory_cap_are_refused(monkeypatch) -> None:
    from valvewatch import _limits

    rec = _record(((0, 1000),), 1000)
    check_record_windows(rec, 160, step=1, restart="window")  # 841 copies of 160 samples
    monkeypatch.setattr(_limits, "MAX_SAMPLES", 100_000)
    check_record_windows(rec, 160, step=1)  # restarted per segment: no copies
    with pytest.raises(ParameterError, match="--restart window with --step"):
        check_record_windows(rec, 160, step=1, restart="window")
