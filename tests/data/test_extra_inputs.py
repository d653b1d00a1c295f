"""Extra measured inputs of a record: found, checked and normalised (known answers)."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch._errors import DataError
from valvewatch.data import Dataset, extra_input_signals


def test_extra_input_signals_known_answers() -> None:
    n = 50
    ds = Dataset(
        u=np.linspace(0, 1, n),
        y=np.linspace(0, 1, n),
        dt=1.0,
        input_name="cv",
        output_name="x",
        source="f.csv",
        extra={
            "cv": np.zeros(n),
            "P [kPa]": np.linspace(100, 200, n),
            "gap": np.r_[1.0, np.nan, np.ones(n - 2)],
        },
    )
    s = extra_input_signals(ds, ["p"])  # base name, ignoring case and the unit
    assert s.names == ("P [kPa]",) and s.units == ("kPa",) and s.ranges == ((100.0, 200.0),)
    assert np.allclose(s.values[:, 0], np.linspace(0, 1, n)) and s.given == (False,)
    s2 = extra_input_signals(ds, ["P [kPa]"], [(0.0, 400.0)])
    assert np.allclose(s2.values[:, 0], np.linspace(0.25, 0.5, n)) and s2.given == (True,)
    loose = extra_input_signals(ds, ["P [kPa]"], [(100.0, 150.0)], given=[False])
    assert loose.outside == (24,)  # 100 + 100 k / 49 > 152.5 kPa (the 5 % tolerance): k >= 26
    with pytest.raises(DataError, match=r"f\.csv: column 'gap' .* 1 missing .* sample 1"):
        extra_input_signals(ds, ["gap"])
    with pytest.raises(DataError, match=r"f\.csv: .*'cv' is the record's input"):
        extra_input_signals(ds, ["cv"])
    with pytest.raises(DataError, match=r"outside 100\.\.150"):
        extra_input_signals(ds, ["P [kPa]"], [(100.0, 150.0)])
