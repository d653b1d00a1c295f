"""The DAMADICS model against the real hour of actuator 3 (DABLib Example II)."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.valve.damadics import simulate_actuator


def fit_percent(y: np.ndarray, yhat: np.ndarray) -> float:
    return float(100 * (1 - np.linalg.norm(y - yhat) / np.linalg.norm(y - y.mean())))


@pytest.mark.parametrize(("interpolation", "min_fit"), [("linear", 52.0), ("hold", 33.0)])
def test_simulated_position_fits_the_real_hour(lublin_hour, interpolation, min_fit):
    d = lublin_hour
    assert d["x"].size == 3600
    r = simulate_actuator(d["cv"], d["p1_pa"], d["p2_pa"], d["t1_degc"], actuator="A3",
                          interpolation=interpolation, rng=0)  # fmt: skip
    fit_x = fit_percent(d["x"], r.x_meas)
    fit_f = fit_percent(d["flow_t_per_h"], r.flow_t_per_h)
    print(f"real hour, A3, inputs {interpolation}: fit X {fit_x:.1f} %, fit F {fit_f:.1f} %")
    # measured on this model: linear (as DABLib's From File block feeds it) 56 %, held 39 %
    assert fit_x > min_fit
    assert fit_f > 0.0
    # the mean flow of the hour is reproduced within 10 % by the documents' Kv and pressures
    assert np.mean(r.flow_t_per_h) == pytest.approx(np.mean(d["flow_t_per_h"]), rel=0.10)
