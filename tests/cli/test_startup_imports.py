"""Short commands import only what they use: the heavy libraries stay out of sys.modules.

Start-up time is mostly imports, so what a command imports is checked, not timed (a
timing would depend on the machine's load): each case runs in a fresh interpreter and
lists the modules it ended with.
"""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.detection import calibrate_one_class_rule, detector_config
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor, ValveModel
from valvewatch.valve import simulate

from ..helpers import modules_after

#: Never imported by the command line itself, nor by a detect run on a plain CSV record.
HEAVY = {"asyncua", "dask", "distributed", "matplotlib", "pandas", "pyarrow", "scipy", "numba"}
HEAVY |= {"starlette", "uvicorn", "httpx"}


def _top_level_after(code: str) -> set[str]:
    """The top-level packages a fresh process has imported after ``code``."""
    return {m.split(".")[0] for m in modules_after(code)}


def test_importing_the_cli_imports_no_heavy_library():
    assert _top_level_after("import valvewatch.cli") & (HEAVY | {"numpy"}) == set()


@pytest.fixture(scope="module")
def model_and_record(tmp_path_factory):
    d = tmp_path_factory.mktemp("startup")
    g = np.random.default_rng(0)
    u, uv, uc, ur = (band_limited_uniform(n, rng=g) for n in (3000, 2000, 6000, 2000))
    y, yv, yc, yr = (simulate(x, noise_std=0.002, rng=g) for x in (u, uv, uc, ur))
    m = NarxPredictor(n_sigmoids=4, n_starts=1, analysis=False, selection="nrmse", rng=0)
    m = m.fit(u, y, uv, yv)
    m = ValveModel(
        m, detector=detector_config(calibrate_one_class_rule(m, uc, yc), window=160, dt=0.1)
    )
    m.save(d / "model.json")
    rows = "".join(
        f"{0.1 * k:.10g},{20 + 80 * a:.10g},{b:.10g}\n"
        for k, (a, b) in enumerate(zip(ur, yr, strict=True))
    )
    (d / "record.csv").write_text("time_s,pressure_kpa,position\n" + rows)
    return d / "model.json", d / "record.csv"


@pytest.mark.parametrize("extra", [[], ["--json"]])
@pytest.mark.slow
def test_detect_on_a_plain_record_imports_no_heavy_library(model_and_record, extra):
    model, record = model_and_record
    code = (
        "import contextlib, io\nfrom valvewatch.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()) as f:\n"
        f"    code = main(['-q', 'detect', {str(model)!r}, {str(record)!r}, *{extra!r}])\n"
        "assert code in (0, 1), code\nassert 'windows' in f.getvalue()"
    )
    assert _top_level_after(code) & HEAVY == set()


@pytest.mark.slow
def test_the_check_sees_a_heavy_import(model_and_record):
    """The check can fail: a record that is not plain numbers goes through pandas."""
    model, record = model_and_record
    text = record.read_text().splitlines()
    time, _, position = text[5].split(",")
    text[5] = f"{time},,{position}"  # a missing cell
    (record.parent / "gappy.csv").write_text("\n".join(text) + "\n")
    code = (
        "import contextlib, io\nfrom valvewatch.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    main(['-q', 'detect', {str(model)!r}, {str(record.parent / 'gappy.csv')!r}])"
    )
    assert "pandas" in _top_level_after(code)


#: What a detect with the routine-data section runs without, beside HEAVY: its physical model
#: is simulated in Python, its thresholds' gamma quantiles are numpy's; the DAMADICS model is
#: never loaded.
ROUTINE_FREE = {"llvmlite", "valvewatch.valve.damadics._model"}


@pytest.fixture(scope="module")
def routine_model_and_record(tmp_path_factory):
    from valvewatch.data import Dataset
    from valvewatch.pipeline import TrainingSettings, train_valve_model

    d = tmp_path_factory.mktemp("routine")
    g = np.random.default_rng(1)
    u, ur = band_limited_uniform(3000, rng=g), band_limited_uniform(2000, rng=g)
    y, yr = simulate(u, noise_std=0.002, rng=g), simulate(ur, noise_std=0.002, rng=g)
    fast = TrainingSettings(na=1, nb=2, nk=0, n_du=0, sigmoids=2, starts=1, average=1,
                            references=2, seed=0)  # fmt: skip
    train, val = Dataset(u=u, y=y, dt=0.1).hold_out(0.25, fast.min_piece)
    model = train_valve_model(train, val, fast).model
    assert model.routine is not None  # the physical fit holds: the section is stored
    model.save(d / "model.json")
    rows = "".join(
        f"{0.1 * k:.10g},{20 + 80 * a:.10g},{b:.10g}\n"
        for k, (a, b) in enumerate(zip(ur, yr, strict=True))
    )
    (d / "record.csv").write_text("time_s,pressure_kpa,position\n" + rows)
    return d / "model.json", d / "record.csv"


@pytest.mark.parametrize("extra", [[], ["--json"]])
@pytest.mark.slow
def test_detect_with_the_routine_section_loads_no_numba_nor_damadics(
    routine_model_and_record, extra
):
    model, record = routine_model_and_record
    code = (
        "import contextlib, io\nfrom valvewatch.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()) as f:\n"
        f"    code = main(['-q', 'detect', {str(model)!r}, {str(record)!r}, *{extra!r}])\n"
        "assert code in (0, 1), code\nout = f.getvalue()\n"
        "assert 'windows' in out and 'routine' in out, out[:500]"
    )
    modules = modules_after(code)
    assert "valvewatch.pipeline._routine" in modules  # the routine judgement ran
    assert {m.split(".")[0] for m in modules} & HEAVY == set()
    assert modules & ROUTINE_FREE == set()
