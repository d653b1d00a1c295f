"""Valves judged together (process_many) give what each valve judged alone gives, to the bit."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from valvewatch.detection import CommonThreshold
from valvewatch.excitation import band_limited_uniform
from valvewatch.live.monitor import process_many
from valvewatch.live.monitor._monitor import ValveMonitor
from valvewatch.model import NarxPredictor, _kernels
from valvewatch.valve import FaultSpec, simulate

from .test_monitor_core import T0, _cfg


def _fit(seed: int, na: int, nb: int, n_sigmoids: int) -> NarxPredictor:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(800, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=na, nb=nb, n_sigmoids=n_sigmoids, n_starts=1, analysis=False, rng=seed)
    return m.fit(u, y)


def _streams(n_valves: int, n: int = 1200):
    """Each valve's samples: a fault on some, a few bad samples and a hole (a gap)."""
    out = []
    for i in range(n_valves):
        g = np.random.default_rng(100 + i)
        u = band_limited_uniform(n, rng=g)
        faults = [FaultSpec("friction", 0.12, 700)] if i % 3 == 0 else []
        y = simulate(u, faults=faults, noise_std=0.002, rng=g)
        keep = np.ones(n, bool)
        keep[500 + 7 * i : 530 + 7 * i] = False  # a 3 s hole: a new segment
        good = g.uniform(size=n) > 0.01
        out.append((T0 + np.arange(n)[keep] * 0.1, 20 + 80 * u[keep], y[keep], good[keep]))
    return out


def test_valves_judged_together_equal_valves_judged_one_by_one(small_model, monkeypatch):
    small, _rule = small_model
    small.predict(band_limited_uniform(30_000, rng=0))  # the compiled kernel loaded
    assert _kernels.free_run_batch.signatures
    models = [small, _fit(1, 2, 2, 2), _fit(2, 1, 1, 3)]  # two shapes, three parameter sets
    cfgs = [_cfg(models[i % 3], CommonThreshold(0.01), name=f"V{i:03d}") for i in range(9)]
    alone = [ValveMonitor(c) for c in cfgs]
    together = [ValveMonitor(c) for c in cfgs]
    calls = []
    rows = _kernels.free_run_rows
    monkeypatch.setattr(_kernels, "free_run_rows", lambda *x: calls.append(1) or rows(*x))
    streams = _streams(len(cfgs))
    rng = np.random.default_rng(0)
    k = 0
    n_min = min(s[0].size for s in streams)
    judged_alone = judged_together = 0
    while k < n_min:  # every valve's samples arrive in the same irregular chunks
        m = int(rng.integers(1, 60))
        for (t, p, y, good), a, b in zip(streams, alone, together, strict=True):
            for i in range(k, min(k + m, n_min)):
                for mon in (a, b):
                    mon.add("input", t[i], p[i], bool(good[i]))
                    mon.add("position", t[i], y[i])
        k += m
        judged_alone += sum(a.process() for a in alone)
        judged_together += sum(process_many(together))
    assert judged_alone == judged_together > 9 * 5
    assert len(calls) > 0  # the batched kernel ran ...
    assert len(calls) <= 2 * (n_min // 30 + 5)  # ... once per shape and round, not per valve
    faulty = 0
    for a, b in zip(alone, together, strict=True):
        assert len(a.pending) == len(b.pending)
        for pa, pb in zip(a.pending, b.pending, strict=True):
            assert pa.verdict == pb.verdict  # energies, score, verdict: the same floats
            assert (pa.start_time, pa.end_time) == (pb.start_time, pb.end_time)
            assert pa.evidence == pb.evidence
            np.testing.assert_array_equal(pa.trace.predicted, pb.trace.predicted)
            faulty += pa.verdict.faulty
        sa, sb = a.det.state(), b.det.state()
        assert sa == sb
    assert 0 < faulty < judged_alone  # faulty and healthy windows both compared


def test_statuses_are_shown_in_the_order_their_windows_ended(tmp_path, model_file):
    pytest.importorskip("asyncua")
    from valvewatch.live.config._config import load_config
    from valvewatch.live.opcua._server import PublishedStatus
    from valvewatch.live.opcua._service import MonitorService
    from valvewatch.ne107 import NE107

    from .test_service import CONFIG, VALVE

    names = ["V001", "V002", "V003", "V004", "V005"]
    valves = "".join(
        VALVE.format(name=n).replace('"v.json"', f'"{model_file.name}"') for n in names
    )
    (tmp_path / "m.toml").write_text(
        CONFIG.format(endpoint="opc.tcp://127.0.0.1:4999", valves=valves)
    )
    service = MonitorService(load_config(tmp_path / "m.toml"))
    ends = {"V001": T0 + 3.0, "V002": T0 + 1.0, "V003": None, "V004": T0 + 1.0, "V005": T0 + 2.0}
    shown: list[str] = []

    class Server:
        async def publish(self, valve, st, *, force=False):
            shown.append(valve)

    service.server = Server()  # type: ignore[assignment]
    service.published_status = lambda v: PublishedStatus(  # type: ignore[method-assign]
        NE107.NORMAL, (), "normal", last_window_end=ends[v]
    )
    service._dirty.update(names)
    assert asyncio.run(service.publish()) == 5
    # a status without a window first, then by window end; V002 and V004 ended together
    assert shown == ["V003", "V002", "V004", "V005", "V001"]
