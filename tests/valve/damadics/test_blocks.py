"""The DAMADICS kernel's block functions on their own: known answers for single blocks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from valvewatch.valve.damadics import _actuator as blk


def backlash_trace(u: list[float], width: float) -> list[float]:
    y, rising, u_prev = u[0], 1.0, u[0]
    out = []
    for x in u:
        y, rising = blk._backlash(x, width, u_prev, rising, y)
        u_prev = x
        out.append(y)
    return out


def test_backlash_follows_half_a_dead_band_behind_and_holds_on_reversal() -> None:
    up = [0.0, 0.1, 0.2, 0.3]
    down = [0.25, 0.2, 0.1, 0.0]
    y = backlash_trace(up + down, 0.1)
    # rising from rest at 0: held until u passes 0.05, then u - 0.05
    assert y[:4] == pytest.approx([0.0, 0.05, 0.15, 0.25])
    # reversing: held at 0.25 inside the band, until u + 0.05 falls below it
    assert y[4:6] == pytest.approx([0.25, 0.25])
    assert y[6:] == pytest.approx([0.15, 0.05])


def test_backlash_of_zero_width_is_the_identity() -> None:
    u = list(np.sin(np.linspace(0, 6, 40)))
    assert backlash_trace(u, 0.0) == pytest.approx(u)


def test_controller_updates_every_period_and_holds_in_between() -> None:
    phase, cvi, outs = 0, 0.0, []
    for k in range(7):
        cvi, phase = blk.controller(phase, 3, cvi, 100.0, 0.5, 0.5 - 0.001 * (k + 1))
        outs.append(cvi)
    # P action 100 * error, recomputed at steps 0, 3, 6 only
    assert outs == pytest.approx([0.1, 0.1, 0.1, 0.4, 0.4, 0.4, 0.7])


def test_controller_output_saturates_at_one() -> None:
    cvi, _ = blk.controller(0, 14, 0.0, 100.0, 1.0, 0.0)
    assert cvi == 1.0


def test_ep_transducer_has_a_dead_zone_and_saturates() -> None:
    assert abs(blk.ep_transducer(0.4, 0.0)) < 0.02
    assert abs(blk.ep_transducer(-0.5, 0.0)) < 0.02
    assert blk.ep_transducer(1.0, 0.0) == 1.0
    assert blk.ep_transducer(-1.0, 0.0) == -0.55
    # f12 scales the output down: full strength closes the air valve
    assert blk.ep_transducer(1.0, 1.0) == 0.0


def test_fault_element_is_a_step_or_a_ramp_between_start_and_stop() -> None:
    val, start = np.array([0.5, 1.0]), np.array([10.0, 10.0])
    ramp, stop = np.array([0.0, 100.0]), np.array([np.inf, 50.0])
    assert blk.fault(9.9, val, start, ramp, stop, 0) == 0.0
    assert blk.fault(10.0, val, start, ramp, stop, 0) == 0.5
    assert blk.fault(35.0, val, start, ramp, stop, 1) == pytest.approx(0.25)
    assert blk.fault(50.0, val, start, ramp, stop, 1) == 0.0


def test_rk4_integrates_the_set_point_lags_to_fourth_order() -> None:
    # y1' = (u - y1) / tau, y2' = (y1 - y2) / tau from rest under a unit step: known answer
    tau, h, n = 0.3, 0.0025, 400
    y1 = y2 = 0.0
    m, pabs, vel, xr = 0.01, 1e5, 0.0, 0.0
    for _ in range(n):
        # no air flow, no diaphragm area, no force: only the lags move
        y1, y2, m, pabs, vel, xr = blk.rk4(
            h, 1.0, y1, y2, m, pabs, vel, xr, tau, 1.0, 0.0, 0.0, 1e-3, 1e5, 0.0, 1.0, 1.0,
            True, False, 0.02,
        )  # fmt: skip
    t = n * h
    assert y1 == pytest.approx(1 - math.exp(-t / tau), abs=1e-9)
    assert y2 == pytest.approx(1 - (1 + t / tau) * math.exp(-t / tau), abs=1e-9)
    # nothing pushes the rod (zero force, resting on the lower bound): it stays
    assert (vel, xr, pabs, m) == (0.0, 0.0, 1e5, 0.01)
