"""The data-driven stiction models in the loop's valve slot."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from valvewatch import ParameterError
from valvewatch.cli import main
from valvewatch.closedloop import (
    LoadDisturbance,
    ManualStretches,
    SetpointSchedule,
    simulate_loop,
    stiction_valve,
)
from valvewatch.valve import stiction_response

OP = np.r_[np.linspace(50, 60, 200), np.linspace(60, 45, 300), np.full(100, 45.0),
           50 + 5 * np.sin(np.linspace(0, 12, 400))]  # fmt: skip


@pytest.mark.parametrize("model", ["choudhury", "he"])
@pytest.mark.parametrize(("s", "j"), [(4.0, 2.0), (3.0, 0.0), (2.0, 2.0)])
@pytest.mark.slow
def test_open_loop_equals_the_stiction_response(model, s, j):
    rec = simulate_loop(OP.size * 0.1, manual=ManualStretches(always=True), manual_op=OP,
                        valve=stiction_valve(model, size_pct=s, slip_jump_pct=j),
                        setpoint=SetpointSchedule(interval_s=None))  # fmt: skip
    ref = stiction_response(OP, s, j, model=model) / 100.0
    np.testing.assert_allclose(rec.position, ref, rtol=0, atol=1e-12)  # op / 100 * 100


def test_a_sticky_valve_makes_a_flow_loop_hunt():
    kw = {"process": "flow", "load": LoadDisturbance(walk_std=0.05), "rng": 3,
          "setpoint": SetpointSchedule(interval_s=None)}  # fmt: skip
    sticky = simulate_loop(1800.0, valve=stiction_valve(size_pct=5.0, slip_jump_pct=3.0), **kw)
    smooth = simulate_loop(1800.0, valve=stiction_valve(size_pct=0.0, slip_jump_pct=0.0), **kw)
    moves = np.count_nonzero(np.diff(sticky.trace.position))
    assert moves < 0.2 * np.count_nonzero(np.diff(smooth.trace.position))  # stick, then slip
    assert np.std(sticky.pv - sticky.sp) > 2 * np.std(smooth.pv - smooth.sp)


def test_bad_parameters_are_refused():
    with pytest.raises(ParameterError, match="model"):
        stiction_valve("karnopp", size_pct=1.0, slip_jump_pct=0.5)
    with pytest.raises(ParameterError, match="size_pct"):
        stiction_valve(size_pct=-1.0, slip_jump_pct=0.5)


def test_simulate_loop_with_a_stiction_model_from_the_command_line(tmp_path):
    out = tmp_path / "sticky.csv"
    argv = ["simulate", "--loop", "--valve", "he", "--stiction-size", "6", "--slip-jump", "2",
            "--loop-type", "level", "--duration", "600", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    df = pd.read_csv(out)
    assert len(df) == 6000 and df.position.between(0, 1).all()
    assert main([*argv[:-1], str(tmp_path / "x.csv"), "--fault", "friction:0.1"]) == 2
