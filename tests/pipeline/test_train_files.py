"""Training from files in the Python API: ``train_valve_files`` is ``valvewatch train``,
``train_residual_bank`` is ``train --residual``, with the same names and the same files
written; the records' checks and a bank's residuals are refused with the parameter named."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from valvewatch import DataError, ParameterError
from valvewatch.cli import main
from valvewatch.data import ReadOptions
from valvewatch.evaluation.damadics._record import dgen_record
from valvewatch.pipeline import (
    MIN_TRAIN_SAMPLES,
    Residual,
    TrainingSettings,
    train_residual_bank,
    train_valve_files,
    training_records,
)

QUICK = dict(na=2, nb=2, nk=1, n_du=0, sigmoids=2, starts=1, average=1, references=0)
FLAGS = ["--na", "2", "--nb", "2", "--nk", "1", "--n-du", "0", "--sigmoids", "2",
         "--starts", "1", "--average", "1", "--references", "0", "-q"]  # fmt: skip
TIMES = {"seconds", "train_time_s"}


def _damadics(path: Path, n: int, seed: int) -> Path:
    r = dgen_record(n, rng=seed)
    cols = np.column_stack([r.time_s, r.cv, r.x, r.flow, r.p1, r.p2])
    np.savetxt(path, cols, delimiter=",", header="t_s,CV,X,F,P1,P2", comments="", fmt="%.7g")
    return path


def _timeless(doc: object) -> object:
    """The document without its wall-clock entries (they differ between two runs)."""
    if isinstance(doc, dict):
        return {k: _timeless(v) for k, v in doc.items() if k not in TIMES}
    if isinstance(doc, list):
        return [_timeless(v) for v in doc]
    return doc


@pytest.fixture(scope="module")
def record(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _damadics(tmp_path_factory.mktemp("files") / "healthy.csv", 2400, 3)


READ = ReadOptions(time_col="t_s", input_col="CV", output_col="X",
                   input_range=(0.0, 1.0), output_range=(0.0, 1.0))  # fmt: skip
CLI_READ = ["--time-col", "t_s", "--input-col", "CV", "--output-col", "X",
            "--input-range", "0,1", "--output-range", "0,1"]  # fmt: skip


def test_the_library_writes_the_model_file_that_train_writes(record, tmp_path) -> None:
    lines: list[str] = []
    done = train_valve_files([str(record)], READ, TrainingSettings(**QUICK), progress=lines.append)
    ours = tmp_path / "lib.json"
    done.trained.model.save(ours)
    cli = tmp_path / "cli.json"
    assert main(["train", str(record), "--out", str(cli), *CLI_READ, *FLAGS]) == 0
    a, b = (json.loads(p.read_text()) for p in (ours, cli))
    assert _timeless(a) == _timeless(b)
    recs = done.records
    assert recs.train.n_samples + recs.validation.n_samples == recs.samples == 2400
    assert lines[0] == recs.describe()
    assert lines[0].startswith(f"training on {recs.train.n_samples} samples of {record}")
    assert "last 25 % of" in lines[0] and recs.validation_files is None
    mapping = done.trained.model.data_mapping
    assert mapping is not None and mapping.read_options["input_col"] == "CV"


def test_a_short_record_is_warned_of_through_progress(tmp_path) -> None:
    f = _damadics(tmp_path / "short.csv", 1300, 4)
    lines: list[str] = []
    done = train_valve_files([str(f)], READ, TrainingSettings(**QUICK), progress=lines.append)
    assert done.records.train.n_samples < MIN_TRAIN_SAMPLES
    assert any(x.startswith("warning: only 975 training samples") for x in lines)


def test_train_start_and_end_bound_the_span(record) -> None:
    s = TrainingSettings(**QUICK, train_start=400.0, train_end=2000.0)
    recs = training_records([str(record)], READ, s)
    assert recs.samples == 1600
    assert recs.train.n_samples == 1200 and recs.validation.n_samples == 400


def test_a_constant_record_is_refused_before_any_fit(tmp_path) -> None:
    f = tmp_path / "flat.csv"
    t = np.arange(2400.0)
    np.savetxt(f, np.column_stack([t, np.full_like(t, 0.4), np.sin(t / 50)]), delimiter=",",
               header="t_s,CV,X", comments="")  # fmt: skip
    with pytest.raises(DataError, match=r"flat\.csv"):
        training_records([str(f)], READ, TrainingSettings(**QUICK))


def test_the_bank_is_the_bank_that_train_residual_writes(record, tmp_path) -> None:
    s = TrainingSettings(**QUICK)
    res = [Residual("X", ("CV",)), Residual("F", ("X", "P1", "P2"))]
    read = ReadOptions(time_col="t_s")
    done = train_residual_bank([str(record)], read, s, res, column_ranges={"F": (0.0, 1.0)})
    assert done.bank.names == ("X", "F") and done.rate_each == pytest.approx(0.005)
    ours = tmp_path / "lib.json"
    done.bank.save(ours)
    cli = tmp_path / "cli.json"
    argv = ["train", str(record), "--out", str(cli), "--time-col", "t_s", *FLAGS,
            "--residual", "X=CV", "--residual", "F=X,P1,P2", "--column-range", "F=0,1"]  # fmt: skip
    assert main(argv) == 0
    a, b = (json.loads(p.read_text()) for p in (ours, cli))
    assert _timeless(a) == _timeless(b)
    member = done.members[1].trained
    assert member.calibration.false_alarm_rate == pytest.approx(0.005)
    assert done.bank.members[1].inputs == ("X", "P1", "P2")


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: [Residual("X", ("X",))], "cannot drive itself"),
        (lambda: [Residual("X", ("CV", "CV"))], "named twice"),
        (lambda: [Residual("X", ())], "residual"),
        (lambda: [Residual("X", ("CV",)), Residual("X", ("P1",))], "'X' is predicted twice"),
        (lambda: [], "residuals"),
    ],
)
def test_a_bank_s_residuals_are_checked(record, make, match) -> None:
    with pytest.raises(ParameterError, match=match):
        train_residual_bank([str(record)], ReadOptions(time_col="t_s"),
                            TrainingSettings(**QUICK), make())  # fmt: skip


def test_a_range_for_a_column_of_no_residual_is_refused(record) -> None:
    with pytest.raises(ParameterError, match="'P9' is in no residual"):
        train_residual_bank(
            [str(record)], ReadOptions(time_col="t_s"), TrainingSettings(**QUICK),
            [Residual("X", ("CV",))], column_ranges={"P9": (0.0, 1.0)},
        )  # fmt: skip
