"""Sample stores for the dashboard's tests, written through the store's own API."""

from __future__ import annotations

import numpy as np
import pytest

from .sample_store import build_sample_store

#: End of the sample stores' last window: 2026-12-15T12:00:00Z.
END = 1_797_336_000.0


@pytest.fixture
def store(tmp_path):
    """12 valves, 60 windows each; V003 has an unacknowledged alarm (Maintenance required)."""
    return build_sample_store(tmp_path / "store", valves=12, windows=60, end=END, rng=0)


@pytest.fixture(scope="session")
def model_file(small_model_file):
    """The suite's small trained model with its rule, as a model file (``tests/conftest.py``)."""
    return small_model_file


def _monitor_config(model: str, endpoint: str, valve: str = "V003", extra: str = "") -> str:
    """A monitor configuration of one valve (browse paths in the sim-plant's namespace)."""
    return (
        f'[source]\nendpoint = "{endpoint}"\nnamespace = "urn:valvewatch:sim-plant"\n'
        "reconnect_min_s = 0.2\nreconnect_max_s = 0.4\ntimeout_s = 1.0\n"
        '[store]\npath = "store"\nflush_s = 0.3\n'
        f'[[valve]]\nname = "{valve}"\nmodel = "{model}"\ninput = "Plant/{valve}/Input"\n'
        f'position = "Plant/{valve}/Position"\ninput_range = [20.0, 100.0]\n'
        f"position_range = [0.0, 100.0]\nstale_after_s = 1.0\n{extra}"
    )


@pytest.fixture
def monitor_config():
    """``monitor_config(model, endpoint, valve="V003", extra="")``: a configuration's text."""
    return _monitor_config


@pytest.fixture(scope="session")
def fleet_results(tmp_path_factory):
    """Fleet results made by the real commands: 3 simulated valves of 0.1 day, V003 faulty.

    ``fleet simulate``, then ``fleet train`` (small networks, one worker) and ``fleet
    detect``; returns the results directory.
    """
    import csv

    from valvewatch.cli import main

    root = tmp_path_factory.mktemp("fleet")
    plant = root / "plant"
    simulate = ["fleet", "simulate", "--valves", "3", "--days", "0.1", "--seed", "3"]
    assert main([*simulate, "--out", str(plant)]) == 0
    rows = list(csv.reader((plant / "manifest.csv").open()))
    rows[0] += ["sigmoids", "starts", "references"]
    for r in rows[1:]:
        r += ["2", "1", "2"]
    with (plant / "fast.csv").open("w", newline="") as f:
        csv.writer(f).writerows(rows)
    manifest, models, results = plant / "fast.csv", plant / "models", plant / "results"
    one = ["--workers", "1"]
    assert main(["fleet", "train", str(manifest), "--out", str(models), *one]) == 0
    detect = ["fleet", "detect", str(manifest), "--models", str(models), "--out", str(results)]
    assert main([*detect, *one]) == 0
    return results


@pytest.fixture(scope="session")
def diagnosed_store(tmp_path_factory):
    """A store the monitor's own code wrote from a simulated plant: V001 healthy, V002
    with friction 5 -> 10 % of stroke from 40 s (alarm raised, priority high, diagnosed),
    and each window's samples (the position trace); 12 windows of 16 s each."""
    from valvewatch.detection import CommonThreshold, detector_config
    from valvewatch.diagnosis import identify_valve
    from valvewatch.excitation import band_limited_uniform
    from valvewatch.live import Store, ValveMonitor, load_config
    from valvewatch.live._plant import PlantFault, PlantSimulator
    from valvewatch.model import NarxPredictor, ValveModel
    from valvewatch.valve import simulate

    root = tmp_path_factory.mktemp("diagnosed")
    g = np.random.default_rng(0)
    u = band_limited_uniform(1500, rng=g)
    y = simulate(u, noise_std=0.002, rng=g)
    m = NarxPredictor(na=2, nb=2, n_sigmoids=2, n_starts=1, analysis=False, rng=0).fit(u, y)
    ValveModel(
        m,
        detector=detector_config(CommonThreshold(0.05), window=160, dt=0.1),
        physical_fit=identify_valve(u, y, 0.1, rng=0).to_dict(),
    ).save(root / "v.json")
    text = (
        '[source]\nendpoint = "opc.tcp://127.0.0.1:4840"\n'
        'namespace = "urn:valvewatch:sim-plant"\n[store]\npath = "store"\n'
    )
    for name, extra in (("V001", ""), ("V002", 'priority = "high"\n')):
        text += (
            f'[[valve]]\nname = "{name}"\nmodel = "v.json"\ninput = "Plant/{name}/Input"\n'
            f'position = "Plant/{name}/Position"\ninput_range = [20.0, 100.0]\n'
            f"position_range = [0.0, 100.0]\n{extra}"
        )
    (root / "monitor.toml").write_text(text)
    cfg = load_config(root / "monitor.toml")
    sim = PlantSimulator(
        2, dt=0.1, noise_std=0.002, faults=[PlantFault("V002", "friction", 0.10, 40.0)], rng=11
    )
    mons = [ValveMonitor(v) for v in cfg.valves]
    t0 = END - 200.0
    with Store(cfg.store_path, create=True, monitor=True) as store:
        for blk in range(10):
            b = sim.next_block(200)
            for i, mon in enumerate(mons):
                for j in range(200):
                    t = t0 + (200 * blk + j) * 0.1
                    mon.add("input", t, float(b.pressure_kpa[i, j]))
                    mon.add("position", t, float(b.position_pct[i, j]))
                mon.process()
                mon.diagnose_pending()
                mon.commit(store, now=t)
    return cfg.store_path


@pytest.fixture(scope="session")
def loop_results(tmp_path_factory):
    """Fleet results of loops only, made by ``fleet_loop_check`` on simulated records: a
    sticking flow valve, a sticking level valve, a healthy flow loop under aggressive
    tuning, and a file that cannot be read (that loop fails); returns the results."""
    import pandas as pd

    from valvewatch.fleet import fleet_loop_check, read_loop_manifest
    from valvewatch.loops import SimulatedCase, simulated_case

    root = tmp_path_factory.mktemp("loops")
    cases = {
        "FIC-ST1": SimulatedCase("flow", "stiction", 5.0, 2.0, "choudhury", 11),
        "LIC-ST1": SimulatedCase("level", "stiction", 6.0, 2.0, "choudhury", 21),
        "FIC-OK1": SimulatedCase("flow", "aggressive", 0.0, 0.0, "choudhury", 13),
    }
    rows = []
    for name, case in cases.items():
        rec = simulated_case(case)
        frame = pd.DataFrame({"time_s": rec.time_s, "OP": rec.op, "PV": rec.pv, "SP": rec.sp})
        frame.to_csv(root / f"{name}.csv", index=False)
        rows.append(f"{name},{name}.csv,{case.loop_type}")
    (root / "broken.csv").write_text("time_s,OP,PV\n0,50,1\n1,abc,2\n")
    rows.append("BROKEN,broken.csv,flow")
    (root / "manifest.csv").write_text("loop,path,loop-type\n" + "\n".join(rows) + "\n")
    run = fleet_loop_check(read_loop_manifest(root / "manifest.csv"), root / "results", workers=1)
    assert [o.state for o in run.outcomes] == ["done"] * 3 + ["failed"]
    return root / "results"
