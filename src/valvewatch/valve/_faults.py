"""The fault table: every fault kind of every actuator model, and the fault specification.

A fault kind is one :class:`FaultKind` entry: its name, the actuator model it belongs to,
the unit and the check of its size, its label, and how it enters the simulation (the model's
*channel* it drives and the full-size amount it puts on that channel). Everything else reads
the table: :class:`FaultSpec` validation and :meth:`FaultSpec.describe`, the simulators'
fault encoding, :func:`parse_fault` and the command-line choices. Nothing guesses a kind
that is not in it.

Adding a fault kind
-------------------
A kind that acts through a channel the model already has (for the paper's valve: the
friction, the actuator demand, the measured position) is one :func:`register_fault_kind`
call in the model's table (``valve/_paper_faults.py`` for the paper's valve), plus its tests.
A kind with new physics also adds the channel to the model's simulator. A second actuator
model registers itself with :func:`register_actuator_model` (its name and channels) and then
its own kinds; each kind names its model, and a simulator refuses kinds of another model.

Examples
--------
>>> fault_kind("friction").unit
'fraction of stroke'
>>> FaultSpec("pressure_offset", -5.0, start_sample=100).describe()
'-5 kPa input offset from sample 100'
>>> parse_fault("offset:-5:100:50")
FaultSpec(kind='pressure_offset', value=-5.0, start_sample=100, ramp_samples=50)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .._errors import ParameterError, check_param
from .._validation import Options, check, is_finite_real, require

__all__ = [
    "FaultKind",
    "FaultSpec",
    "actuator_models",
    "fault_kind",
    "fault_kinds",
    "parse_fault",
    "register_actuator_model",
    "register_fault_kind",
]


@dataclass(frozen=True)
class FaultKind:
    """One entry of the fault table.

    Parameters
    ----------
    name : str
        The kind's name, as in ``FaultSpec.kind`` (``'friction'``).
    model : str
        The actuator model the kind applies to (``'paper'``: the paper's Appendix A valve).
    summary : str
        One line saying what the fault is and what its size means (for help and docs).
    unit : str
        Unit of the size ``FaultSpec.value`` (``'kPa'``, ``'fraction of stroke'``).
    expected : str
        What a valid size is, for error messages (``'a friction fraction in [0, 1)'``).
    accepts : callable ``(value) -> bool``
        Whether a finite size is valid.
    label : callable ``(value, params or None) -> str``
        A short label of the fault of this size; ``params`` (the healthy valve, when known)
        lets it say what changes from what (``'friction 5 % -> 10 %'``).
    channel : str
        The model's simulation channel the fault drives (one of the channels its model
        registered).
    amount : callable ``(value, params) -> float``
        The full-size amount the fault puts on its channel for the valve ``params`` (the
        channel's meaning is the model's; for example the demand change in normalised input).
    aliases : tuple of str
        Other spellings accepted by :func:`parse_fault` (``'offset'``).
    """

    name: str
    model: str
    summary: str
    unit: str
    expected: str
    accepts: Callable[[float], bool]
    label: Callable[[float, Any], str]
    channel: str
    amount: Callable[[float, Any], float]
    aliases: tuple[str, ...] = ()


_MODELS: dict[str, tuple[str, ...]] = {}
_KINDS: dict[str, FaultKind] = {}
_SPELLINGS: dict[str, str] = {}  # name or alias -> name


def register_actuator_model(name: str, channels: tuple[str, ...]) -> None:
    """Declare an actuator model and the simulation channels its fault kinds may drive.

    Parameters
    ----------
    name : str
        The model's name (``'paper'``, ``'damadics'``).
    channels : tuple of str
        The names of the model's fault inputs, in the order its simulator uses them.
    """
    o = "register_actuator_model"
    require(bool(name) and isinstance(name, str), "name", "a non-empty name", name, owner=o)
    require(
        name not in _MODELS,
        "name",
        "a model name not already registered",
        name,
        owner=o,
    )
    ok = bool(channels) and len(set(channels)) == len(channels)
    require(ok, "channels", "distinct channel names", channels, owner=o)
    _MODELS[name] = tuple(channels)


def register_fault_kind(kind: FaultKind) -> FaultKind:
    """Add a kind to the fault table (its name and aliases must be new); returns it."""
    o, name = "register_fault_kind", kind.name
    require(
        kind.model in _MODELS,
        "kind",
        f"a kind of a registered actuator model (known: {', '.join(_MODELS)})",
        kind,
        owner=o,
        shown=f"{name!r} of the model {kind.model!r}, which is not registered",
    )
    channels = _MODELS[kind.model]
    require(
        kind.channel in channels,
        "kind",
        f"a kind on a channel of the {kind.model!r} model ({', '.join(channels)})",
        kind,
        owner=o,
        shown=f"{name!r} on the channel {kind.channel!r}",
    )
    for spelling in (kind.name, *kind.aliases):
        ok = bool(spelling) and ":" not in spelling and spelling not in _SPELLINGS
        require(
            ok,
            "kind",
            "a kind whose name and aliases are new, not empty and without ':'",
            kind,
            owner=o,
            shown=f"{name!r}, whose spelling {spelling!r} is empty, contains "
            "':' or is already taken",
        )
    _KINDS[kind.name] = kind
    for spelling in (kind.name, *kind.aliases):
        _SPELLINGS[spelling] = kind.name
    return kind


def actuator_models() -> dict[str, tuple[str, ...]]:
    """The registered actuator models and their simulation channels."""
    return dict(_MODELS)


def fault_kinds(model: str | None = None) -> tuple[FaultKind, ...]:
    """The kinds of the fault table, in registration order; only ``model``'s when given."""
    if model is not None:
        check(None, "model", model, Options(tuple(_MODELS)))
    return tuple(k for k in _KINDS.values() if model is None or k.model == model)


def fault_kind(name: str, model: str | None = None) -> FaultKind:
    """The table entry of the kind called ``name`` (or one of its aliases).

    Raises
    ------
    ParameterError
        If no kind is called so, or (with ``model``) the kind belongs to another model.
    """
    key = _SPELLINGS.get(name) if isinstance(name, str) else None
    if key is None:
        known = ", ".join(k.name for k in fault_kinds(model))
        raise ParameterError(  # the sentence the sim-plant and simulate options say
            f"unknown fault kind {name!r}; expected one of {known}",
            parameter="name",
            expected=f"one of {known}",
            given=name,
            owner="fault_kind",
        )
    kind = _KINDS[key]
    if model is not None and kind.model != model:
        raise ParameterError(
            f"fault kind {kind.name!r} belongs to the {kind.model!r} actuator model, not to "
            f"the {model!r} model",
            parameter="name",
            expected=f"a kind of the {model!r} model",
            given=name,
            owner="fault_kind",
        )
    return kind


@dataclass(frozen=True)
class FaultSpec:
    """One injected actuator fault.

    Parameters
    ----------
    kind : str
        A kind of the fault table (:func:`fault_kinds`). The paper's valve has
        ``'friction'``: the Coulomb friction fraction changes to ``value`` (for example
        0.05 -> 0.10); ``'pressure_offset'``: ``value`` kPa are added to the actuator input
        pressure (the paper's -5 and -8 kPa), as an I/P calibration error, a weakened spring
        or a partly blocked air line would do.
    value : float
        The fault's size, in the kind's unit (``fault_kind(kind).unit``).
    start_sample : int
        First sample at which the fault acts (0: from the start).
    ramp_samples : int
        0 for an abrupt fault; otherwise the fault grows linearly and reaches
        its full size after this many samples (an incipient fault): at sample
        ``start_sample + j`` it has ``(j + 1) / ramp_samples`` of its size.
    """

    kind: str
    value: float
    start_sample: int = 0
    ramp_samples: int = 0

    def __post_init__(self) -> None:
        o = "FaultSpec"
        entry = _KINDS.get(self.kind) if isinstance(self.kind, str) else None
        check_param(o, "kind", entry is not None, f"one of {tuple(_KINDS)}", self.kind)
        assert entry is not None
        check_param(o, "value", is_finite_real(self.value), "a finite number", self.value)
        check_param(o, "value", entry.accepts(self.value), entry.expected, self.value)
        for name in ("start_sample", "ramp_samples"):
            v = getattr(self, name)
            check_param(
                o,
                name,
                isinstance(v, int) and not isinstance(v, bool) and v >= 0,
                "a non-negative integer",
                v,
            )

    @property
    def entry(self) -> FaultKind:
        """The fault table's entry of this fault's kind."""
        return _KINDS[self.kind]

    def describe(self, params: Any = None) -> str:
        """A short label: ``'friction 5 % -> 10 %'``, ``'-5 kPa input offset from sample 9'``.

        Parameters
        ----------
        params : ValveParams, optional
            The healthy valve; with it the label says what changes from what.
        """
        text = self.entry.label(self.value, params)
        if self.ramp_samples:
            text += f" (ramp over {self.ramp_samples} samples)"
        if self.start_sample:
            text += f" from sample {self.start_sample}"
        return text


def parse_fault(text: str, *, model: str | None = None, dt: float | None = None) -> FaultSpec:
    """Read a fault written ``KIND:SIZE[:START[:RAMP]]`` (the command-line spelling).

    Parameters
    ----------
    text : str
        ``KIND`` a kind of the fault table or an alias, ``SIZE`` in the kind's unit,
        ``START`` and ``RAMP`` as in :class:`FaultSpec` (default 0: from the start, abrupt).
    model : str, optional
        Accept only kinds of this actuator model.
    dt : float, optional
        Sample time, s. When given, ``START`` and ``RAMP`` are in seconds (rounded to whole
        samples); otherwise they are sample counts.

    Returns
    -------
    FaultSpec
    """
    o, form = "parse_fault", "KIND:SIZE[:START[:RAMP]]"
    parts = text.split(":") if isinstance(text, str) else []
    require(2 <= len(parts) <= 4, "text", form, text, owner=o)
    kind = fault_kind(parts[0].strip(), model)
    try:
        size = float(parts[1])
        times = [float(p) for p in parts[2:]]
    except ValueError:
        raise ParameterError(
            parameter="text",
            expected=f"{form} with numbers after the kind",
            given=text,
            owner=o,
        ) from None
    ok = is_finite_real(size) and kind.accepts(size)
    require(
        ok,
        "text",
        f"{form} whose SIZE, for a {kind.name} fault, is {kind.expected}",
        text,
        owner=o,
    )
    samples = []
    for t in times:
        n = t / dt if dt is not None else t
        if not (math.isfinite(n) and n >= 0 and (dt is not None or n == int(n))):
            unit = "seconds >= 0" if dt is not None else "whole samples >= 0"
            raise ParameterError(
                parameter="text",
                expected=f"{form} with START and RAMP in {unit}",
                given=text,
                owner=o,
            )
        samples.append(round(n))
    samples += [0] * (2 - len(samples))
    return FaultSpec(kind.name, size, samples[0], samples[1])
