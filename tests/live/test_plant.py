"""The simulated plant's samples: block by block equals one simulation of the whole run."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch import ParameterError
from valvewatch.live._plant import PlantFault, PlantSimulator, valve_names
from valvewatch.valve import simulate


def _run(sim, sizes):
    blocks = []
    for n in sizes:
        blocks.append(sim.next_block(n))
    p = np.concatenate([b.pressure_kpa for b in blocks], axis=1)
    y = np.concatenate([b.position_pct for b in blocks], axis=1)
    return blocks, p, y


FAULTS = [
    PlantFault("V002", "friction", 0.10, 3.0, ramp_s=5.0),
    PlantFault("V003", "offset", -5.0, 2.05),
    PlantFault("V004", "offset", -8.0, 1.0, ramp_s=6.0),
    PlantFault("V004", "friction", 0.08, 0.0),
]


@settings(max_examples=30, deadline=None)
@given(sizes=st.lists(st.integers(1, 60), min_size=1, max_size=12))
def test_blocks_equal_one_whole_simulation(sizes):
    sim = PlantSimulator(4, dt=0.1, faults=FAULTS, rng=5)
    blocks, p, y = _run(sim, sizes)
    assert [b.first for b in blocks] == list(np.cumsum([0, *sizes[:-1]]))
    u = (p - 20.0) / 80.0
    for i, name in enumerate(sim.names):
        whole = simulate(u[i], dt=0.1, faults=sim.fault_specs(name))
        np.testing.assert_allclose(y[i], 100.0 * whole, atol=1e-9, err_msg=name)


def test_healthy_faulty_and_noise():
    sim = PlantSimulator(3, dt=0.1, noise_std=0.002, rng=1, faults=[FAULTS[0]])
    _, p, y = _run(sim, [500, 500])
    assert p.shape == y.shape == (3, 1000)
    assert p.min() >= 20.0 and p.max() <= 100.0
    assert sim.names == valve_names(3) == ["V001", "V002", "V003"]
    noise = y[0] - 100 * simulate((p[0] - 20) / 80)
    assert 0.15 < noise.std() < 0.25  # 0.002 of stroke = 0.2 %
    # the valves get different inputs, and a seed reproduces them
    assert not np.allclose(p[0], p[1])
    _, p2, y2 = _run(
        PlantSimulator(3, dt=0.1, noise_std=0.002, rng=1, faults=[FAULTS[0]]), [500] * 2
    )
    np.testing.assert_array_equal(p, p2)
    np.testing.assert_array_equal(y, y2)


def test_fault_parsing_and_errors():
    assert PlantFault.parse("V002:friction:0.10:60:600") == PlantFault(
        "V002", "friction", 0.10, 60.0, 600.0
    )
    assert PlantFault.parse("V003:offset:-5:60").spec(0.1).start_sample == 600
    for bad, msg in [
        ("V002:friction:0.1", "VALVE:KIND"),
        ("V002:spring:0.1:60", "unknown fault kind"),
        ("V002:friction:x:60", "must be numbers"),
        ("V002:friction:1.5:60", "'size'"),
        ("V002:offset:-5:-1", "'start_s'"),
    ]:
        with pytest.raises(ParameterError, match=msg):
            PlantFault.parse(bad)
    with pytest.raises(ParameterError, match="fault on valve 'V009'"):
        PlantSimulator(3, faults=[PlantFault("V009", "offset", -5, 0)])
    with pytest.raises(ParameterError, match="more than one friction"):
        PlantSimulator(3, faults=[FAULTS[0], PlantFault("V002", "friction", 0.2, 9)])
