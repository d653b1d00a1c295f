"""The model a monitored valve runs, as its configuration table names it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..._errors import ModelFileError, ValvewatchError
from ._problems import Problems

__all__ = ["load_valve_model", "stored_range"]


def load_valve_model(
    p: Problems, path: Path, where: str
) -> tuple[Any, Any, int, float | None] | None:
    from ...model import ValveModel

    try:
        model = ValveModel.load(path)
    except ModelFileError as exc:
        p.add(where, f"'model': {exc}")
        return None
    if model.detector is None or model.is_bank:
        p.add(where, f"'model': {path} has no calibrated rule (train it with valvewatch train)")
        return None
    try:
        rule, window, _restart = model.rule()
    except ValvewatchError as exc:
        p.add(where, f"'model': {path}: {exc}")
        return None
    dt = model.detector.get("dt")
    return model, rule, window, None if dt is None else float(dt)


def stored_range(model: Any, key: str) -> tuple[float, float] | None:
    """The ``input_range`` or ``output_range`` the model's training data were read with,
    from the data mapping in its file; None when the file records none."""
    mapping = model.data_mapping
    value = None if mapping is None else mapping.read_options.get(key)
    if value is None:
        return None
    lo, hi = value
    return float(lo), float(hi)
