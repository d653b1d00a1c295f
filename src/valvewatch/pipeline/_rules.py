"""What a record is scored with: the decision rule, window and restart, and the checks
that the record fits them, before any work.

:func:`choose_rule` is how ``valvewatch detect`` picks its rule from the model file and
the rule options (``rule``, ``threshold``, ``rule_file``, ``window``, ``restart``:
``--rule``, ``--threshold``, ``--rule-file``, ``--window``, ``--restart`` on the command
line, whose names its messages use); :func:`read_rule_file` reads a rule saved as
JSON; :func:`check_record_windows` refuses a record no window fits in, or whose sliding
windows restarted one by one would not fit in memory.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .._errors import DataError, ModelFileError, ParameterError
from .._limits import check_sample_count
from .._words import plural
from ..detection import (
    DEFAULT_WINDOW,
    DecisionRule,
    check_rule_fits,
    rule_class,
    rule_from_dict,
    rule_kinds,
)

if TYPE_CHECKING:
    from ..data import Dataset
    from ..model import ValveModel

__all__ = ["RuleChoice", "check_record_windows", "choose_rule", "read_rule_file"]


@dataclass(frozen=True)
class RuleChoice:
    """The rule a record is scored with, and where it came from.

    Attributes
    ----------
    rule : DecisionRule
        The fitted rule.
    window : int
        Samples per window.
    restart : str
        ``"segment"`` or ``"window"``: where the predictor starts from the measurement.
    description : str
        One line on the rule and its origin (``"one-class: residual energy above ..."``).
    """

    rule: DecisionRule
    window: int
    restart: str
    description: str


def read_rule_file(path: str | Path) -> DecisionRule:
    """The rule saved as JSON at ``path``: ``DecisionRule.to_dict()``, or a model file
    (its ``detector`` section).

    Raises
    ------
    DataError
        No such file.
    ModelFileError
        The file is not JSON, or not a rule description (named with the path).
    """
    p = Path(path)
    if not p.is_file():
        raise DataError(f"{path}: no such rule file")
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"{path}: not a JSON rule description ({exc})") from exc
    if isinstance(d, dict) and "rule" not in d and isinstance(d.get("detector"), dict):
        d = d["detector"]
    try:
        return rule_from_dict(d)
    except ModelFileError as exc:
        raise ModelFileError(f"{path}: {exc}") from exc


def choose_rule(
    valve: ValveModel,
    *,
    rule: str | None = None,
    threshold: float | None = None,
    rule_file: str | Path | None = None,
    window: int | None = None,
    restart: str | None = None,
    model_name: str = "MODEL",
) -> RuleChoice:
    """The rule, window and restart ``valve`` scores a record with.

    Parameters
    ----------
    valve : ValveModel
        The trained model; its stored (calibrated) rule is the default.
    rule : str or None
        A rule kind (:func:`~valvewatch.detection.rule_kinds`): the stored rule of that
        kind, or with ``threshold`` one made from a threshold alone. None: the stored
        rule's kind, else ``"one-class"``.
    threshold : float or None
        The threshold on the score of a rule made from a threshold alone (``rule``
        ``"threshold"``: the residual energy).
    rule_file : str, Path or None
        A rule saved as JSON (:func:`read_rule_file`); overrides ``rule``.
    window, restart : int, str or None
        Samples per window and the restart mode; None: as calibrated, else
        160 samples and ``"segment"``. A stored threshold holds only for its window.
    model_name : str
        The model's file, for messages.

    Raises
    ------
    ParameterError
        ``threshold`` without a rule made from a threshold alone, such a rule without
        ``threshold``, another window than the calibrated one, or a rule file whose rule
        does not fit the model.
    ModelFileError
        The model stores no calibrated rule of the kind asked for.
    """
    if rule_file is not None:
        return _from_file(valve, rule_file, window or DEFAULT_WINDOW, restart or "segment")
    stored = valve.detector
    stored_kind = stored.get("rule") if stored is not None else None
    kind = rule or stored_kind or "one-class"  # default: the rule stored in the model
    cls = rule_class(kind) if kind in rule_kinds() else None
    if threshold is not None:
        if rule is None or cls is None or not cls.from_threshold_alone:
            takes = [k for k in rule_kinds() if rule_class(k).from_threshold_alone]
            raise ParameterError(f"--threshold applies to --rule {' or '.join(takes)} only")
        what = "residual energy" if kind == "threshold" else f"{kind} score"
        return RuleChoice(
            cls.from_threshold(threshold),
            window or DEFAULT_WINDOW,
            restart or "segment",
            f"{what} above {threshold:g}",
        )
    if stored is None or stored_kind != kind:
        if cls is not None and cls.from_threshold_alone:
            what = "a residual energy" if kind == "threshold" else "a threshold on its score"
            raise ParameterError(f"--rule {kind} needs --threshold E ({what})")
        raise ModelFileError(
            f"{model_name}: the model has no calibrated {kind} rule; re-run "
            "'valvewatch train' (it calibrates a rule on held-out healthy data) or "
            "use --rule threshold --threshold E"
        )
    return _stored(valve, kind, window, restart, model_name)


def _from_file(valve: ValveModel, path: str | Path, window: int, restart: str) -> RuleChoice:
    found = read_rule_file(path)
    try:
        check_rule_fits(found, valve.network, window)
    except ParameterError as exc:
        raise ParameterError(f"--rule-file {path}: {exc}") from exc
    return RuleChoice(found, window, restart, f"{found.kind} rule from {path}")


def _stored(
    valve: ValveModel, kind: str, window: int | None, restart: str | None, model_name: str
) -> RuleChoice:
    """The calibrated rule of the model, said with how it was calibrated."""
    stored = valve.detector
    assert stored is not None
    try:
        found, cal_window, cal_restart = valve.rule(window=window, restart=restart)
    except ModelFileError as exc:
        raise ModelFileError(f"{model_name}: {exc}") from exc
    except ParameterError as exc:  # another window than calibrated: say it with the options
        cal = int(stored.get("window", DEFAULT_WINDOW))
        raise ParameterError(
            f"--window {window}: the model's {kind} threshold was calibrated on "
            f"{cal}-sample windows and holds only for them; use --window {cal}, or --rule "
            "threshold --threshold E for another window"
        ) from exc
    far = stored.get("false_alarm_rate")
    n = stored.get("calibration_windows")
    if stored.get("rule") == "tolerance" and far is not None:
        how = (
            f"the order statistic of {n} held-out windows"
            if stored.get("method") == "empirical"
            else f"a model of {stored.get('held_out_samples')} held-out samples and "
            f"{stored.get('references')} reference fits"
        )
        text = (
            f"tolerance: residual energy above {found.threshold_:.4g}, for "
            f"{100 * float(far):g} % false alarms on fresh healthy data, from {how}"
        )
    elif far is not None:
        text = (
            f"one-class: residual energy above {found.threshold_:.4g}, calibrated to "
            f"{100 * float(far):g} % false alarms on {n} healthy windows"
        )
    else:
        text = f"{found.kind} rule stored in the model"
    return RuleChoice(found, cal_window, cal_restart, text)


def check_record_windows(
    rec: Dataset,
    window: int,
    *,
    step: int | None = None,
    restart: str = "segment",
    name: str | None = None,
) -> None:
    """Refuse, before any work, a record that ``window``-sample windows cannot score.

    Parameters
    ----------
    rec : Dataset
        The record (its ``segments``).
    window : int
        Samples per window.
    step : int or None
        Samples between window starts (None: the window).
    restart : str
        With ``"window"`` and sliding windows (``step < window``) every window is a
        copy of the record's samples: their number is capped by
        :data:`valvewatch._limits.MAX_SAMPLES`.
    name : str or None
        The record's file, for messages (default: its source).

    Raises
    ------
    DataError
        No window fits in any segment of the record.
    ParameterError
        The window copies would exceed the memory cap.
    """
    longest = max(b - a for a, b in rec.segments)
    if longest < window:
        segs = len(rec.segments)
        where = (
            f"{rec.n_samples} samples"
            if segs == 1
            else f"{rec.n_samples} samples in {plural(segs, 'segment')} split by gaps, the "
            f"longest {longest} samples"
        )
        raise DataError(
            f"{rec.source if name is None else name}: no window of {window} samples fits in "
            f"the record ({where}); give a record with at least {window} contiguous samples"
        )
    step = step or window
    if restart != "window" or step >= window:
        return
    n = sum((b - a - window) // step + 1 for a, b in rec.segments if b - a >= window)
    check_sample_count(n * window, "--restart window with --step", "samples of window copies")
