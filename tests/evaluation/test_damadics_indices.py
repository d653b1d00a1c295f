"""The DAMADICS indices on hand-made decision signals with known answers."""

import numpy as np
import pytest

from valvewatch._errors import ParameterError
from valvewatch.evaluation.damadics._indices import (
    TimeZones,
    detection_indices,
    high_time,
    isolation_indices,
    last_leading_edge,
    mismatch_isolation_rate,
)

T = np.arange(1600.0)  # 1 s samples, 0..1599 s
Z = TimeZones(300.0, 900.0, 1500.0)  # an abrupt scenario
RAMP = np.clip((T - 900.0) / 600.0, 0.0, 1.0)  # a strength ramp reaching 1 at 1500 s


def dd(*spans: tuple[float, float]) -> np.ndarray:
    d = np.zeros(T.size, dtype=bool)
    for a, b in spans:
        d[(T >= a) & (T < b)] = True
    return d


def test_zones_of_table_1():
    assert TimeZones.for_development(0.0) == Z
    assert TimeZones.for_development(900.0).t_hor == 2400.0
    assert TimeZones.for_development(3600.0).t_hor == 5100.0
    assert TimeZones.for_development(84000.0).t_hor == 85500.0


def test_never_fires():
    r = detection_indices(dd(), T, Z, RAMP)
    assert (r.t_dt, r.r_fd, r.r_td, r.f_sd, r.detected) == (None, 0.0, 0.0, None, False)


def test_fires_at_the_fault_and_stays_high():
    r = detection_indices(dd((930.0, 1600.0)), T, Z, RAMP)
    assert r.t_dt == 30.0
    assert r.r_fd == 0.0
    assert r.r_td == pytest.approx(570.0 / 600.0)
    assert r.f_sd == pytest.approx(30.0 / 600.0)
    assert r.detected


def test_several_rising_edges_take_the_last():
    # a false alarm of 60 s, then flicker after the fault, then permanent from 1000 s
    d = dd((400.0, 460.0), (905.0, 915.0), (950.0, 960.0), (1000.0, 1600.0))
    r = detection_indices(d, T, Z, RAMP)
    assert r.t_dt == 100.0
    assert r.r_fd == pytest.approx(60.0 / 600.0)
    assert r.r_td == pytest.approx((10 + 10 + 500) / 600.0)
    assert r.f_sd == pytest.approx(100.0 / 600.0)
    assert r.detected


def test_fires_before_the_fault_and_never_falls_is_no_detection():
    r = detection_indices(dd((800.0, 1600.0)), T, Z, RAMP)
    assert r.t_dt is None and r.f_sd is None and not r.detected
    assert r.r_fd == pytest.approx(100.0 / 600.0)
    assert r.r_td == 1.0


def test_high_through_the_whole_zone():
    r = detection_indices(np.ones(T.size, dtype=bool), T, Z, RAMP)
    assert (r.t_dt, r.r_fd, r.r_td, r.detected) == (None, 1.0, 1.0, False)
    # the set-up zone is ignored: high from t = 0 gives a leading edge at t_on
    assert last_leading_edge(np.ones(T.size, dtype=bool), T, Z) == 300.0


def test_falls_before_the_horizon_is_not_detected_but_timed():
    r = detection_indices(dd((920.0, 1100.0)), T, Z, RAMP)
    assert r.t_dt == 20.0 and not r.detected
    assert r.r_td == pytest.approx(180.0 / 600.0)


def test_edges_after_the_horizon_do_not_count():
    r = detection_indices(dd((1000.0, 1200.0), (1550.0, 1600.0)), T, Z, RAMP)
    assert r.t_dt == 100.0
    assert r.r_td == pytest.approx(200.0 / 600.0)
    assert not r.detected


def test_false_alarms_in_the_setup_zone_are_ignored():
    r = detection_indices(dd((0.0, 299.0), (950.0, 1600.0)), T, Z)
    assert r.r_fd == 0.0 and r.t_dt == 50.0 and r.f_sd is None


def test_coarser_sampling_counts_time_not_samples():
    t = np.arange(0.0, 1600.0, 10.0)
    d = (t >= 1000.0) & (t < 1100.0)
    assert high_time(d, t, 900.0, 1500.0) == 100.0
    assert high_time(d, t, 1050.0, 1500.0) == 50.0
    r = detection_indices(d, t, Z)
    assert r.r_td == pytest.approx(100.0 / 600.0)


def test_accepts_zero_one_integers():
    a = detection_indices(dd((930.0, 1600.0)).astype(int), T, Z)
    assert a.t_dt == 30.0


def test_isolation_indices_and_mismatch_rate():
    cid = np.zeros(T.size)
    cid[(T >= 300) & (T < 600)] = 2  # two wrong diagnoses over 300 s
    r = isolation_indices(dd((960.0, 1600.0)), T, Z, RAMP, cid)
    assert r.t_it == 60.0 and r.r_fi == 0.0
    assert r.r_ti == pytest.approx(540.0 / 600.0)
    assert r.f_si == pytest.approx(0.1)
    assert r.r_mi == pytest.approx(2 * 300.0 / 1200.0)
    assert mismatch_isolation_rate(np.ones(T.size), T, Z) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("args", "word"),
    [
        ((np.zeros(5, dtype=bool), np.arange(4.0)), "time_s"),
        ((np.full(4, 2), np.arange(4.0)), "binary"),
        ((np.zeros(4, dtype=bool), np.array([0.0, 1.0, 3.0, 4.0])), "uniformly"),
    ],
)
def test_bad_signals_are_refused(args, word):
    with pytest.raises(ParameterError, match=word):
        detection_indices(*args, TimeZones(0.5, 1.5, 3.0))


def test_bad_zones_are_refused():
    with pytest.raises(ParameterError, match="t_from"):
        TimeZones(900.0, 300.0, 1500.0)
    with pytest.raises(ParameterError, match="t_hor"):
        TimeZones(300.0, 900.0, 900.0)
