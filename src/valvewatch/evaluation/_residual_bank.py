"""A bank of residuals: one predictor per measured output, one decision per window.

Each member is the project's own predictor (:class:`~valvewatch.model.NarxPredictor`, a
model file of format 4 when it takes extra measured inputs) trained on healthy data to
predict one measured output from the inputs that physically drive it: the stem position
X from the controller output CV, the flow F from X and the pressures P1, P2 (and T1
where it varies). Each member carries its own calibrated one-class rule on its residual
energy, at ``false_alarm_rate / m`` for a bank of ``m`` members; the bank's decision on
a window is high when any member fires. By Boole's inequality the bank then fires on at
most ``false_alarm_rate`` of healthy windows whatever the members' dependence
(Bonferroni); docs/detection.md has the rule and its measured rate on fresh healthy data.

Bank file (``format`` ``valvewatch-bank``, ``format_version`` 1), JSON::

    {
      "format": "valvewatch-bank",
      "format_version": 1,
      "package_version": "0.1.0",
      "false_alarm_rate": 0.01,
      "combination": "bonferroni",
      "window": 160,
      "members": [{"name": "X", "model": {... a model file's document ...}}, ...]
    }

Each member's ``model`` is the JSON document of a model file (the arrays inline as
lists), read with every check a model file gets (format version, shapes of the
weights for its orders and extra inputs). The bank adds its own: the names are unique,
every member has a data mapping whose output column is its name, a calibrated rule at
``false_alarm_rate / m`` on the bank's window.
"""

from __future__ import annotations

import json
import math
import os
import stat
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._atomic import atomic_path
from .._errors import ModelFileError, ParameterError
from ..model import (
    MAX_MODEL_BYTES,
    NarxPredictor,
    model_from_dict,
    model_to_dict,
    read_file_text,
)

__all__ = [
    "BANK_FORMAT",
    "BANK_FORMAT_VERSION",
    "MAX_BANK_MEMBERS",
    "BankMember",
    "ResidualBank",
    "is_bank_file",
    "load_bank",
]

BANK_FORMAT = "valvewatch-bank"
BANK_FORMAT_VERSION = 1
#: The most members a bank file may hold.
MAX_BANK_MEMBERS = 16
#: Relative tolerance of a member's stored false-alarm rate against the bank's share.
_RATE_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class BankMember:
    """One residual of a bank: its name (the output column) and its trained predictor.

    ``model`` has a data mapping (the columns and ranges it reads) and a calibrated
    rule in ``detector_``.
    """

    name: str
    model: NarxPredictor

    @property
    def inputs(self) -> tuple[str, ...]:
        """The columns the member reads: its input, then its extra inputs."""
        m = self.model.data_mapping_
        assert m is not None  # checked when the bank is made
        return (str(m.read_options["input_col"]), *(str(e.column) for e in m.extra_inputs))

    @property
    def threshold(self) -> float:
        """The member's threshold on its residual energy."""
        return float(self.model.detector_["threshold"])  # type: ignore[index]


@dataclass(frozen=True, eq=False)
class ResidualBank:
    """Residual predictors combined into one decision per window (see the module notes).

    Attributes
    ----------
    members : tuple of BankMember
    false_alarm_rate : float
        The bank's overall rate; each member's rule is calibrated at its share.
    window : int
        Samples per window, the same for every member.
    combination : str
        ``'bonferroni'``: any member fires, each at ``false_alarm_rate / m``.
    notes : dict
        What training recorded (the file, the command's options), JSON-able.
    """

    members: tuple[BankMember, ...]
    false_alarm_rate: float
    window: int
    combination: str = "bonferroni"
    notes: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _check_members(self.members, self.false_alarm_rate, self.window, "bank")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.members)

    @property
    def rate_each(self) -> float:
        """Each member's share of the false-alarm rate."""
        return self.false_alarm_rate / len(self.members)

    def to_dict(self) -> dict[str, Any]:
        """The bank file's JSON document."""
        from .. import __version__

        return {
            "format": BANK_FORMAT,
            "format_version": BANK_FORMAT_VERSION,
            "package_version": __version__,
            "false_alarm_rate": float(self.false_alarm_rate),
            "combination": self.combination,
            "window": int(self.window),
            "notes": self.notes,
            "members": [{"name": m.name, "model": model_to_dict(m.model)} for m in self.members],
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the bank file to ``path`` (JSON), atomically."""
        try:
            text = json.dumps(self.to_dict(), indent=1, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"The bank cannot be saved: {exc}.") from None
        p = Path(path)
        with atomic_path(p) as tmp, open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.write("\n")
        return p


def _check_members(members: Sequence[BankMember], rate: float, window: int, name: str) -> None:
    """A :class:`ModelFileError` naming ``name`` and the member when the bank is inconsistent."""
    if not 1 <= len(members) <= MAX_BANK_MEMBERS:
        raise ModelFileError(
            f"{name}: a bank holds 1..{MAX_BANK_MEMBERS} members, not {len(members)}"
        )
    if not (isinstance(rate, float) and 0.0 < rate < 1.0):
        raise ModelFileError(f"{name}: field 'false_alarm_rate' must be a number in (0, 1)")
    each = rate / len(members)
    seen: set[str] = set()
    for i, m in enumerate(members):
        where = f"{name}: members[{i}] ('{m.name}')"
        if m.name in seen:
            raise ModelFileError(f"{where}: the residual '{m.name}' appears twice")
        seen.add(m.name)
        mapping = m.model.data_mapping_
        if mapping is None:
            raise ModelFileError(f"{where}: the member's model has no data mapping")
        if str(mapping.read_options.get("output_col")) != m.name:
            raise ModelFileError(
                f"{where}: the member's model predicts column "
                f"'{mapping.read_options.get('output_col')}', not '{m.name}'"
            )
        d = m.model.detector_
        if not isinstance(d, dict) or "threshold" not in d:
            raise ModelFileError(f"{where}: the member's model has no calibrated rule")
        far = d.get("false_alarm_rate")
        if not isinstance(far, float) or not math.isclose(far, each, rel_tol=_RATE_RTOL):
            raise ModelFileError(
                f"{where}: field 'model.detector.false_alarm_rate' is {far!r}; the bank's "
                f"share for {len(members)} members is {each:.6g}"
            )
        if int(d.get("window", -1)) != window:
            raise ModelFileError(
                f"{where}: field 'model.detector.window' is {d.get('window')!r}; the bank's "
                f"window is {window}"
            )


def bank_from_dict(doc: Any, name: str = "bank") -> ResidualBank:
    """The bank a bank file's document describes, every member checked as a model file."""
    if not isinstance(doc, dict):
        raise ModelFileError(f"{name}: not a valvewatch bank file (not a JSON object)")
    if doc.get("format") != BANK_FORMAT:
        raise ModelFileError(
            f"{name}: not a valvewatch bank file (format {doc.get('format')!r}, "
            f"expected {BANK_FORMAT!r})"
        )
    ver = doc.get("format_version")
    if type(ver) is not int or ver != BANK_FORMAT_VERSION:
        raise ModelFileError(
            f"{name}: field 'format_version' is {ver!r}; this release reads bank files of "
            f"version {BANK_FORMAT_VERSION}"
        )
    rate, window, comb = doc.get("false_alarm_rate"), doc.get("window"), doc.get("combination")
    if type(rate) is not float:
        raise ModelFileError(f"{name}: field 'false_alarm_rate' must be a number in (0, 1)")
    if type(window) is not int or window < 2:
        raise ModelFileError(f"{name}: field 'window' must be a whole number >= 2")
    if comb != "bonferroni":
        raise ModelFileError(f"{name}: field 'combination' is {comb!r}; expected 'bonferroni'")
    notes = doc.get("notes", {})
    if not isinstance(notes, dict):
        raise ModelFileError(f"{name}: field 'notes' must be a JSON object")
    raw = doc.get("members")
    if not isinstance(raw, list):
        raise ModelFileError(f"{name}: field 'members' must be a list")
    members = []
    for i, m in enumerate(raw):
        if not isinstance(m, dict) or set(m) != {"name", "model"}:
            raise ModelFileError(f"{name}: field 'members[{i}]' must hold 'name' and 'model'")
        nm = m["name"]
        if not isinstance(nm, str) or not nm.strip():
            raise ModelFileError(f"{name}: field 'members[{i}].name' must be a column name")
        model = model_from_dict(m["model"], f"{name}: members[{i}] ('{nm}')")
        members.append(BankMember(nm, model))
    _check_members(members, rate, window, name)
    return ResidualBank(tuple(members), rate, window, comb, notes)


def load_bank(path: str | os.PathLike[str]) -> ResidualBank:
    """Read and check a bank file written by :meth:`ResidualBank.save`.

    Raises
    ------
    ModelFileError
        One line naming the file (and the member and field) for a missing, damaged,
        tampered or inconsistent file.
    """
    name = str(path)
    text = read_file_text(path, name, kind="bank file", limit=MAX_BANK_MEMBERS * MAX_MODEL_BYTES)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelFileError(
            f"{name}: not a valvewatch bank file (invalid JSON at line {exc.lineno})"
        ) from None
    except RecursionError:
        raise ModelFileError(f"{name}: not a valvewatch bank file (nested too deeply)") from None
    return bank_from_dict(doc, name)


def is_bank_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a regular file whose first bytes name the bank format.

    Reads at most 4 KiB: commands that take a model file or a bank file (``detect``,
    ``model-info``) ask this first and read the file with the loader it names.
    """
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return False
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return False
    text = head.decode("utf-8", errors="replace")
    return '"format"' in text and f'"{BANK_FORMAT}"' in text.split('"members"')[0]
