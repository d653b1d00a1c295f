"""Where ``fleet train`` and ``fleet detect`` put their files: the one definition of a
models folder and a results directory, read by the fleet's report and the dashboard.

::

    MODELS/V.json                                the model of valve V (fleet train)
    RESULTS/summary.parquet                      one row per valve of the manifest
    RESULTS/windows/valve=V/part-0.parquet       one row per window of valve V
    RESULTS/receipts/V.json                      the receipt of V's job (see _jobs)
    MODELS/receipts/V.written                    the SHA-256 of the MODELS/V.json that
                                                 fleet train wrote (never removed by a run)

(``fleet train`` writes its receipts in ``MODELS/receipts/`` the same way.)
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "RECEIPTS_DIR",
    "SUMMARY_FILE",
    "WINDOWS_DIR",
    "is_fleet_results",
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
