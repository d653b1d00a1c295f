"""A residual bank beside one record: every member scored, one verdict per window.

:func:`detect_bank` is ``valvewatch detect BANK DATA``'s work: each member reads its own
columns of the record (the caller's ``read``, with the member's data mapping), runs free
beside it and scores each window with its calibrated rule; the members must score the
same windows. :func:`bank_windows` combines their verdicts: a window is faulty when any
member fires (each rule at the bank's rate divided by the number of members, so the
bank's rate holds overall).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError
from ._detect import detect_record
from ._windows import verdicts

if TYPE_CHECKING:
    from ..data import Dataset
    from ..detection import DetectionResult
    from ..model import BankMember, ResidualBank

__all__ = ["bank_windows", "detect_bank"]

#: What ``read`` gives for a member: its record and its extra inputs (or None).
MemberRecord = tuple["Dataset", "NDArray[np.float64] | None"]


def detect_bank(
    bank: ResidualBank,
    read: Callable[[BankMember], MemberRecord],
    *,
    step: int | None = None,
    names: tuple[str, str] = ("MODEL", "DATA"),
) -> dict[str, DetectionResult]:
    """Each member's detection on the record, in the bank's order.

    Parameters
    ----------
    bank : ResidualBank
        The bank (``ValveModel.bank`` of a bank file).
    read : callable
        ``read(member) -> (record, extra)``: the record read with the member's data
        mapping and its extra inputs (:func:`extra_inputs_for`), called member by member
        just before the member is scored.
    step : int or None
        Samples between window starts (None: consecutive windows).
    names : (str, str)
        The bank's and the record's files, for messages.

    Raises
    ------
    DataError
        No window fits in the record for a member, or a member is scored on other
        windows than the first (its columns have other gaps or segments).
    """
    results: dict[str, DetectionResult] = {}
    for member in bank.members:
        rec, extra = read(member)
        window = member.model.window
        assert window is not None  # every member of a bank is calibrated
        longest = max(b - a for a, b in rec.segments)
        if longest < window:
            raise DataError(
                f"{names[1]}: no window of {window} samples fits in the record for the "
                f"residual {member.name} (longest contiguous stretch {longest} samples)"
            )
        found = detect_record(member.model, rec, step=step, extra=extra, names=names)
        results[member.name] = found.result
    first = next(iter(results.values()))
    for name, res in results.items():
        if not (
            np.array_equal(res.energies.start, first.energies.start)
            and np.array_equal(res.energies.end, first.energies.end)
        ):
            raise DataError(
                f"{names[1]}: the residual {name} is scored on other windows than "
                f"{bank.names[0]} (its columns have other gaps or segments); every residual "
                "of a bank must see the same samples"
            )
    return results


def bank_windows(results: dict[str, DetectionResult]) -> list[dict[str, Any]]:
    """One row per window of the bank: each member's residual energy and score, the
    members that fired, and the bank's verdict (faulty when any fired)."""
    per = {k: r.windows() for k, r in results.items()}
    first = next(iter(per.values()))
    out = []
    for i, w in enumerate(first):
        fired = [k for k in per if per[k][i]["faulty"]]
        out.append(
            {
                "start": w["start"],
                "end": w["end"],
                "start_time": w["start_time"],
                "end_time": w["end_time"],
                "energy_residual": {k: per[k][i]["energy_residual"] for k in per},
                "score": {k: per[k][i]["score"] for k in per},
                "fired": fired,
                "faulty": bool(fired),
                "verdict": verdicts([bool(fired)])[0],
            }
        )
    return out
