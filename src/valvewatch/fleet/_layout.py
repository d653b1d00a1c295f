"""Where ``fleet train`` and ``fleet detect`` put their files: the one definition of a
models folder and a results directory, read by the fleet's report and the dashboard.

::

    MODELS/V.json                                the model of valve V (fleet train)
    RESULTS/summary.parquet                      one row per valve of the manifest
    RESULTS/windows/valve=V/part-0.parquet       one row per window of valve V
    RESULTS/receipts/V.json                      the receipt of V's job (see _jobs)
    MODELS/receipts/V.written                    the SHA-256 of the MODELS/V.json that
                                                 fleet train wrote (never removed by a run)
    RESULTS/loops.parquet                        one row per loop (fleet loop-check)
    RESULTS/loop-signals/L.npy                   the signal loop L's oscillation was judged
                                                 on (for the oscillations loops share)
    RESULTS/loop-traces/L.parquet                loop L's OP, PV and SP over time (at most
                                                 a bounded number of samples; see _loop_trace)
    RESULTS/receipts/loops/L.json                the receipt of loop L's job

(``fleet train`` writes its receipts in ``MODELS/receipts/`` the same way.)
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "LOOPS_FILE",
    "LOOP_SIGNALS_DIR",
    "LOOP_TRACES_DIR",
    "RECEIPTS_DIR",
    "SUMMARY_FILE",
    "WINDOWS_DIR",
    "is_fleet_results",
    "is_loop_results",
    "loop_receipt_path",
    "loop_signal_path",
    "loop_trace_path",
    "loops_path",
    "model_path",
    "receipt_path",
    "summary_path",
    "windows_path",
    "written_path",
]

#: The summary table's file name in a results directory.
SUMMARY_FILE = "summary.parquet"
#: The folder of the per-valve window tables in a results directory.
WINDOWS_DIR = "windows"
#: The folder of the per-valve receipts in an output directory.
RECEIPTS_DIR = "receipts"
#: The loop table's file name in a results directory (fleet loop-check).
LOOPS_FILE = "loops.parquet"
#: The folder of the loops' judged signals in a results directory.
LOOP_SIGNALS_DIR = "loop-signals"
#: The folder of the loops' traces (OP, PV, SP over time) in a results directory.
LOOP_TRACES_DIR = "loop-traces"


def model_path(models: str | os.PathLike[str], valve: str) -> Path:
    """The model file of ``valve`` in a models folder: ``MODELS/VALVE.json``."""
    return Path(models) / f"{valve}.json"


def summary_path(results: str | os.PathLike[str]) -> Path:
    """The summary table of a results directory: ``RESULTS/summary.parquet``."""
    return Path(results) / SUMMARY_FILE


def windows_path(results: str | os.PathLike[str], valve: str) -> Path:
    """The window table of ``valve``: ``RESULTS/windows/valve=VALVE/part-0.parquet``."""
    return Path(results) / WINDOWS_DIR / f"valve={valve}" / "part-0.parquet"


def receipt_path(out: str | os.PathLike[str], valve: str) -> Path:
    """The receipt of ``valve``'s job in an output directory: ``OUT/receipts/VALVE.json``."""
    return Path(out) / RECEIPTS_DIR / f"{valve}.json"


def written_path(out: str | os.PathLike[str], valve: str) -> Path:
    """The record of the model file ``fleet train`` wrote for ``valve``:
    ``OUT/receipts/VALVE.written`` (its SHA-256)."""
    return Path(out) / RECEIPTS_DIR / f"{valve}.written"


def is_fleet_results(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a folder with a fleet ``summary.parquet``."""
    return summary_path(path).is_file()


def loops_path(results: str | os.PathLike[str]) -> Path:
    """The loop table of a results directory: ``RESULTS/loops.parquet``."""
    return Path(results) / LOOPS_FILE


def loop_signal_path(results: str | os.PathLike[str], loop: str) -> Path:
    """The judged signal of ``loop``: ``RESULTS/loop-signals/LOOP.npy``."""
    return Path(results) / LOOP_SIGNALS_DIR / f"{loop}.npy"


def loop_trace_path(results: str | os.PathLike[str], loop: str) -> Path:
    """The trace of ``loop``: ``RESULTS/loop-traces/LOOP.parquet``."""
    return Path(results) / LOOP_TRACES_DIR / f"{loop}.parquet"


def loop_receipt_path(results: str | os.PathLike[str], loop: str) -> Path:
    """The receipt of ``loop``'s job: ``RESULTS/receipts/loops/LOOP.json``."""
    return Path(results) / RECEIPTS_DIR / "loops" / f"{loop}.json"


def is_loop_results(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a folder with a ``loops.parquet`` of fleet loop-check."""
    return loops_path(path).is_file()
