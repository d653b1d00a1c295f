"""``fleet train`` and ``fleet detect``: the per-valve jobs, their receipts, the summary.

Resuming
--------
Each valve's job writes its outputs atomically and then, last, a small JSON
*receipt* (``OUT/receipts/VALVE.json``, atomically too) that records the size and
modification time of every input file (the data files; for ``detect`` also the
model), a hash of the valve's manifest cells, and the size of every output. A re-run
skips a valve whose receipt matches its inputs, options and outputs as they are now;
any difference (a new data file, a changed cell, a retrained model, a missing or
truncated output) runs it again. A receipt is removed before its valve runs, so a
run that stops half-way never leaves a receipt for outputs it did not finish.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from .._atomic import atomic_path
from .._errors import DataError
from .._validation import require
from ..pipeline import WINDOW_COLUMNS, window_schema
from ._executor import FleetProgress, JobOutcome, run_pending
from ._layout import (
    RECEIPTS_DIR,
    WINDOWS_DIR,
    model_path,
    receipt_path,
    summary_path,
    windows_path,
    written_path,
)
from ._manifest import Manifest, ValveRow
from ._receipts import file_stat, kept_result, write_receipt

__all__ = [
    "SUMMARY_COLUMNS",
    "FleetRun",
    "fleet_detect",
    "fleet_train",
]

logger = logging.getLogger(__name__)


#: Columns of ``summary.parquet``, in order.
SUMMARY_COLUMNS = (
    "valve",
    "state",
    "reason",
    "samples",
    "windows",
    "faulty",
    "faulty_fraction",
    "not_judged",
    "judged_fraction",
    "first_fault_time_s",
    "first_fault_time",
    "alarm_time_s",
    "alarm_time",
    "score_trend_per_day",
    "ratio_trend_per_day",
    "max_ratio",
    "threshold",
    "false_alarm_rate",
    "alarm_count",
    "block",
    "status",
    "status_code",
    "diagnosis_fault",
    "diagnosis_size",
    "diagnosis_unit",
    "diagnosis_onset_time_s",
    "diagnosis_onset_time",
    "diagnosis_note",
)


@dataclass(frozen=True)
class _Job:
    kind: str
    row: ValveRow
    out: str
    models: str | None
    options: str
    manifest: str


def _inputs(job: _Job) -> list[dict[str, Any]]:
    base = os.path.dirname(job.manifest)
    out = [file_stat(f, base) for f in job.row.files]
    if job.kind == "detect":
        assert job.models is not None
        out.append(file_stat(model_path(job.models, job.row.valve), job.models))
        out[-1]["path"] = "model:" + out[-1]["path"]
    return out


def _outputs(job: _Job) -> list[Path]:
    if job.kind == "train":
        return [model_path(job.out, job.row.valve)]
    return [windows_path(job.out, job.row.valve)]


def current_result(job: _Job) -> dict[str, Any] | None:
    """The result kept by the valve's receipt when its outputs are complete and current."""
    try:
        inputs = _inputs(job)
    except OSError:  # an input gone (a valve's model never trained): not current
        return None
    path = receipt_path(job.out, job.row.valve)
    return kept_result(path, kind=job.kind, options=job.options, inputs=inputs, out=job.out)


def _write_receipt(job: _Job, inputs: list[dict[str, Any]], result: dict[str, Any]) -> None:
    write_receipt(
        receipt_path(job.out, job.row.valve),
        kind=job.kind,
        name=("valve", job.row.valve),
        options=job.options,
        inputs=inputs,
        outputs=_outputs(job),
        out=job.out,
        result=result,
    )


def _clean(value: Any) -> Any:
    if isinstance(value, float) and value != value:  # NaN is not JSON
        return None
    return value


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _in_receipt(target: Path, job: _Job) -> bool:
    """Whether the valve's receipt names ``target`` with its size (a receipt of a release
    that wrote no ``.written`` record)."""
    try:
        doc = json.loads(receipt_path(job.out, job.row.valve).read_text(encoding="utf-8"))
        rel = str(target.relative_to(job.out))
        return any(
            o.get("path") == rel and o.get("size") == target.stat().st_size
            for o in doc.get("outputs", [])
        )
    except (OSError, ValueError, AttributeError):
        return False


def _check_ours(target: Path, job: _Job) -> None:
    """A :class:`DataError` when ``target`` exists and is not the model file that
    ``fleet train`` wrote there (no record of it, or the file changed since)."""
    if not target.exists():
        return
    mark = written_path(job.out, job.row.valve)
    try:
        ours = target.is_file() and mark.read_text(encoding="ascii").strip() == _digest(target)
    except (OSError, UnicodeDecodeError):
        ours = target.is_file() and not mark.exists() and _in_receipt(target, job)
    if not ours:
        raise DataError(
            f"{target}: exists and was not written by fleet train (or was changed since); "
            "it is left as it is: move it away or give another --out"
        )


def _clear_windows(target: Path) -> None:
    """Remove the window table ``fleet detect`` writes at ``target`` and the temporary
    files an interrupted write of it left; anything else in its folder stays."""
    target.unlink(missing_ok=True)
    if target.parent.is_dir():
        for leftover in target.parent.glob(f".{target.name}.*.tmp"):
            leftover.unlink(missing_ok=True)


def check_results_folder(out: str | os.PathLike[str]) -> None:
    """A :class:`DataError` when ``out`` holds a summary or window tables that ``fleet
    detect`` did not write (no ``receipts`` folder beside them): they are never replaced."""
    p = Path(out)
    if not p.exists():
        return
    if not p.is_dir():
        raise DataError(f"{p}: exists and is not a folder; give another --out")
    if (p / RECEIPTS_DIR).is_dir():
        return  # a results folder of an earlier fleet detect
    for q in (summary_path(p), p / WINDOWS_DIR):
        if q.exists():
            raise DataError(
                f"{q}: exists and was not written by fleet detect; it is left as it is: "
                "move it away or give another --out"
            )


def run_job(job: _Job) -> dict[str, Any]:
    """One valve's job in a worker: outputs, then the receipt; returns the result."""
    from ._work import detect_valve, train_valve

    target = _outputs(job)[0]
    if job.kind == "train":
        _check_ours(target, job)  # never replace a model file another hand put there
    receipt_path(job.out, job.row.valve).unlink(missing_ok=True)
    if job.kind == "detect":
        assert job.models is not None
        _clear_windows(target)  # no stale windows if it fails
        mp = model_path(job.models, job.row.valve)
        if not mp.is_file():
            raise DataError(f"{mp}: no model file for valve {job.row.valve} (train it first)")
    inputs = _inputs(job)  # before reading: a file changed meanwhile runs again next time
    if job.kind == "train":
        try:
            t = train_valve(job.row)
        except Exception:
            target.unlink(missing_ok=True)  # a model of older data or options is not current
            raise
        target.parent.mkdir(parents=True, exist_ok=True)
        mark = written_path(job.out, job.row.valve)
        mark.parent.mkdir(parents=True, exist_ok=True)
        t.model.save(target)
        with atomic_path(mark) as tmp:
            Path(tmp).write_text(_digest(target) + "\n", encoding="ascii")
        result = t.summary()
    else:
        from ..model import ValveModel

        model = ValveModel.load(model_path(job.models or "", job.row.valve))
        d = detect_valve(job.row, model)
        target.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(target) as tmp:
            d.windows.to_parquet(tmp, index=False, schema=window_schema(WINDOW_COLUMNS))
        result = d.summary
    result = {k: _clean(v) for k, v in result.items()}
    _write_receipt(job, inputs, result)
    return result


@dataclass(frozen=True)
class FleetRun:
    """The outcome of a fleet run: one :class:`JobOutcome` per valve, in manifest order."""

    kind: str
    outcomes: list[JobOutcome]
    seconds: float

    @property
    def failed(self) -> list[JobOutcome]:
        return [o for o in self.outcomes if o.state == "failed"]

    @property
    def samples(self) -> int:
        return sum(int(o.result.get("samples") or 0) for o in self.outcomes if o.state == "done")


def _run(
    kind: str,
    manifest: Manifest,
    out: str | os.PathLike[str],
    models: str | os.PathLike[str] | None,
    *,
    workers: int | None,
    scheduler: str | None,
    progress: Callable[[FleetProgress], None] | None,
    force: bool,
) -> FleetRun:
    import time

    t0 = time.perf_counter()
    out_s = os.path.abspath(out)
    Path(out_s).mkdir(parents=True, exist_ok=True)
    jobs = [
        _Job(
            kind,
            row,
            out_s,
            None if models is None else os.path.abspath(models),
            row.options_hash(kind),
            os.path.abspath(manifest.path),
        )
        for row in manifest.valves
    ]
    outcomes = run_pending(
        run_job,
        jobs,
        [job.row.valve for job in jobs],
        (lambda job: None) if force else current_result,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        noun="valves",
    )
    return FleetRun(kind, outcomes, time.perf_counter() - t0)


def fleet_train(
    manifest: Manifest,
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[FleetProgress], None] | None = None,
    force: bool = False,
) -> FleetRun:
    """Train one model per valve of ``manifest`` into ``out/VALVE.json``.

    Parameters
    ----------
    manifest : Manifest
        From :func:`read_manifest`.
    out : path-like
        Models folder (made if missing); receipts go to ``out/receipts``.
    workers : int, optional
        Local worker processes (default: the cores).
    scheduler : str, optional
        Dask scheduler address; the valves then run on its cluster.
    progress : callable, optional
        Called with a :class:`FleetProgress` after each valve.
    force : bool
        Run every valve even when its outputs are current.
    """
    return _run(
        "train",
        manifest,
        out,
        None,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        force=force,
    )


def fleet_detect(
    manifest: Manifest,
    models: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[FleetProgress], None] | None = None,
    force: bool = False,
) -> FleetRun:
    """Score every valve of ``manifest`` with its model; write windows and the summary.

    Writes ``out/windows/valve=VALVE/part-0.parquet`` per valve (columns
    :data:`~valvewatch.fleet.WINDOW_COLUMNS`) and ``out/summary.parquet`` (one row per
    valve of the manifest, :data:`SUMMARY_COLUMNS`), both atomically. Arguments as
    :func:`fleet_train`; ``models`` is the folder ``fleet train`` wrote.

    Raises
    ------
    ParameterError
        ``out`` is the models folder (its window tables would be written among the model
        files).
    DataError
        ``out`` holds a ``summary.parquet`` or a ``windows`` folder that no fleet detect
        wrote (no ``receipts`` folder): nothing of it is replaced.
    """
    same = os.path.abspath(out) == os.path.abspath(models) or (
        os.path.exists(out) and os.path.exists(models) and os.path.samefile(out, models)
    )
    require(not same, "out", "a results folder other than the models folder", str(out),
            owner="fleet_detect")  # fmt: skip
    check_results_folder(out)
    run = _run(
        "detect",
        manifest,
        out,
        models,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        force=force,
    )
    frame = summary_frame(run)
    with atomic_path(summary_path(out)) as tmp:
        frame.to_parquet(tmp, index=False)
    return run


def _stamp(t: Any, dated: bool) -> Any:
    if t is None or not dated:
        return pd.NaT
    return pd.Timestamp(round(float(t) * 1e6), unit="us", tz="UTC")


def summary_frame(run: FleetRun) -> pd.DataFrame:
    """One row per valve (:data:`SUMMARY_COLUMNS`) from a detect run."""
    rows = []
    for o in run.outcomes:
        r = dict(o.result)
        dated = bool(r.get("dated"))
        row = {c: r.get(c) for c in SUMMARY_COLUMNS}
        row.update(
            valve=o.valve,
            state="done" if o.state == "skipped" else o.state,
            reason=o.reason,
            first_fault_time=_stamp(r.get("first_fault_time_s"), dated),
            alarm_time=_stamp(r.get("alarm_time_s"), dated),
            diagnosis_onset_time=_stamp(r.get("diagnosis_onset_time_s"), dated),
        )
        rows.append(row)
    frame = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    for c in ("first_fault_time", "alarm_time", "diagnosis_onset_time"):
        frame[c] = pd.to_datetime(frame[c], utc=True).astype("datetime64[us, UTC]")
    for c in ("samples", "windows", "faulty", "not_judged", "alarm_count", "block", "status_code"):
        frame[c] = frame[c].astype("Int64")
    for c in (
        "faulty_fraction",
        "judged_fraction",
        "first_fault_time_s",
        "alarm_time_s",
        "diagnosis_onset_time_s",
        "score_trend_per_day",
        "ratio_trend_per_day",
        "max_ratio",
        "threshold",
        "false_alarm_rate",
    ):
        frame[c] = frame[c].astype("float64")
    frame["diagnosis_size"] = frame["diagnosis_size"].astype("float64")
    for c in ("reason", "status", "diagnosis_fault", "diagnosis_unit", "diagnosis_note"):
        frame[c] = frame[c].astype("string")
    return frame
