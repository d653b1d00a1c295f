"""Two stretches of one record diagnosed apart and joined: scores add, the late stretch
gives the size now, the early one the onset."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.diagnosis import PhysicalFit, diagnose_record, identify_valve, join_diagnoses
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import FaultSpec, ValveParams, simulate

DT = 0.1


@pytest.fixture(scope="module")
def healthy() -> PhysicalFit:
    g = np.random.default_rng(0)
    u = band_limited_uniform(3000, rng=g)
    y = simulate(u, ValveParams(), dt=DT, noise_std=0.002, rng=g)
    return identify_valve(u, y, DT, rng=0)


@pytest.fixture(scope="module")
def record() -> tuple[np.ndarray, np.ndarray]:
    """An offset growing 0 -> -6 kPa over samples 1000..3000, then steady to 6000."""
    g = np.random.default_rng(3)
    u = band_limited_uniform(6000, rng=g)
    f = FaultSpec("pressure_offset", -6.0, 1000, 2000)
    return u, simulate(u, ValveParams(), dt=DT, faults=[f], noise_std=0.002, rng=g)


def test_the_joined_ranking_adds_the_stretches_scores(healthy, record) -> None:
    u, y = record
    early = diagnose_record(u, y, DT, healthy, [(1200, 2000)], context=160)
    late = diagnose_record(u, y, DT, healthy, [(5000, 6000)])
    assert early is not None and late is not None
    j = join_diagnoses(early, late)
    first = {h.fault: h for h in early.hypotheses}
    now = {h.fault: h for h in late.hypotheses}
    assert {h.fault for h in j.hypotheses} == set(first) & set(now)
    for h in j.hypotheses:
        assert h.score == pytest.approx(first[h.fault].score + now[h.fault].score)
        assert h.size == now[h.fault].size and h.mode == now[h.fault].mode
        assert h.onset == first[h.fault].onset
        assert h.prediction.size == sum(b - a for a, b in j.segments)
    scores = [h.score for h in j.hypotheses]
    assert scores == sorted(scores)
    assert sum(h.probability for h in j.hypotheses) == pytest.approx(1.0)
    assert j.segments == early.segments + late.segments
    assert j.n_samples == early.n_samples + late.n_samples
    # what each shows: the size now is the full offset, the early stretch saw less of it
    assert j.best.fault == "pressure_offset" and abs(j.best.size + 6.0) < 0.3
    assert abs(early.hypothesis("pressure_offset").size) < 5.0
    assert j.best.onset is not None and 1000 <= j.best.onset <= 2000
