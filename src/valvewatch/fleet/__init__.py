"""Fleets of valves: a manifest, parallel training and detection, plant-wide results.

>>> from valvewatch.fleet import read_manifest, fleet_train, fleet_detect

A manifest (:func:`read_manifest`) names every valve's data files and options;
:func:`fleet_train` trains one model per valve and :func:`fleet_detect` scores every
valve's record, in local worker processes or on a Dask cluster
(:func:`run_jobs`), resumably. :func:`train_valve` and :func:`detect_valve` are the
work on one valve; :func:`simulate_fleet` makes a test plant with known faults;
:func:`plot_plant` draws the plant's heat map from the results, and
:func:`write_plant_html` writes it with a table of the valves as one HTML file.

A name's module is imported when the name is first used, so ``from valvewatch.fleet
import windows_path`` (the dashboard reading a results directory) imports neither
the training nor the detection path.
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_attributes

if TYPE_CHECKING:
    from ..ne107 import NE107
    from ._executor import (
        INSTALL_HINT,
        FleetProgress,
        JobOutcome,
        default_workers,
        resolve_scheduler,
        run_jobs,
    )
    from ._html import plant_html, write_plant_html
    from ._jobs import SUMMARY_COLUMNS, FleetRun, fleet_detect, fleet_train, summary_frame
    from ._layout import (
        RECEIPTS_DIR,
        SUMMARY_FILE,
        WINDOWS_DIR,
        is_fleet_results,
        model_path,
        receipt_path,
        summary_path,
        windows_path,
    )
    from ._manifest import (
        MANIFEST_COLUMNS,
        Manifest,
        ManifestError,
        ManifestProblem,
        TrainOptions,
        ValveRow,
        read_manifest,
    )
    from ._report import plant_order, plant_png, plot_plant, read_plant
    from ._simulate import FAULT_RANGES, PARAMETER_RANGES, PlantValve, simulate_fleet
    from ._status import alarm_count, valve_summary
    from ._work import WINDOW_COLUMNS, ValveDetection, ValveTraining, detect_valve, train_valve

#: Where each public name lives (imported on first use).
_WHERE = {
    "FAULT_RANGES": "._simulate",
    "INSTALL_HINT": "._executor",
    "MANIFEST_COLUMNS": "._manifest",
    "NE107": "..ne107",
    "PARAMETER_RANGES": "._simulate",
    "RECEIPTS_DIR": "._layout",
    "SUMMARY_COLUMNS": "._jobs",
    "SUMMARY_FILE": "._layout",
    "WINDOWS_DIR": "._layout",
    "WINDOW_COLUMNS": "._work",
    "FleetProgress": "._executor",
    "FleetRun": "._jobs",
    "JobOutcome": "._executor",
    "Manifest": "._manifest",
    "ManifestError": "._manifest",
    "ManifestProblem": "._manifest",
    "PlantValve": "._simulate",
    "TrainOptions": "._manifest",
    "ValveDetection": "._work",
    "ValveRow": "._manifest",
    "ValveTraining": "._work",
    "alarm_count": "._status",
    "default_workers": "._executor",
    "detect_valve": "._work",
    "fleet_detect": "._jobs",
    "fleet_train": "._jobs",
    "is_fleet_results": "._layout",
    "model_path": "._layout",
    "plant_html": "._html",
    "plant_order": "._report",
    "plant_png": "._report",
    "plot_plant": "._report",
    "read_manifest": "._manifest",
    "read_plant": "._report",
    "receipt_path": "._layout",
    "resolve_scheduler": "._executor",
    "run_jobs": "._executor",
    "simulate_fleet": "._simulate",
    "summary_frame": "._jobs",
    "summary_path": "._layout",
    "train_valve": "._work",
    "valve_summary": "._status",
    "windows_path": "._layout",
    "write_plant_html": "._html",
}


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE)


__all__ = [
    "FAULT_RANGES",
    "INSTALL_HINT",
    "MANIFEST_COLUMNS",
    "NE107",
    "PARAMETER_RANGES",
    "RECEIPTS_DIR",
    "SUMMARY_COLUMNS",
    "SUMMARY_FILE",
    "WINDOWS_DIR",
    "WINDOW_COLUMNS",
    "FleetProgress",
    "FleetRun",
    "JobOutcome",
    "Manifest",
    "ManifestError",
    "ManifestProblem",
    "PlantValve",
    "TrainOptions",
    "ValveDetection",
    "ValveRow",
    "ValveTraining",
    "alarm_count",
    "default_workers",
    "detect_valve",
    "fleet_detect",
    "fleet_train",
    "is_fleet_results",
    "model_path",
    "plant_html",
    "plant_order",
    "plant_png",
    "plot_plant",
    "read_manifest",
    "read_plant",
    "receipt_path",
    "resolve_scheduler",
    "run_jobs",
    "simulate_fleet",
    "summary_frame",
    "summary_path",
    "train_valve",
    "valve_summary",
    "windows_path",
    "write_plant_html",
]
