"""The deployed valve model: what a model file or a bank file holds, as one frozen type.

A :class:`ValveModel` is the fitted predictor together with everything the
production path needs beside it: the calibrated decision rule (its stored
description, from which the rule, the window and the restart mode follow), the
data mapping the training record was read with, the healthy valve's physical fit
and the training notes. A residual bank (``train --residual``) is a
:class:`ValveModel` too: it holds no predictor of its own but its members, each a
:class:`ValveModel` of one measured output, under the bank's false-alarm rate and
window.

:meth:`ValveModel.load` reads either file format (a model file of any format
version, or a bank file) and :meth:`ValveModel.save` writes the same document
back: the formats are those of :mod:`._io` and the bank file below, unchanged, so a file
written by an earlier release loads bit for bit. Nothing outside this package
reads a model file's sections from the predictor: ``detect``, ``predict``,
``fleet``, ``monitor``, ``serve`` and ``model-info`` take a :class:`ValveModel`.

The residual bank
-----------------
A bank of residuals: one predictor per measured output, one decision per window.

Each member is a :class:`ValveModel` of the project's own predictor (a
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

import dataclasses
import json
import math
import os
import stat
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._atomic import atomic_path
from .._errors import ModelFileError, ParameterError
from ._estimator import NarxPredictor
from ._io import (
    ModelState,
    document_from_state,
    read_file_text,
    read_model_file,
    write_model_file,
)
from ._layout import MAX_MODEL_BYTES
from ._mapping import DataMapping

if TYPE_CHECKING:
    from ..detection import DecisionRule

__all__ = [
    "BANK_FORMAT",
    "BANK_FORMAT_VERSION",
    "MAX_BANK_MEMBERS",
    "BankMember",
    "ResidualBank",
    "ValveModel",
    "bank_from_dict",
    "is_bank_file",
    "load_bank",
]


@dataclass(frozen=True, eq=False)
class ValveModel:
    """A trained valve model: predictor, rule, data mapping, physical fit, notes.

    Parameters
    ----------
    predictor : NarxPredictor or None
        The fitted predictor; None for a residual bank (its members have theirs).
    detector : mapping or None
        The calibrated rule's description (:func:`valvewatch.detection.detector_config`:
        the rule, its window, restart mode and calibration facts), as the model file
        stores it; None for a model without a calibrated rule.
    data_mapping : DataMapping or None
        How the training record was read (columns, units, ranges, sample time).
    physical_fit : mapping or None
        The healthy valve's physical fit (the JSON object of
        :class:`valvewatch.diagnosis.PhysicalFit`).
    bank : ResidualBank or None
        For a residual bank, the bank (its members, rate and window).
    """

    predictor: NarxPredictor | None
    detector: Mapping[str, Any] | None = None
    data_mapping: DataMapping | None = None
    physical_fit: Mapping[str, Any] | None = None
    bank: ResidualBank | None = None

    def __post_init__(self) -> None:
        if (self.predictor is None) == (self.bank is None):
            raise TypeError("a ValveModel holds either a predictor or a residual bank")

    # --- what it is --------------------------------------------------------------------

    @property
    def is_bank(self) -> bool:
        """Whether this is a residual bank (members, no predictor of its own)."""
        return self.bank is not None

    @property
    def members(self) -> tuple[BankMember, ...]:
        """A bank's members (each a name and a :class:`ValveModel`); empty for one model."""
        return () if self.bank is None else self.bank.members

    @property
    def network(self) -> NarxPredictor:
        """The predictor; a :class:`ModelFileError` for a bank, which has none."""
        if self.predictor is None:
            raise ModelFileError("a residual bank has no single predictor; use its members")
        return self.predictor

    @property
    def notes(self) -> Mapping[str, Any]:
        """What training recorded (files, columns, maps, checks); JSON-able."""
        if self.bank is not None:
            return self.bank.notes
        fr = self.network.fit_result_
        return {} if fr is None else fr.notes

    @property
    def has_rule(self) -> bool:
        """Whether a calibrated rule is stored."""
        return isinstance(self.detector, Mapping)

    def rule(
        self, *, window: int | None = None, restart: str | None = None
    ) -> tuple[DecisionRule, int, str]:
        """The stored rule, its window and restart mode (as calibrated unless given).

        Raises
        ------
        ModelFileError
            No calibrated rule is stored, or its description is malformed.
        ParameterError
            ``window`` differs from the calibrated window.
        """
        from ..detection import rule_from_config

        if not isinstance(self.detector, Mapping):
            raise ModelFileError("the model has no calibrated rule")
        return rule_from_config(dict(self.detector), window=window, restart=restart)

    @property
    def window(self) -> int | None:
        """The calibrated window (samples); None without a rule."""
        if self.bank is not None:
            return int(self.bank.window)
        if not isinstance(self.detector, Mapping):
            return None
        from ..detection import DEFAULT_WINDOW

        return int(self.detector.get("window", DEFAULT_WINDOW))

    @property
    def false_alarm_rate(self) -> float | None:
        """The false-alarm rate the rule was calibrated to, when stored."""
        if self.bank is not None:
            return float(self.bank.false_alarm_rate)
        far = None if self.detector is None else self.detector.get("false_alarm_rate")
        return None if far is None else float(far)

    @property
    def file_info(self) -> Mapping[str, Any]:
        """For a loaded model file, its ``format_version`` and ``package_version``."""
        return {} if self.predictor is None else self.predictor.file_info_

    def replace(self, **changes: Any) -> ValveModel:
        """A copy with ``changes`` (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    # --- files -------------------------------------------------------------------------

    def to_state(self) -> ModelState:
        """What a model file stores about this model (not for a bank)."""
        state = self.network.to_state()
        return dataclasses.replace(
            state,
            detector=None if self.detector is None else dict(self.detector),
            data=self.data_mapping,
            physical=None if self.physical_fit is None else dict(self.physical_fit),
        )

    @classmethod
    def from_state(cls, state: ModelState, name: str = "model") -> ValveModel:
        """The model a model file's state describes."""
        return cls(
            NarxPredictor.from_state(state, name),
            detector=state.detector,
            data_mapping=state.data,
            physical_fit=state.physical,
        )

    def to_dict(self) -> dict[str, Any]:
        """The file's JSON document (a model file's, or a bank file's)."""
        if self.bank is not None:
            return self.bank.to_dict()
        return document_from_state(self.to_state())

    @classmethod
    def from_dict(cls, doc: Any, name: str = "model") -> ValveModel:
        """The model a model file's JSON document describes, every field checked."""
        from ._io import state_from_document

        return cls.from_state(state_from_document(doc, name), name)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the model file (or the bank file) to ``path``, atomically.

        Raises
        ------
        ParameterError
            If the rule's description or the notes hold something JSON cannot store.
        """
        if self.bank is not None:
            return self.bank.save(path)
        return write_model_file(self.to_state(), path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ValveModel:
        """Read a model file (any format version) or a bank file, every field checked.

        Raises
        ------
        ModelFileError
            One line naming the file (and the member and field) for a missing, damaged
            or inconsistent file.
        """
        if is_bank_file(path):
            return cls.of_bank(load_bank(path))
        return cls.from_state(read_model_file(path), str(path))

    @classmethod
    def of_bank(cls, bank: ResidualBank) -> ValveModel:
        """The valve model of a residual bank."""
        return cls(None, bank=bank)


BANK_FORMAT = "valvewatch-bank"
BANK_FORMAT_VERSION = 1
#: The most members a bank file may hold.
MAX_BANK_MEMBERS = 16
#: Relative tolerance of a member's stored false-alarm rate against the bank's share.
_RATE_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class BankMember:
    """One residual of a bank: its name (the output column) and its trained valve model.

    ``model`` has a data mapping (the columns and ranges it reads) and a calibrated
    rule.
    """

    name: str
    model: ValveModel

    @property
    def inputs(self) -> tuple[str, ...]:
        """The columns the member reads: its input, then its extra inputs."""
        m = self.model.data_mapping
        assert m is not None  # checked when the bank is made
        return (str(m.read_options["input_col"]), *(str(e.column) for e in m.extra_inputs))

    @property
    def threshold(self) -> float:
        """The member's threshold on its residual energy."""
        d = self.model.detector
        assert d is not None  # checked when the bank is made
        return float(d["threshold"])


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
            "members": [{"name": m.name, "model": m.model.to_dict()} for m in self.members],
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
        if m.model.is_bank:
            raise ModelFileError(f"{where}: a member is one model, not a bank")
        mapping = m.model.data_mapping
        if mapping is None:
            raise ModelFileError(f"{where}: the member's model has no data mapping")
        if str(mapping.read_options.get("output_col")) != m.name:
            raise ModelFileError(
                f"{where}: the member's model predicts column "
                f"'{mapping.read_options.get('output_col')}', not '{m.name}'"
            )
        d = m.model.detector
        if d is None or "threshold" not in d:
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
        model = ValveModel.from_dict(m["model"], f"{name}: members[{i}] ('{nm}')")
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
