"""Fleets of valves: a manifest, parallel training and detection, plant-wide results.

>>> from valvewatch.fleet import read_manifest, fleet_train, fleet_detect

A manifest (:func:`read_manifest`) names every valve's data files and options;
:func:`fleet_train` trains one model per valve and :func:`fleet_detect` scores every
valve's record, in local worker processes or on a Dask cluster
(:func:`run_jobs`), resumably. :func:`train_valve` and :func:`detect_valve` are the
work on one valve; :func:`simulate_fleet` makes a test plant with known faults;
:func:`plot_plant` draws the plant's heat map from the results, and
:func:`write_plant_html` writes it with a table of the valves as one HTML file.
"""

from ._executor import (
    INSTALL_HINT,
    FleetProgress,
    JobOutcome,
    default_workers,
    resolve_scheduler,
    run_jobs,
)
from ._html import plant_html, write_plant_html
from ._jobs import (
    SUMMARY_COLUMNS,
    FleetRun,
    fleet_detect,
    fleet_train,
    model_path,
    summary_frame,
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
from ._record import ValveRecord, read_valve_record
from ._report import plant_order, plant_png, plot_plant, read_plant
from ._simulate import FAULT_RANGES, PARAMETER_RANGES, PlantValve, simulate_fleet
from ._status import NE107, alarm_count, valve_summary
from ._work import WINDOW_COLUMNS, ValveDetection, ValveTraining, detect_valve, train_valve

__all__ = [
    "FAULT_RANGES",
    "INSTALL_HINT",
    "MANIFEST_COLUMNS",
    "NE107",
    "PARAMETER_RANGES",
    "SUMMARY_COLUMNS",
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
    "ValveRecord",
    "ValveRow",
    "ValveTraining",
    "alarm_count",
    "default_workers",
    "detect_valve",
    "fleet_detect",
    "fleet_train",
    "model_path",
    "plant_html",
    "plant_order",
    "plant_png",
    "plot_plant",
    "read_manifest",
    "read_plant",
    "read_valve_record",
    "resolve_scheduler",
    "run_jobs",
    "simulate_fleet",
    "summary_frame",
    "train_valve",
    "valve_summary",
    "windows_path",
    "write_plant_html",
]
