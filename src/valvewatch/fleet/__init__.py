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

Loops without a valve position have their own manifest (:func:`read_loop_manifest`):
:func:`fleet_loop_check` checks every loop on the same executor and writes
``loops.parquet``; :func:`plot_loops` ranks them by stiction probability, and
:func:`write_report` writes the plant report of whatever a results folder holds.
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
        LOOP_TRACES_DIR,
        LOOPS_FILE,
        RECEIPTS_DIR,
        SUMMARY_FILE,
        WINDOWS_DIR,
        is_fleet_results,
        is_loop_results,
        loop_trace_path,
        loops_path,
        model_path,
        receipt_path,
        summary_path,
        windows_path,
    )
    from ._loop_manifest import (
        LOOP_MANIFEST_COLUMNS,
        LoopManifest,
        LoopRow,
        read_loop_manifest,
    )
    from ._loop_report import (
        loop_order,
        loop_png,
        loop_section,
        plot_loops,
        read_loops,
        write_report,
    )
    from ._loop_trace import (
        MAX_TRACE_SAMPLES,
        TRACE_COLUMNS,
        LoopTrace,
        read_loop_trace,
        write_loop_trace,
    )
    from ._loops import LOOP_RESULT_COLUMNS, fleet_loop_check, loop_frame, loop_result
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
    "LOOPS_FILE": "._layout",
    "LOOP_TRACES_DIR": "._layout",
    "MAX_TRACE_SAMPLES": "._loop_trace",
    "TRACE_COLUMNS": "._loop_trace",
    "LoopTrace": "._loop_trace",
    "loop_trace_path": "._layout",
    "read_loop_trace": "._loop_trace",
    "write_loop_trace": "._loop_trace",
    "LOOP_MANIFEST_COLUMNS": "._loop_manifest",
    "LOOP_RESULT_COLUMNS": "._loops",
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
    "LoopManifest": "._loop_manifest",
    "LoopRow": "._loop_manifest",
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
    "fleet_loop_check": "._loops",
    "fleet_train": "._jobs",
    "is_fleet_results": "._layout",
    "is_loop_results": "._layout",
    "loop_frame": "._loops",
    "loop_order": "._loop_report",
    "loop_png": "._loop_report",
    "loop_result": "._loops",
    "loop_section": "._loop_report",
    "loops_path": "._layout",
    "model_path": "._layout",
    "plant_html": "._html",
    "plant_order": "._report",
    "plant_png": "._report",
    "plot_loops": "._loop_report",
    "plot_plant": "._report",
    "read_loop_manifest": "._loop_manifest",
    "read_loops": "._loop_report",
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
    "write_report": "._loop_report",
}


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE)


__all__ = [
    "FAULT_RANGES",
    "INSTALL_HINT",
    "LOOPS_FILE",
    "LOOP_MANIFEST_COLUMNS",
    "LOOP_RESULT_COLUMNS",
    "LOOP_TRACES_DIR",
    "MANIFEST_COLUMNS",
    "MAX_TRACE_SAMPLES",
    "NE107",
    "PARAMETER_RANGES",
    "RECEIPTS_DIR",
    "SUMMARY_COLUMNS",
    "SUMMARY_FILE",
    "TRACE_COLUMNS",
    "WINDOWS_DIR",
    "WINDOW_COLUMNS",
    "FleetProgress",
    "FleetRun",
    "JobOutcome",
    "LoopManifest",
    "LoopRow",
    "LoopTrace",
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
    "fleet_loop_check",
    "fleet_train",
    "is_fleet_results",
    "is_loop_results",
    "loop_frame",
    "loop_order",
    "loop_png",
    "loop_result",
    "loop_section",
    "loop_trace_path",
    "loops_path",
    "model_path",
    "plant_html",
    "plant_order",
    "plant_png",
    "plot_loops",
    "plot_plant",
    "read_loop_manifest",
    "read_loop_trace",
    "read_loops",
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
    "write_loop_trace",
    "write_plant_html",
    "write_report",
]
