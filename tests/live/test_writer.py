"""The store writer: commits in order off the event loop, backpressure, errors, the drain."""

from __future__ import annotations

import asyncio
import logging
import threading
import time

import pytest

from valvewatch.live import Store
from valvewatch.live.store._writer import StoreWriteError, StoreWriter


def test_jobs_run_in_order_on_their_own_thread(tmp_path):
    Store(tmp_path / "s", create=True).close()
    w = StoreWriter(tmp_path / "s", max_queued=100).start()
    seen = []
    futs = [
        w.submit(lambda s, i=i: seen.append((i, threading.current_thread().name)))
        for i in range(50)
    ]
    w.close()
    assert all(f is not None and f.done() and f.exception() is None for f in futs)
    assert [i for i, _ in seen] == list(range(50))
    assert {name for _, name in seen} == {"store-writer"}
    assert w.written == 50


def test_a_full_queue_refuses_without_blocking_and_nothing_is_lost(tmp_path):
    Store(tmp_path / "s", create=True).close()
    w = StoreWriter(tmp_path / "s", max_queued=2).start()
    go = threading.Event()
    done = []
    first = w.submit(lambda s: go.wait(10) and done.append(0))
    for _ in range(100):  # the thread has taken the first job
        if w.queued == 0:
            break
        time.sleep(0.01)
    assert w.submit(lambda s: done.append(1)) is not None
    assert w.submit(lambda s: done.append(2)) is not None
    assert w.full()
    assert w.submit(lambda s: done.append(3)) is None  # refused: the caller keeps it
    go.set()
    assert w.submit(lambda s: done.append(3), block=True) is not None  # waits for room
    w.close()
    assert first is not None and first.result() is None
    assert done == [0, 1, 2, 3]


def test_the_first_failing_job_stops_the_writer_with_one_clear_error(tmp_path):
    Store(tmp_path / "s", create=True).close()
    w = StoreWriter(tmp_path / "s").start()
    ran = []

    def full(store):
        raise OSError(28, "No space left on device")

    a = w.submit(lambda s: ran.append("a"))
    b = w.submit(full, what="valve V001")
    c = w.submit(lambda s: ran.append("c"))
    w.close()
    assert a is not None and a.exception() is None
    assert ran == ["a"]  # nothing after the failure touches the store
    for f in (b, c):
        assert f is not None and isinstance(f.exception(), StoreWriteError)
    msg = str(w.error)
    assert "valve V001" in msg and "No space left on device" in msg and "\n" not in msg
    late = w.submit(lambda s: ran.append("d"))
    assert late is not None and isinstance(late.exception(), StoreWriteError)


def test_a_missing_store_is_reported_when_the_writer_starts(tmp_path):
    from valvewatch._errors import DataError

    with pytest.raises(DataError, match="not a valvewatch store"):
        StoreWriter(tmp_path / "nothing").start()


# --- the service -------------------------------------------------------------------------


def _scenario(tmp_path, sim_seconds, **service_kw):
    from valvewatch.live._plant import PlantSimulator
    from valvewatch.live.config._config import load_config
    from valvewatch.live.opcua._service import MonitorService
    from valvewatch.live.opcua._simplant import SimPlantServer

    from .helpers import all_arrived, wait_until
    from .test_service import CONFIG, VALVE

    async def run():
        sim = PlantSimulator(3, dt=0.1, noise_std=0.002, rng=5)
        plant = SimPlantServer(sim, "opc.tcp://127.0.0.1:0", speed=20.0, duration_s=sim_seconds)
        await plant.start()
        valves = "".join(VALVE.format(name=n) for n in sim.names)
        (tmp_path / "m.toml").write_text(CONFIG.format(endpoint=plant.endpoint, valves=valves))
        service = MonitorService(load_config(tmp_path / "m.toml"), **service_kw)
        task = asyncio.ensure_future(service.run(handle_signals=False))
        error = None
        try:
            for _ in range(400):
                if service.connected or task.done():
                    break
                await asyncio.sleep(0.05)
            feed = asyncio.ensure_future(plant.run(duration_s=sim_seconds))
            await asyncio.wait([feed, task], return_when=asyncio.FIRST_COMPLETED)
            if not task.done():  # the last samples in, unless the service stopped
                last = plant.source_time(plant.samples_published - 1)
                arrived = all_arrived(service, last)
                await wait_until(lambda: task.done() or arrived(), "the last samples")
        finally:
            service.stop()
            try:
                await asyncio.wait_for(task, 30)
            except StoreWriteError as exc:
                error = exc
            await plant.stop()
        return service, error

    return asyncio.run(asyncio.wait_for(run(), 150))


def _check_store(path, service):
    """Every committed window is stored once, in order, and nothing uncommitted is left."""
    with Store(path) as s:
        h = s.history()
        for v in service.monitors:
            st = s.state(v)
            hv = h[h["valve"] == v]
            assert hv["seq"].tolist() == list(range(1, st.window_seq + 1))
    with Store(path, monitor=True) as s:
        assert s.recover() == []


pytest.importorskip("asyncua")


@pytest.mark.slow
def test_a_slow_disk_holds_windows_back_visibly_and_the_stop_writes_them_all(
    tmp_path, model_file, monkeypatch, caplog
):
    from valvewatch.live.store import _store

    real = _store.write_parts

    def slow(*a, **k):
        time.sleep(0.4)
        return real(*a, **k)

    monkeypatch.setattr(_store, "write_parts", slow)
    caplog.set_level(logging.INFO, logger="valvewatch.live.store._writer")
    service, error = _scenario(tmp_path, 96.0, max_queued=1)
    assert error is None
    assert any("store writer is behind" in r.getMessage() for r in caplog.records)
    _check_store(service.cfg.store_path, service)
    with Store(service.cfg.store_path) as s:
        for v, m in service.monitors.items():
            # the stop wrote everything the monitor judged: 6 windows of 16 s each
            assert m.in_flight == 0
            assert s.state(v).window_seq == m.seq >= 5


@pytest.mark.slow
def test_a_full_disk_stops_the_service_with_one_line_and_leaves_the_store_whole(
    tmp_path, model_file, monkeypatch
):
    from valvewatch.live.store import _store

    real = _store.write_parts
    calls = [0]
    written = []  # the windows of the commits that got through

    def fill_up(*a, **k):
        calls[0] += 1
        if calls[0] > 4:
            raise OSError(28, "No space left on device")
        written.append(len(a[2]))
        return real(*a, **k)

    monkeypatch.setattr(_store, "write_parts", fill_up)
    service, error = _scenario(tmp_path, 96.0)
    assert isinstance(error, StoreWriteError)
    assert "No space left on device" in str(error) and "\n" not in str(error)
    assert "resumes" in str(error)
    monkeypatch.setattr(_store, "write_parts", real)
    _check_store(service.cfg.store_path, service)
    with Store(service.cfg.store_path) as s:
        assert sum(s.state(v).window_seq for v in s.valves()) == sum(written) >= 4
