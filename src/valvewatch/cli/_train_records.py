"""Training records for ``valvewatch train``: joining files, holding out validation, checks.

Shared by the ``train`` command's modules; it knows the command's options but fits nothing.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from .._errors import DataError, ParameterError
from ..data import Dataset
from ..pipeline import check_training_data

__all__ = [
    "check_data",
    "names_of",
    "pieces_of",
    "with_output",
]


def pieces_of(ds: Dataset, min_len: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The fit's pieces of ``ds`` (:meth:`Dataset.pieces`), refused as a usage error."""
    try:
        return ds.pieces(min_len)
    except DataError as exc:
        raise ParameterError(str(exc)) from None


def _eng(m: Any) -> Any:
    unit = f" {m.unit}" if m.unit else ""
    return lambda v: f"{float(m.denormalise(np.asarray(v))):g}{unit}"


def names_of(files: str | list[str]) -> list[str]:
    return [files] if isinstance(files, str) else list(files)


def check_data(
    args: argparse.Namespace, train: Dataset, val: Dataset, minimum: Any, min_len: int
) -> None:
    """Refuse too few samples and a constant input or output, before any fitting."""
    check_training_data(
        train.u,
        train.require_output(),
        [(a, b) for a, b in train.segments if b - a >= min_len],
        val.u,
        val.require_output(),
        [(a, b) for a, b in val.segments if b - a >= min_len],
        minimum,
        source=", ".join(names_of(args.data)),
        val_source=None if args.validation is None else ", ".join(names_of(args.validation)),
        val_fraction=args.val_fraction,
        input_name=train.input_name,
        output_name=train.output_name,
        describe_input=_eng(train.input_map),
        describe_output=_eng(train.output_map),
    )


def with_output(ds: Dataset) -> Dataset:
    ds.require_output()
    return ds
