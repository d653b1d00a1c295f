"""The paper's neural predictor: basis families, analysis, synthesis, the estimator, model files.

>>> from valvewatch.model import NarxPredictor, load_model
"""

from ._analysis import AnalysisResult, FamilyShare, analyse
from ._estimator import NarxPredictor
from ._families import FAMILIES
from ._io import FORMAT, FORMAT_VERSION, load_model, save_model
from ._network import Orders

__all__ = [
    "FAMILIES",
    "FORMAT",
    "FORMAT_VERSION",
    "AnalysisResult",
    "FamilyShare",
    "NarxPredictor",
    "Orders",
    "analyse",
    "load_model",
    "save_model",
]
