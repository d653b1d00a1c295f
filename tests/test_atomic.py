"""Outputs are published whole, with the permissions a new file would get."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from valvewatch.cli import main


@pytest.mark.slow
def test_outputs_get_default_permissions_and_no_temporary_files(tmp_path) -> None:
    old = os.umask(0o022)
    try:
        sim = tmp_path / "sim.csv"
        model = tmp_path / "model.json"
        pred = tmp_path / "pred.parquet"
        fig = tmp_path / "fig5.png"
        assert main(["-q", "simulate", "--out", str(sim), "--samples", "1600", "--seed", "1"]) == 0
        argv = ["-q", "train", str(sim), "--out", str(model), "--sigmoids", "0", "--starts", "1"]
        assert main(argv) == 0
        assert main(["-q", "predict", str(model), str(sim), "--out", str(pred)]) == 0
        assert main(["-q", "reproduce", "fig5", "--out", str(fig)]) == 0
    finally:
        os.umask(old)
    for f in (sim, model, pred, fig):
        assert stat.S_IMODE(f.stat().st_mode) == 0o644, f.name
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        p.name for p in (sim, model, pred, fig)
    )
    assert np.isfinite(np.loadtxt(sim, delimiter=",", skiprows=1)).all()


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path) -> None:
    import pytest

    from valvewatch._atomic import atomic_path

    f = tmp_path / "out.csv"
    f.write_text("old\n")
    with pytest.raises(RuntimeError), atomic_path(f) as tmp:
        with open(tmp, "w") as fh:
            fh.write("half")
        raise RuntimeError("disk full")
    assert f.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]
