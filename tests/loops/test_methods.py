"""Each stiction method on signals whose answer is known from the method's own definition."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.data import LoopRecord
from valvewatch.loops import (
    CANNOT_TELL,
    NO_STICTION,
    STICTION,
    bicoherence_test,
    fit_hammerstein,
    hammerstein_test,
    he_curve_fit,
    horch_phase,
    horch_test,
    loop_signals,
    nonlinearity_indices,
)
from valvewatch.loops._curve_fit import sine_triangle_errors
from valvewatch.loops._hammerstein import process_sign
from valvewatch.loops._horch import camel_separation
from valvewatch.valve import stiction_response

K = np.arange(1200)
P = 60.0  # period, samples


def _triangle(k):
    return 2.0 * np.abs(((k / P) % 1.0) - 0.5) * 2.0 - 1.0


def _signals(op, pv, loop_type="flow", dt=10.0):
    return loop_signals(LoopRecord(op=op, pv=pv, dt=dt, loop_type=loop_type))


def test_horch_phase_is_odd_for_a_triangle_and_its_square_and_even_for_opposite_sines():
    square = np.sign(np.sin(2 * np.pi * K / P))
    tri = np.cumsum(-square)  # the integral action of the square error: a triangle
    phi, _, _ = horch_phase(tri, square)
    assert phi > 0.9
    phi, _, _ = horch_phase(np.sin(2 * np.pi * K / P), -np.sin(2 * np.pi * K / P))
    assert phi < 0.1
    # the test's verdicts at its thresholds
    assert horch_test(_signals(50 + tri / 10, 100 + square)).verdict == STICTION
    s = _signals(50 + np.sin(2 * np.pi * K / P), 100 - np.sin(2 * np.pi * K / P))
    assert horch_test(s).verdict == NO_STICTION


def test_camel_separation_of_one_hump_and_of_two():
    g = np.random.default_rng(0)
    assert camel_separation(g.normal(size=3000)) < 0.3
    assert camel_separation(np.sin(2 * np.pi * K / 37.0)) > 0.85
    spikes = np.zeros(3000)
    spikes[::50] = 10.0 * g.choice([-1, 1], 60)
    assert camel_separation(spikes + 0.1 * g.normal(size=3000)) < 0.3


def test_horch_level_test_reads_the_second_difference_of_the_level():
    level_tri = 50 + _triangle(K)  # a stuck valve's level ramps: a triangle
    level_sine = 50 + np.sin(2 * np.pi * K / P)
    op = 50 + np.sin(2 * np.pi * K / P + 1.0)
    assert horch_test(_signals(op, level_tri, "level")).verdict == STICTION
    assert horch_test(_signals(op, level_sine, "level")).verdict == NO_STICTION


def test_he_curve_fit_tells_a_triangle_from_a_sine():
    e_sin, e_tri, used = sine_triangle_errors(_triangle(K))
    assert used >= 30 and e_sin > 5 * e_tri
    e_sin, e_tri, _ = sine_triangle_errors(np.sin(2 * np.pi * K / P))
    assert e_tri > 5 * e_sin
    r = he_curve_fit(_signals(50 + _triangle(K), 100 + np.sign(np.sin(2 * np.pi * K / P))))
    assert r.verdict == STICTION and r.statistic > 0.6
    r = he_curve_fit(_signals(50 + np.sin(2 * np.pi * K / P), 100 + np.cos(2 * np.pi * K / P)))
    assert r.verdict == NO_STICTION and r.statistic < 0.4
    assert he_curve_fit(_signals(50 + 0.001 * K, 100 + 0.001 * K)).verdict == CANNOT_TELL


def test_bicoherence_sees_quadratic_phase_coupling():
    g = np.random.default_rng(3)
    n = 4096
    k = np.arange(n)
    f1, f2 = 0.11, 0.19
    ph1, ph2 = g.uniform(0, 6, 2)
    pair = np.cos(2 * np.pi * f1 * k + ph1) + np.cos(2 * np.pi * f2 * k + ph2)
    coupled = pair + np.cos(2 * np.pi * (f1 + f2) * k + ph1 + ph2) + 0.5 * g.normal(size=n)
    _, nli_c, _ = nonlinearity_indices(coupled)
    _, nli_g, _ = nonlinearity_indices(g.normal(size=n))
    assert nli_c > 3 * nli_g
    r = bicoherence_test(_signals(50 + coupled[:1200], 100 + coupled[:1200]))
    assert r.verdict == STICTION and r.details["nli"] == pytest.approx(r.statistic)
    short = bicoherence_test(_signals(50 + coupled[:150], 100 + coupled[:150]))
    assert short.verdict == CANNOT_TELL


def _fit_open_loop(op, pv, loop_type="flow"):
    """An open loop has no controller to read the gain's sign from: it is given."""
    return fit_hammerstein(_signals(op, pv, loop_type), gain_sign=1.0)


def _sticky_open_loop(s, j, seed=0, n=1500, gain=2.0, noise=0.05):
    """A slowly wandering OP through a sticking valve into a static process (known S, J).

    The OP swings well beyond S, so that the valve also slides (else gain and J trade
    off: a valve that only ever jumps between two places shows neither)."""
    g = np.random.default_rng(seed)
    op = 50 + 8 * np.sin(2 * np.pi * np.arange(n) / 300) + np.cumsum(g.normal(0, 0.05, n))
    pv = 20 + gain * stiction_response(op, s, j) + noise * g.normal(size=n)
    return op, pv


@pytest.mark.parametrize(("s", "j"), [(2.0, 1.0), (4.0, 0.0), (3.0, 3.0), (6.0, 2.0)])
def test_the_hammerstein_fit_recovers_the_stiction_it_was_made_with(s, j):
    op, pv = _sticky_open_loop(s, j)
    fit = _fit_open_loop(op, pv)
    assert fit.size_pct == pytest.approx(s, abs=0.2)
    assert fit.slip_jump_pct == pytest.approx(j, abs=0.35 * s + 0.1)
    assert fit.interval_pct[0] <= fit.size_pct <= fit.interval_pct[1]
    assert fit.stiction_r2 > 0.97 and fit.gain == pytest.approx(2.0, rel=0.05)
    assert hammerstein_test(_signals(op, pv), fit).verdict == STICTION


def test_the_gain_sign_is_read_from_the_controllers_action():
    """In closed loop the OP kicks with the error (proportional action): the sign of the
    process gain; an open loop's PV follows the OP instead, the opposite correlation."""
    g = np.random.default_rng(5)
    n = 2000
    pv, op, integral = np.zeros(n), np.zeros(n), 0.0
    for k in range(1, n):  # a PI loop on a first-order process with a positive gain
        pv[k] = 0.8 * pv[k - 1] + 0.2 * 1.5 * op[k - 1] + 0.3 * g.normal()
        e = 0.0 - pv[k]
        integral += 0.1 * e
        op[k] = 0.8 * e + integral
    closed = _signals(50 + op, 50 + pv)
    assert process_sign(closed) == 1.0
    o2 = np.cumsum(g.normal(size=n))
    assert process_sign(_signals(50 + o2, 50 + 2 * o2 + 0.1 * g.normal(size=n))) == -1.0


def test_the_hammerstein_fit_of_a_linear_valve_finds_no_stiction_to_speak_of():
    op, pv = _sticky_open_loop(0.0, 0.0)
    fit = _fit_open_loop(op, pv)
    assert fit.linear_r2 > 0.99
    assert fit.explained < 0.002 and fit.size_pct < 0.3


def test_a_level_is_fitted_on_its_rate_of_change():
    op, _ = _sticky_open_loop(3.0, 1.0, seed=4)
    flow = stiction_response(op, 3.0, 1.0)
    level = 40 + np.cumsum(0.05 * (flow - flow.mean()))
    fit = _fit_open_loop(op, level, "level")
    assert fit.size_pct == pytest.approx(3.0, abs=0.25)
    assert fit.target.size == op.size - 1


def test_no_movement_gives_no_fit():
    assert fit_hammerstein(_signals(np.full(300, 40.0), 1 + np.sin(np.arange(300.0)))) is None
    assert hammerstein_test(_signals(np.full(300, 40.0), np.sin(np.arange(300.0)))).verdict == (
        CANNOT_TELL
    )


def test_the_shape_tests_cannot_tell_when_a_period_has_too_few_samples_for_its_harmonics():
    k = np.arange(1200)
    for period, he_can, horch_can in ((8.0, False, False), (13.0, False, True), (60.0, True, True)):
        tri = 2.0 * np.abs(((k / period) % 1.0) - 0.5) * 2.0 - 1.0
        square = 100 + np.sign(np.sin(2 * np.pi * k / period + 0.1))
        he = he_curve_fit(_signals(50 + tri, square))
        assert (he.verdict != CANNOT_TELL) == he_can, period
        level = horch_test(_signals(50 + np.sin(2 * np.pi * k / period), 50 + tri, "level"))
        assert (level.verdict != CANNOT_TELL) == horch_can, period
        if not horch_can:
            assert "samples a period" in level.reason
