"""Detection on one record for ``detect``: the time axis, and verdicts that are all finite."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from .._errors import ModelFileError
from ..data import Dataset
from ..detection import DetectionResult, NonFiniteEnergyError, TimeAxis, detect

__all__ = ["check_finite", "detect_record", "non_finite_error", "time_axis"]


def time_axis(rec: Dataset) -> TimeAxis:
    """The record's time axis: date-times when the file had them, the whole record's start."""
    assert rec.time_s is not None
    r = rec.report
    origin = r.time_start if r is not None and r.time_kind.startswith("datetime") else None
    first = r.time_first_s if r is not None else None
    return TimeAxis(rec.time_s, rec.dt, origin=origin, first_s=first)


def non_finite_error(args: argparse.Namespace, count: int, start: int, end: int) -> ModelFileError:
    return ModelFileError(
        f"{args.model}: gives non-finite residual energies or scores on {args.data} "
        f"({count} windows, the first at samples {start}..{end}); the model file is damaged "
        "(its scaling or weights) or unfit for this record, and no verdict is given"
    )


def check_finite(args: argparse.Namespace, res: DetectionResult) -> None:
    """A :class:`ModelFileError` naming the model when any window's score is not finite:
    such a window would otherwise be judged by comparisons that NaN always fails."""
    ok = np.isfinite(res.score)
    if ok.all():
        return
    w = res.windows()[int(np.flatnonzero(~ok)[0])]
    raise non_finite_error(args, int((~ok).sum()), w["start"], w["end"])


def detect_record(
    args: argparse.Namespace,
    model: Any,
    rec: Dataset,
    y: np.ndarray,
    rule: Any,
    window: int,
    restart: str,
    extra: np.ndarray | None,
) -> DetectionResult:
    """``detect`` of ``model`` on ``rec`` with ``args.step``, on the record's time axis; a
    :class:`ModelFileError` naming the model when any window's energy or score is not finite."""
    axis = time_axis(rec)
    try:
        res = detect(
            model,
            rec.u,
            y,
            rule,
            window=window,
            step=args.step,
            segments=rec.segments,
            restart=restart,
            time=axis,
            extra=extra,
        )
    except NonFiniteEnergyError as exc:
        a, b = (int(axis.index(k)) for k in (exc.window[0], exc.window[1] - 1))
        raise non_finite_error(args, exc.count, a, b + 1) from None
    check_finite(args, res)
    return res
