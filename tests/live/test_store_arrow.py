"""The store's Arrow columns, built from buffers: the same arrays as ``pa.array``, and a
monitor that writes windows and traces without loading pandas (nor scipy.stats)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch.live.store._arrow import column, list_column

SRC = Path(__file__).resolve().parents[2] / "src"

_TEXT = st.one_of(st.none(), st.text(max_size=12))
_FLOAT = st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True))


@settings(deadline=None)  # the first pa.array call imports pandas
@given(st.lists(_TEXT, max_size=40))
def test_strings_with_nulls_are_those_of_pa_array(values):
    got = column(values, pa.string())
    got.validate(full=True)
    assert got.equals(pa.array(values, pa.string()))


@settings(deadline=None)  # the first pa.array call imports pandas
@given(st.lists(_FLOAT, max_size=40))
def test_floats_with_nulls_and_nan_are_those_of_pa_array(values):
    got = column(values, pa.float64())
    want = pa.array(values, pa.float64())
    got.validate(full=True)
    assert got.null_count == want.null_count
    assert [None if v is None else (math.isnan(v) or v) for v in got.to_pylist()] == [
        None if v is None else (math.isnan(v) or v) for v in want.to_pylist()
    ]


@settings(deadline=None)  # the first pa.array call imports pandas
@given(st.lists(st.booleans(), max_size=70), st.lists(st.integers(-128, 127), max_size=30))
def test_booleans_and_integers_are_those_of_pa_array(flags, small):
    assert column(flags, pa.bool_()).equals(pa.array(flags, pa.bool_()))
    assert column(small, pa.int8()).equals(pa.array(small, pa.int8()))
    assert column(small, pa.int64()).equals(pa.array(small, pa.int64()))


def test_timestamps_and_list_columns():
    ts = pa.timestamp("us", tz="UTC")
    ticks = np.array([0, 1_797_292_800_000_000, -5], dtype=np.int64)
    assert column(ticks, ts).equals(pa.array(ticks, ts))
    rows = [np.arange(3, dtype=np.float32), np.zeros(0, np.float32), np.array([np.nan], np.float32)]
    got = list_column(rows, pa.float32())
    got.validate(full=True)
    assert got.to_pylist()[:2] == [[0.0, 1.0, 2.0], []] and math.isnan(got.to_pylist()[2][0])


@pytest.mark.slow
def test_the_monitor_writes_its_store_without_pandas(tmp_path):
    """What the monitor command loads without a [web] table, a diagnosis module and a
    store transaction with windows and traces: no pandas, no scipy.stats."""
    code = f"""
import sys
import numpy as np
import valvewatch.cli._monitor, valvewatch.live.opcua._service, valvewatch.diagnosis._ranking
from valvewatch.live import NE107
from valvewatch.live.store._store import Store, WindowRecord
from valvewatch.live.store._traces import TraceRecord
T0 = 1_797_292_800.0
w = [WindowRecord(seq=k, start_time=T0 + 16 * (k - 1), end_time=T0 + 16 * k, energy_input=1.0,
                  energy_output=2.0, energy_residual=0.5, score=0.1, threshold=0.3,
                  residual_rms_pct=0.2, faulty=k == 2, status=NE107.NORMAL,
                  diagnosis_fault="friction" if k == 2 else None,
                  diagnosis_size=4.5 if k == 2 else None) for k in (1, 2)]
x = np.arange(160, dtype=np.float32)
tr = [TraceRecord(k, T0 + 16 * (k - 1), T0 + 16 * k, 0.1, x, x, x) for k in (1, 2)]
with Store({str(tmp_path / "s")!r}, create=True, monitor=True) as s:
    with s.transaction("V001") as tx:
        tx.add_windows(w)
        tx.add_traces(tr)
bad = [m for m in ("pandas", "scipy.stats", "matplotlib", "starlette") if m in sys.modules]
print(bad)
"""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
        env={**os.environ, "PYTHONPATH": str(SRC)},
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
    from valvewatch.live.store._store import Store

    with Store(tmp_path / "s") as s:  # and it reads back as pyarrow's own arrays would
        h = s.history("V001")
        assert h["seq"].tolist() == [1, 2] and h["faulty"].tolist() == [False, True]
        assert h["diagnosis_fault"].isna().tolist() == [True, False]
        assert h["diagnosis_fault"].iloc[1] == "friction"
        assert h["diagnosis_size"].iloc[1] == 4.5 and math.isnan(h["diagnosis_size"].iloc[0])
