"""The DAMADICS model against the real hour of actuator 3 (DABLib Example II).

Run with ``-s`` to see the numbers that docs/damadics.md quotes ("The model against the real
hour of actuator 3").
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from valvewatch.valve.damadics import A3, simulate_actuator


def fit_percent(y: np.ndarray, yhat: np.ndarray) -> float:
    return float(100 * (1 - np.linalg.norm(y - yhat) / np.linalg.norm(y - y.mean())))


def _sim(d: dict[str, np.ndarray], **kw: object):
    return simulate_actuator(d["cv"], d["p1_pa"], d["p2_pa"], d["t1_degc"], **kw)


def impulse_response(u: np.ndarray, y: np.ndarray, n: int = 8) -> np.ndarray:
    """Least-squares FIR ``y[k] = sum_j b_j u[k - j] + c``, j = 0..n-1: the ``b_j``."""
    rows = [u[n - j : u.size - j] for j in range(n)] + [np.ones(u.size - n)]
    b, *_ = np.linalg.lstsq(np.array(rows).T, y[n:], rcond=None)
    return b[:n]


def _means(a: np.ndarray, n: int) -> np.ndarray:
    return np.convolve(a, np.ones(n) / n, "valid")


@pytest.mark.parametrize(
    ("interpolation", "noise", "min_fit"),
    [("linear", False, 52.0), ("linear", True, 52.0), ("hold", False, 33.0)],
)
def test_simulated_position_fits_the_real_hour(lublin_hour, interpolation, noise, min_fit):
    d = lublin_hour
    assert d["x"].size == 3600
    r = _sim(d, actuator="A3", interpolation=interpolation, noise=noise, rng=0)
    fit_x = fit_percent(d["x"], r.x_meas)
    fit_f = fit_percent(d["flow_t_per_h"], r.flow_t_per_h)
    print(f"real hour, A3, inputs {interpolation}, noise {'on' if noise else 'off'}: "
          f"fit X {fit_x:.1f} %, fit F {fit_f:.1f} %")  # fmt: skip
    # measured on this model: linear (as DABLib's From File block feeds it) 56 %, held 39 %
    assert fit_x > min_fit
    assert fit_f > 0.0
    # the mean flow of the hour is reproduced within 10 % by the documents' Kv and pressures
    assert np.mean(r.flow_t_per_h) == pytest.approx(np.mean(d["flow_t_per_h"]), rel=0.10)


def test_the_record_answers_cv_one_sample_later(lublin_hour):
    # CV and X are sampled together each second: X's answer to CV[k] shows from X[k+1];
    # held inputs are the causal reading, linear interpolation leads the plant by up to 1 s
    d = lublin_hour
    b_real = impulse_response(d["cv"], d["x"])
    held = _sim(d, actuator="A3", interpolation="hold", noise=False).x_meas
    lin = _sim(d, actuator="A3", interpolation="linear", noise=False).x_meas
    b_hold = impulse_response(d["cv"], held)
    b_lin = impulse_response(d["cv"], lin)
    delay = {k: float(np.sum(np.arange(8) * b) / np.sum(b)) for k, b in
             (("real", b_real), ("hold", b_hold), ("linear", b_lin))}  # fmt: skip
    print("impulse response of X on CV, lags 0..7 s:")
    for name, b in (("real", b_real), ("model, held", b_hold), ("model, linear", b_lin)):
        print(f"  {name:14s} {np.array2string(b, precision=3)}")
    print("mean delay (s): " + ", ".join(f"{k} {v:.2f}" for k, v in delay.items()))
    assert np.argmax(b_real) == 1 and b_real[0] < 0.1
    assert b_lin[0] > 2 * b_real[0]  # the interpolated input reaches the model early
    # the model's answer to a held CV is about a second slower than the plant's
    assert delay["hold"] - delay["real"] > 0.7
    assert abs(delay["linear"] - delay["real"]) < 0.3


@pytest.mark.slow
def test_what_each_cause_is_worth(lublin_hour):
    d = lublin_hour
    x = d["x"]

    def fit(p=A3, **kw: object) -> float:
        kw = {"interpolation": "linear", "noise": False, **kw}
        return fit_percent(x, _sim(d, actuator=p, **kw).x_meas)

    base = fit()
    hyst = "specification's hysteresis +-2 %FS, a 4 % dead band (library: 1 %)"
    rows = {
        "linear, noise off (DABLib's Example II)": base,
        "  with DABLib's own start (open, vented; settle_s=0)": fit(settle_s=0.0),
        "held inputs": fit(interpolation="hold"),
        "specification's positioner kp 40 (library: 100)": fit(
            dataclasses.replace(A3, positioner_gain=40.0)
        ),
        "specification's supply 240 kPa (library: 600)": fit(
            dataclasses.replace(A3, supply_pa=240e3)
        ),
        hyst: fit(dataclasses.replace(A3, hysteresis=0.04)),
    }
    for interp in ("linear", "hold"):
        for factor in (2.0, 4.0):
            p = dataclasses.replace(A3, air_flow_coefficient=factor * A3.air_flow_coefficient)
            rows[f"air flow coefficient x{factor:g}, {interp}"] = fit(p, interpolation=interp)
    sim = _sim(d, actuator="A3", interpolation="linear", noise=False).x_meas
    # the static characteristic: 30 s means of X against those of CV
    a = np.c_[_means(d["cv"], 30), np.ones(x.size - 29)]
    real_line = np.linalg.lstsq(a, _means(x, 30), rcond=None)[0]
    model_line = np.linalg.lstsq(a, _means(sim, 30), rcond=None)[0]
    # what is left once the model's X is mapped onto the real one by a fitted line
    g = np.linalg.lstsq(np.c_[sim, np.ones_like(sim)], x, rcond=None)[0]
    rows["  diagnostic only: model X through a line fitted to the hour"] = fit_percent(
        x, g[0] * sim + g[1]
    )
    slow = {n: fit_percent(_means(x, n), _means(sim, n)) for n in (10, 60)}
    for k, v in rows.items():
        print(f"{k}: fit X {v:.1f} %")
    print(f"static line X = a CV + b (30 s means): real a {real_line[0]:.3f} b {real_line[1]:.3f}"
          f", model a {model_line[0]:.3f} b {model_line[1]:.3f}")  # fmt: skip
    print("fit of moving means, linear: " + ", ".join(f"{n} s {v:.1f} %" for n, v in slow.items()))
    assert rows["held inputs"] < base - 10
    assert rows["specification's supply 240 kPa (library: 600)"] < base
    assert rows["specification's positioner kp 40 (library: 100)"] < base
    assert abs(rows[hyst] - base) < 2  # a wider dead band changes the fit by under a point
    assert rows["air flow coefficient x2, linear"] < base
    assert real_line[0] < model_line[0] - 0.05  # the real stem's line is flatter
    assert slow[60] < 90.0  # even the minute means differ: not only the fast dynamics
