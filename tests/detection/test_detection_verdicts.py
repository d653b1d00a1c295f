"""One verdict path, one table of rules, and rules that refuse a detector they do not fit."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest

from valvewatch import ModelFileError, ParameterError
from valvewatch.cli import main
from valvewatch.detection import (
    CommonThreshold,
    DecisionRule,
    OneClassThreshold,
    SigmoidClassifier,
    StreamingDetector,
    ToleranceThreshold,
    _base,
    as_features,
    calibrate_for_training,
    calibrate_one_class_rule,
    detect,
    detector_config,
    min_calibration_windows,
    predictor_signature,
    rule_class,
    rule_from_config,
    rule_from_dict,
    rule_kinds,
    same_predictor,
    sample_time_warning,
)
from valvewatch.evaluation import PhysicalPredictor, small_faults
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate

MODEL = PhysicalPredictor(ValveParams(friction=0.045))


class BandRule(DecisionRule, register=False):
    """Faulty when the residual energy is outside a band: too large, or suspiciously small.

    Its score is the residual energy and its threshold the upper end, so a window under
    the band is faulty although its score is not above the threshold: only a detector that
    asks ``predict`` gets that verdict.
    """

    kind = "band"

    def __init__(self, low: float, high: float) -> None:
        self.low, self.high = low, high

    @property
    def threshold_(self) -> float:
        return self.high

    def score(self, energies: Any) -> np.ndarray:
        return np.asarray(as_features(energies).residual, dtype=np.float64)

    def predict(self, energies: Any) -> np.ndarray:
        s = self.score(energies)
        return (s > self.high) | (s < self.low)

    def to_dict(self) -> dict[str, Any]:
        return {"rule": self.kind, "low": self.low, "high": self.high}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> BandRule:
        return cls(float(d["low"]), float(d["high"]))


def _record(seed: int, n: int = 1600, fault: FaultSpec | None = None):
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    y = simulate(u, faults=[fault] if fault else [], noise_std=0.002, rng=g)
    return u, y


def test_a_rule_that_overrides_predict_is_honoured_by_detect_and_streaming():
    u, y = _record(1, fault=FaultSpec("friction", 0.10, start_sample=800))
    energies = detect(MODEL, u, y, CommonThreshold(1.0)).energies
    e_r = np.sort(energies.residual)
    rule = BandRule(low=e_r[2] * 1.0001, high=e_r[-3] * 0.9999)  # 3 under, 3 over the band
    expected = rule.predict(energies)
    assert expected.sum() == 6
    assert (rule.score(energies) > rule.threshold_).sum() == 3  # what score > threshold says
    res = detect(MODEL, u, y, rule)
    np.testing.assert_array_equal(res.faulty, expected)
    np.testing.assert_array_equal(res.score, energies.residual)
    stream = StreamingDetector(MODEL, rule)
    got = [v for k in range(0, u.size, 37) for v in stream.update(u[k : k + 37], y[k : k + 37])]
    assert [v.faulty for v in got] == expected.tolist()


def test_a_rule_that_overrides_predict_is_honoured_by_the_experiments():
    # a band that nothing is above but everything is under: every trial is faulty, although
    # no score is above the threshold; and a band that holds every score: none is
    kw = {"trials": 60, "healthy_windows": 200, "seed": 4}
    always = BandRule(low=np.inf, high=np.inf)
    never = BandRule(low=-np.inf, high=np.inf)
    a = small_faults(MODEL, rule=always, **kw)
    b = small_faults(MODEL, rule=never, **kw)
    assert a.false_alarm.value == 1.0 and b.false_alarm.value == 0.0
    assert [r.detection.value for r in a.rows] == [1.0, 1.0, 1.0]
    assert [r.detection.value for r in b.rows] == [0.0, 0.0, 0.0]
    assert a.to_dict()["one_class_rule"] == {"rule": "band", "low": np.inf, "high": np.inf}


def test_the_rule_table_gives_from_dict_and_the_cli_choices(capsys):
    assert set(rule_kinds()) >= {"one-class", "threshold", "classifier"}
    assert rule_class("threshold") is CommonThreshold
    assert rule_class("one-class") is OneClassThreshold
    assert rule_class("classifier") is SigmoidClassifier
    assert "band" not in rule_kinds()  # register=False keeps the test rule out
    with pytest.raises(ParameterError, match="'kind'"):
        rule_class("magic")

    class Ratio(DecisionRule):
        kind = "test-ratio"

        def __init__(self, threshold: float = 1.0) -> None:
            self.threshold = threshold

        @property
        def threshold_(self) -> float:
            return self.threshold

        def score(self, energies: Any) -> np.ndarray:
            e = as_features(energies)
            return np.asarray(e.residual / e.output, dtype=np.float64)

        def to_dict(self) -> dict[str, Any]:
            return {"rule": self.kind, "threshold": self.threshold}

        @classmethod
        def from_dict(cls, d: dict[str, Any]) -> Ratio:
            return cls(float(d["threshold"]))

    try:
        assert "test-ratio" in rule_kinds()
        again = rule_from_dict({"rule": "test-ratio", "threshold": 0.25})
        assert isinstance(again, Ratio) and again.threshold_ == 0.25
        assert main(["detect", "--help"]) == 0
        choices = re.search(r"--rule \{([^}]*)\}", capsys.readouterr().out)
        assert choices is not None and set(choices[1].split(",")) == set(rule_kinds())
        assert "test-ratio" in choices[1].split(",")
        with pytest.raises(TypeError, match="already taken"):

            class Clash(Ratio):
                kind = "test-ratio"

    finally:
        _base._RULES.pop("test-ratio", None)
    assert "test-ratio" not in rule_kinds()


def test_from_threshold_only_for_rules_made_from_a_threshold():
    assert CommonThreshold.from_threshold_alone and not OneClassThreshold.from_threshold_alone
    rule = CommonThreshold.from_threshold(0.02)
    assert isinstance(rule, CommonThreshold) and rule.threshold_ == 0.02
    with pytest.raises(ParameterError, match="'threshold' alone"):
        OneClassThreshold.from_threshold(0.02)


@pytest.fixture(scope="module")
def calibrated():
    u, y = _record(2, n=8000)
    return calibrate_one_class_rule(MODEL, u, y, false_alarm_rate=0.05, window=160)


def test_a_calibrated_rule_refuses_another_window_or_predictor(calibrated):
    rule = calibrated
    assert rule.window_ == 160 and len(rule.predictor_signature_) == 16
    u, y = _record(3)
    same = PhysicalPredictor(ValveParams(friction=0.045))  # another object, the same model
    assert detect(same, u, y, rule).n_windows == 10
    with pytest.raises(ParameterError, match=r"'window'.*160-sample windows"):
        detect(MODEL, u, y, rule, window=100)
    other = PhysicalPredictor(ValveParams(friction=0.05))
    with pytest.raises(ParameterError, match=r"'rule'.*another predictor"):
        detect(other, u, y, rule)
    with pytest.raises(ParameterError, match="'window'"):
        StreamingDetector(MODEL, rule, window=80)
    with pytest.raises(ParameterError, match="another predictor"):
        StreamingDetector(other, rule)
    # the stored description keeps both, and the rebuilt rule refuses the same way
    d = detector_config(rule, window=160, dt=0.1)
    assert d["window"] == 160 and len(d["predictor_signature"]) == 16
    back, window, restart = rule_from_config(d)
    assert (window, restart) == (160, "segment")
    with pytest.raises(ParameterError, match="another predictor"):
        detect(other, u, y, back)
    # a description without a signature (an older model file) is not checked
    old = {k: v for k, v in d.items() if k != "predictor_signature"}
    assert detect(other, u, y, rule_from_dict(old)).n_windows == 10
    with pytest.raises(ParameterError, match="'window'"):
        detector_config(rule, window=100)


def test_predictor_signature_tells_models_apart():
    a = predictor_signature(MODEL)
    assert len(a) == 16 and all(0.0 <= v <= 1.0 for v in a)
    assert same_predictor(PhysicalPredictor(ValveParams(friction=0.045)), a)
    assert not same_predictor(PhysicalPredictor(ValveParams(stroke_time_s=2.2)), a)
    assert not same_predictor(MODEL, a[:-1])
    # the probe holds levels 0.5, 0.2, ...: a perfect valve model at rest at 0.5 stays there
    # for the first level and then moves towards 0.2
    b = predictor_signature(PhysicalPredictor())
    assert b[0] == 0.5 and b[2] < 0.5


def test_stored_rule_checks():
    u, y = _record(4, n=8000)
    d = detector_config(
        calibrate_one_class_rule(MODEL, u, y, false_alarm_rate=0.05), window=160, dt=0.1
    )
    with pytest.raises(ParameterError, match=r"'window' argument is 200.*160-sample"):
        rule_from_config(d, window=200)
    assert rule_from_config(d, window=160, restart="window")[1:] == (160, "window")
    with pytest.raises(ParameterError, match="'restart'"):
        rule_from_config(d, restart="never")
    with pytest.raises(ModelFileError, match="bad window"):
        rule_from_config({**d, "window": "wide"})
    assert sample_time_warning(d, 0.1) is None
    assert sample_time_warning(d, 0.2) == (
        "the model was calibrated at dt 0.1 s and the record is sampled at 0.2 s; "
        "predictions assume the model's sample time"
    )
    assert sample_time_warning({}, 0.2) is None


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"false_alarm_rate": 0}, "false_alarm_rate"),
        ({"false_alarm_rate": 1.0}, "false_alarm_rate"),
        ({"false_alarm_rate": -0.01}, "false_alarm_rate"),
        ({"false_alarm_rate": float("nan")}, "false_alarm_rate"),
        ({"false_alarm_rate": "0.01"}, "false_alarm_rate"),
        ({"confidence": 1.0}, "confidence"),
        ({"window": 1}, "window"),
        ({"step": 0}, "step"),
        ({"statistic": "median"}, "statistic"),
        ({"restart": "never"}, "restart"),
    ],
)
def test_calibration_arguments_out_of_range_are_named(kwargs, name):
    u, y = _record(5, n=400)
    with pytest.raises(ParameterError, match=f"'{name}'"):
        calibrate_one_class_rule(MODEL, u, y, **kwargs)


def test_min_calibration_windows_known_values_and_errors():
    assert min_calibration_windows(0.01) == 99  # ceil(1 / alpha) - 1
    assert min_calibration_windows(0.05) == 19
    # (1 - 0.01)^n <= 0.05 from n = 299 on
    assert min_calibration_windows(0.01, 0.95) == 299
    with pytest.raises(ParameterError, match="'false_alarm_rate'"):
        min_calibration_windows(0)
    with pytest.raises(ParameterError, match="'confidence'"):
        min_calibration_windows(0.01, 1.0)


def test_calibrate_for_training_with_a_long_and_a_short_record():
    u, y = _record(6, n=40000)
    cal = calibrate_for_training(MODEL, u, y, dt=0.1, false_alarm_rate=0.01, method="conformal")
    assert cal.rule is not None and cal.reason is None
    assert cal.config["window"] == 160 and cal.config["dt"] == 0.1
    assert cal.config["calibration_samples"] == 40000 and cal.config["calibration_step"] == 10
    assert cal.config["threshold"] == cal.rule.threshold_
    # 40000 samples hold 250 separate windows; 2 / 0.01 = 200 are asked for
    assert cal.independent_windows == 250 and not cal.short_record
    assert cal.recommended_samples == 32000
    short = calibrate_for_training(
        MODEL, u[:1000], y[:1000], dt=0.1, false_alarm_rate=0.01, method="conformal"
    )
    assert short.rule is not None and short.independent_windows == 6 and short.short_record
    # 300 samples give 140 sliding windows at a step of 1; 0.5 % needs 199
    none = calibrate_for_training(
        MODEL, u[:300], y[:300], dt=0.1, false_alarm_rate=0.005, method="conformal"
    )
    assert none.rule is None and none.config is None
    assert "needs at least 199 healthy windows" in none.reason
    with pytest.raises(ParameterError, match="'false_alarm_rate'"):
        calibrate_for_training(MODEL, u, y, dt=0.1, false_alarm_rate=0)
    with pytest.raises(ParameterError, match="'dt'"):
        calibrate_for_training(MODEL, u, y, dt=0.0)
    with pytest.raises(ParameterError, match="'method'"):
        calibrate_for_training(MODEL, u, y, dt=0.1, method="bootstrap")
    with pytest.raises(ParameterError, match="'references'"):
        calibrate_for_training(MODEL, u, y, dt=0.1, references=-1)


def test_calibrate_for_training_defaults_to_the_tolerance_rule():
    u, y = _record(6, n=40000)
    # 250 separate windows at 1 % and 95 % confidence: fewer than the 299 the order
    # statistic needs, so the residual model sets the threshold (no training data given:
    # no reference fits).
    cal = calibrate_for_training(MODEL, u, y, dt=0.1, false_alarm_rate=0.01)
    assert cal.method == "tolerance" and cal.references == 0
    assert isinstance(cal.rule, ToleranceThreshold) and cal.rule.method_ == "model"
    assert cal.config["rule"] == "tolerance" and cal.config["threshold"] == cal.rule.threshold_
    assert cal.rule.window_ == 160 and cal.rule.predictor_signature_ is not None
    # enough separate windows: the empirical order statistic, and no references fitted
    u2, y2 = _record(7, n=160 * 320)
    long = calibrate_for_training(MODEL, u2, y2, dt=0.1, train=([u], [y]), references=2)
    assert long.references == 0 and long.rule.method_ == "empirical"
