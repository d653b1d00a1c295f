"""A record's summary: its read report and the statistics of its signals."""

from __future__ import annotations

from typing import Any

import numpy as np

from ._dataset import Dataset

__all__ = ["record_summary"]


def _stats(x: np.ndarray) -> dict[str, float]:
    return {
        "min": float(np.min(x)),
        "max": float(np.max(x)),
        "mean": float(np.mean(x)),
        "std": float(np.std(x)),
    }


def record_summary(ds: Dataset) -> dict[str, Any]:
    """What ``valvewatch inspect --json`` prints: the read report plus signal statistics.

    The :class:`ReadReport`'s fields (``samples`` and ``segments`` describe the file),
    and what a command uses of it after ``start`` / ``end``: ``duration_s``,
    ``selected_samples``, ``selected_segments``, ``segment_lengths`` (count, min,
    max) and per signal (``input``, and ``output`` when read) its column, range, unit
    and the min, max, mean and std of its engineering and normalised values.

    Parameters
    ----------
    ds : Dataset
        A record read from a file (:func:`read_dataset`: it has a report and times).
    """
    assert ds.report is not None and ds.time_s is not None
    out = ds.report.to_dict()
    lengths = [b - a for a, b in ds.segments]
    out["duration_s"] = float(ds.time_s[-1] - ds.time_s[0]) if ds.n_samples > 1 else 0.0
    # what the command uses (after --start/--end); "samples"/"segments" describe the file
    out["selected_samples"] = ds.n_samples
    out["selected_segments"] = [list(seg) for seg in ds.segments]
    out["segment_lengths"] = {"count": len(lengths), "min": min(lengths), "max": max(lengths)}
    out["input"] = {
        "column": ds.input_name,
        "range": [ds.input_map.low, ds.input_map.high],
        "unit": ds.input_map.unit,
        "engineering": _stats(ds.input_eng),
        "normalised": _stats(ds.u),
    }
    if ds.y is not None:
        out["output"] = {
            "column": ds.output_name,
            "range": [ds.output_map.low, ds.output_map.high],
            "unit": ds.output_map.unit,
            "engineering": _stats(ds.output_eng),
            "normalised": _stats(ds.y),
        }
    return out
