"""The paper's neural predictor: basis families, analysis, synthesis, the estimator, model files.

>>> from valvewatch.model import NarxPredictor, load_model

The package owns the network: its regressor orders and scaling and the
compiled recurrence (``_network``), the records the recurrence runs over
(``_records``), the output-error residuals and Jacobian through time that
training minimises (``_output_error``), the basis families of the analysis
step (``families``), the fit's steps (``_fit``) and its typed result
(``_result``), the order search (``_orders``), the data mapping a model remembers
(``_mapping``), the model files (``_io``, ``_files``), and the deployed valve model
(``_valve_model``: :class:`ValveModel`, the predictor with its rule, data mapping and
physical fit, or a residual bank of such models).
"""

from ._analysis import AnalysisResult, FamilyShare, analyse
from ._estimator import NarxPredictor
from ._facts import model_facts
from ._files import load_model, model_from_dict, model_to_dict, save_model
from ._fit import SELECTIONS
from ._io import FORMAT, FORMAT_VERSION, MAX_MODEL_BYTES, read_file_text
from ._many import FreeRun, free_run_many
from ._mapping import MAPPED_OPTIONS, DataMapping, ExtraInput, TrainingRecord
from ._network import Orders, Scaling
from ._orders import ORDER_CANDIDATES, select_orders
from ._output_error import OutputError
from ._result import FitResult, FitTimes, OrderTrial
from ._valve_model import (
    BANK_FORMAT,
    BANK_FORMAT_VERSION,
    MAX_BANK_MEMBERS,
    BankMember,
    ResidualBank,
    ValveModel,
    bank_from_dict,
    is_bank_file,
    load_bank,
)
from .families import FAMILIES, BasisFamily

__all__ = [
    "BANK_FORMAT",
    "BANK_FORMAT_VERSION",
    "FAMILIES",
    "FORMAT",
    "FORMAT_VERSION",
    "MAPPED_OPTIONS",
    "MAX_BANK_MEMBERS",
    "MAX_MODEL_BYTES",
    "ORDER_CANDIDATES",
    "SELECTIONS",
    "AnalysisResult",
    "BankMember",
    "BasisFamily",
    "DataMapping",
    "ExtraInput",
    "FamilyShare",
    "FitResult",
    "FitTimes",
    "FreeRun",
    "NarxPredictor",
    "OrderTrial",
    "Orders",
    "OutputError",
    "ResidualBank",
    "Scaling",
    "TrainingRecord",
    "ValveModel",
    "analyse",
    "bank_from_dict",
    "free_run_many",
    "is_bank_file",
    "load_bank",
    "load_model",
    "model_facts",
    "model_from_dict",
    "model_to_dict",
    "read_file_text",
    "save_model",
    "select_orders",
]
