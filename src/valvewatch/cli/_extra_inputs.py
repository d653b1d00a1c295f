"""Extra measured inputs on the command line: ``--extra-input-col``, ``--extra-input-range``.

``train`` reads them from its records and stores them in the model's data mapping;
``predict`` and ``detect`` read the same columns of a new record by default (an option
given overrides the stored columns or ranges).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._words import plural
from ..data import Dataset, ExtraSignals
from ..pipeline import extra_inputs_for
from ._args import value_range
from ._output import info

__all__ = [
    "add_extra_input_options",
    "extra_for_model",
]

OPTION = "extra_input_col"
RANGE_OPTION = "extra_input_range"


def _columns(text: str) -> list[str | int]:
    cols = [c.strip() for c in text.split(",")]
    if not cols or any(not c for c in cols):
        raise argparse.ArgumentTypeError(f"expected column names separated by commas, got {text!r}")
    return [int(c) if c.isdigit() else c for c in cols]


def _lags(text: str) -> int | str:
    if text == "same":
        return text
    if not text.isdigit() or not 1 <= int(text) <= 50:
        raise argparse.ArgumentTypeError(f"expected 'same' or a whole number 1..50, got {text!r}")
    return int(text)


def add_extra_input_options(p: argparse.ArgumentParser, *, train: bool = False) -> None:
    """``--extra-input-col`` and ``--extra-input-range`` (and, for ``train``, their lags)."""
    g = p.add_argument_group("extra measured inputs")
    g.add_argument(
        "--extra-input-col",
        type=_columns,
        default=None,
        metavar="COL[,COL...]",
        help=(
            "further measured inputs of the model (supply pressure, pressures across the "
            "valve), by name or 0-based position; a multi-input predictor. "
            + (
                "Each is mapped to 0..1 of its range in the training record unless "
                "--extra-input-range gives it"
                if train
                else "Default: the columns the model was trained with"
            )
        ),
    )
    g.add_argument(
        "--extra-input-range",
        type=value_range,
        action="append",
        default=None,
        metavar="LO,HI",
        help=(
            "engineering values mapped to 0 and 1 of an extra input; once per column of "
            "--extra-input-col, in order; values beyond by more than 5 %% of the span are "
            "an error" + ("" if train else " (default: the ranges stored in the model)")
        ),
    )
    if train:
        g.add_argument(
            "--extra-input-lags",
            default=1,
            type=_lags,
            metavar="NB|same",
            help=(
                "lags of each extra input, at the input's delay nk (default 1; 'same': the "
                "input's nb, searched with it)"
            ),
        )


def _note_outside(args: argparse.Namespace, sig: ExtraSignals, source: str) -> None:
    far = [(n, k) for n, k in zip(sig.names, sig.outside, strict=True) if k]
    if far:
        info(
            args,
            f"note: {source}: "
            + "; ".join(
                f"{plural(k, 'sample')} of '{n}' {'lies' if k == 1 else 'lie'} beyond its "
                "training range"
                for n, k in far
            )
            + " (the model extrapolates there)",
        )


def extra_for_model(
    args: argparse.Namespace, model: Any, ds: Dataset, model_path: str
) -> NDArray[np.float64] | None:
    """The extra inputs of ``ds`` that ``model`` takes, normalised as in training
    (:func:`valvewatch.pipeline.extra_inputs_for`, with ``--extra-input-col`` and
    ``--extra-input-range``); None for a single-input model."""
    sig = extra_inputs_for(
        model,
        ds,
        columns=getattr(args, OPTION, None),
        ranges=getattr(args, RANGE_OPTION, None),
        model_name=model_path,
        say=lambda text: info(args, text),
    )
    if sig is None:
        return None
    _note_outside(args, sig, str(ds.source))
    return sig.values
