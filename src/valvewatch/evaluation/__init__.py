"""Evaluation: the paper's trial protocol, Table 1, small faults, rates with intervals.

The prediction metrics (NRMSE, fit %) are defined once, in :mod:`valvewatch.metrics`,
and re-exported here.
"""

from ..metrics import fit_percent, nrmse, predicted
from ._demo import DEMO_STEPS, DemoDetection, DemoResult, run_demo
from ._experiments import (
    PAPER_FAULTS,
    PAPER_SUCCESS,
    SMALL_FAULTS,
    TAG_DEMO,
    Fig3Data,
    Fig5Data,
    PaperSetup,
    calibrate_one_class,
    fault_label,
    fig3_data,
    fig5_data,
    streams,
    train_paper_predictor,
)
from ._metrics import Rate, RocCurve, rate, roc_curve, wilson_interval
from ._small_faults import SmallFaultRow, SmallFaultsResult, small_faults
from ._table1 import Table1Result, Table1Row, table1
from ._training_data import (
    CONSTANT_SPAN,
    MIN_FIT_PCT,
    SAMPLES_PER_PARAMETER,
    FitCheck,
    TrainingMinimum,
    check_fit,
    check_training_data,
    training_minimum,
)
from ._trials import (
    DEFAULT_NOISE_STD,
    PhysicalPredictor,
    TrialSet,
    random_inputs,
    simulate_trials,
    trial_energies,
)

__all__ = [
    "CONSTANT_SPAN",
    "DEFAULT_NOISE_STD",
    "DEMO_STEPS",
    "MIN_FIT_PCT",
    "PAPER_FAULTS",
    "PAPER_SUCCESS",
    "SAMPLES_PER_PARAMETER",
    "SMALL_FAULTS",
    "TAG_DEMO",
    "DemoDetection",
    "DemoResult",
    "Fig3Data",
    "Fig5Data",
    "FitCheck",
    "PaperSetup",
    "PhysicalPredictor",
    "Rate",
    "RocCurve",
    "SmallFaultRow",
    "SmallFaultsResult",
    "Table1Result",
    "Table1Row",
    "TrainingMinimum",
    "TrialSet",
    "calibrate_one_class",
    "check_fit",
    "check_training_data",
    "fault_label",
    "fig3_data",
    "fig5_data",
    "fit_percent",
    "nrmse",
    "predicted",
    "random_inputs",
    "rate",
    "roc_curve",
    "run_demo",
    "simulate_trials",
    "small_faults",
    "streams",
    "table1",
    "train_paper_predictor",
    "training_minimum",
    "trial_energies",
    "wilson_interval",
]
