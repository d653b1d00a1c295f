"""The healthy valve's physical parameters identified from a record.

:func:`identify_valve` fits the paper's Appendix A valve (stroke time ``Ts``, time
constant ``Tc``, Coulomb friction ``F``) and an input offset to a record of the healthy
valve, by least squares of the exact simulator's free-run output against the measured position.

The fit
-------
Parameters ``x = (F, ln Ts, ln Tc, offset)`` within bounds (``F`` in 0..0.5 of stroke,
``Ts`` 0.02..200 s, ``Tc`` 0.005..100 s, offset within half the input span). The model
is piecewise smooth in ``x`` (the stem sticks, moves first-order, or moves at its
velocity limit), so:

1. starts come from the data: ``F`` and the offset from the positions at which the
   stem settled at the end of each held input, approached from below (``u + o - F``)
   and from above (``u + o + F``); ``Ts`` from the largest speed of the stem; ``Tc``
   from a coarse grid. The grid of 195 valves around these starts is simulated in batched
   calls of ``GRID_CHUNK`` (so that memory stays a few records), and its three best points,
   plus one jittered copy of the best (``rng``), are refined;
2. each is refined by :func:`scipy.optimize.least_squares` (trust-region reflective,
   bounds) with a forward-difference Jacobian of absolute step 1e-3 in ``x``, wide
   enough to step over the kinks of the piecewise model and small against the
   parameters' scales; the best optimum is kept.

Uncertainty
-----------
From the Jacobian ``J`` at the optimum: ``cov = s^2 (J^T J)^-1 * n / n_eff``, with
``s^2 = RSS / (n - 4)`` and the effective sample size ``n_eff = n (1 - rho) / (1 + rho)``
from the lag-1 autocorrelation ``rho`` of the residual (an AR(1) correction, ``rho``
clipped to 0..0.99). Intervals are 95 % normal intervals: for ``F`` and the offset
``estimate +- 1.96 se``; for ``Ts`` and ``Tc`` the same in ``ln`` and exponentiated, so
they are never negative. ``Ts`` is identifiable only if the stem reaches its velocity
limit (``|d - y| - F > Tc / Ts``) somewhere in the record; otherwise its interval is wide.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, ParameterError
from .._rng import RngLike, as_generator
from ..valve import ValveParams
from ._forward import Candidate, check_record, predict_segments, stretches_of
from ._uncertainty import effective_samples, standard_errors

__all__ = [
    "PHYSICAL_FIT_VERSION",
    "PhysicalFit",
    "check_input_range",
    "effective_samples",
    "identify_valve",
]

log = logging.getLogger(__name__)

PHYSICAL_FIT_VERSION = 1
Z95 = 1.959963984540054
DIFF_STEP = 1e-3
MIN_SAMPLES = 200
GRID_CHUNK = 8
LOWER = np.array([0.0, math.log(0.02), math.log(0.005), -0.5])
UPPER = np.array([0.5, math.log(200.0), math.log(100.0), 0.5])

Array = NDArray[np.float64]


def check_input_range(input_range_kpa: object) -> tuple[float, float]:
    """Validate an input range ``(low_kpa, high_kpa)``; return it as floats."""
    try:
        lo, hi = (float(v) for v in input_range_kpa)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ParameterError(
            "The 'input_range_kpa' parameter must be a pair (low, high) of pressures in kPa. "
            f"Got {input_range_kpa!r} instead."
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        raise ParameterError(
            "The 'input_range_kpa' parameter must be finite with high > low. "
            f"Got {input_range_kpa!r} instead."
        )
    return lo, hi


def _interval(v: object, name: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in v)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ParameterError(
            f"The '{name}' of PhysicalFit must be a pair (low, high). Got {v!r} instead."
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ParameterError(
            f"The '{name}' of PhysicalFit must be finite with low <= high. Got {v!r} instead."
        )
    return lo, hi


@dataclass(frozen=True)
class PhysicalFit:
    """Physical parameters of a valve identified from a record, with 95 % intervals.

    Attributes
    ----------
    friction : float
        Coulomb friction, fraction of stroke.
    stroke_time_s : float
        Stroke time at the velocity limit, s.
    time_constant_s : float
        Time constant of small motions, s.
    offset : float
        Input offset, fraction of the input span (added to the normalised input).
    friction_se, stroke_time_se_s, time_constant_se_s, offset_se : float
        Standard errors, in the units of the estimates.
    friction_interval, stroke_time_interval_s, time_constant_interval_s, offset_interval
        95 % intervals ``(low, high)``.
    residual_rms : float
        Root-mean-square of the fit residual, fraction of stroke: the healthy valve's
        residual level that a diagnosis compares against.
    n_samples : int
        Samples fitted.
    n_effective : float
        Effective sample size of the residual (see the module notes).
    dt : float
        Sample time of the record, s.
    input_low_kpa, input_high_kpa : float
        Input range that the normalised input spans, in ``input_unit`` (kPa for a pressure).
    input_unit : str
        Unit of the input range and of the offsets reported: ``'kPa'`` (an actuator pressure,
        the default) or another, for instance ``'%'`` for a controller output; the valve
        model is the same, only the words change. Written by :meth:`to_dict` only when it is
        not ``'kPa'``.
    """

    friction: float
    stroke_time_s: float
    time_constant_s: float
    offset: float
    friction_se: float
    stroke_time_se_s: float
    time_constant_se_s: float
    offset_se: float
    friction_interval: tuple[float, float]
    stroke_time_interval_s: tuple[float, float]
    time_constant_interval_s: tuple[float, float]
    offset_interval: tuple[float, float]
    residual_rms: float
    n_samples: int
    n_effective: float
    dt: float
    input_low_kpa: float = 20.0
    input_high_kpa: float = 100.0
    input_unit: str = "kPa"

    def __post_init__(self) -> None:
        o = "PhysicalFit"
        u = self.input_unit
        if not (isinstance(u, str) and 0 < len(u) <= 20 and u.strip() == u):
            raise ParameterError(f"The 'input_unit' parameter of {o} must be a unit. Got {u!r}.")
        for f in fields(self):
            if f.name == "input_unit":
                continue
            v = getattr(self, f.name)
            if f.name.endswith("interval") or f.name.endswith("interval_s"):
                object.__setattr__(self, f.name, _interval(v, f.name))
                continue
            if f.name == "n_samples":
                ok = isinstance(v, int | np.integer) and not isinstance(v, bool) and v > 0
                if not ok:
                    raise ParameterError(
                        f"The 'n_samples' parameter of {o} must be a positive integer. "
                        f"Got {v!r} instead."
                    )
                object.__setattr__(self, f.name, int(v))
                continue
            if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
                raise ParameterError(
                    f"The '{f.name}' parameter of {o} must be a finite number. Got {v!r} instead."
                )
            if not math.isfinite(float(v)):
                raise ParameterError(
                    f"The '{f.name}' parameter of {o} must be a finite number. Got {v!r} instead."
                )
            object.__setattr__(self, f.name, float(v))
        if self.input_high_kpa <= self.input_low_kpa:
            raise ParameterError(
                f"The 'input_high_kpa' parameter of {o} must be greater than input_low_kpa "
                f"({self.input_low_kpa}). Got {self.input_high_kpa!r} instead."
            )
        for name in ("friction_se", "stroke_time_se_s", "time_constant_se_s", "offset_se"):
            if getattr(self, name) < 0:
                raise ParameterError(
                    f"The '{name}' parameter of {o} must be non-negative. "
                    f"Got {getattr(self, name)!r} instead."
                )
        for name in ("residual_rms", "dt", "n_effective"):
            if not getattr(self, name) > 0:
                raise ParameterError(
                    f"The '{name}' parameter of {o} must be positive. "
                    f"Got {getattr(self, name)!r} instead."
                )
        ValveParams(
            stroke_time_s=self.stroke_time_s,
            time_constant_s=self.time_constant_s,
            friction=self.friction,
            input_low_kpa=self.input_low_kpa,
            input_high_kpa=self.input_high_kpa,
        )  # validates the valve itself

    @property
    def input_span_kpa(self) -> float:
        """Width of the input range, kPa."""
        return self.input_high_kpa - self.input_low_kpa

    @property
    def offset_kpa(self) -> float:
        """Input offset, kPa."""
        return self.offset * self.input_span_kpa

    @property
    def offset_se_kpa(self) -> float:
        """Standard error of the input offset, kPa."""
        return self.offset_se * self.input_span_kpa

    @property
    def offset_interval_kpa(self) -> tuple[float, float]:
        """95 % interval of the input offset, kPa."""
        s = self.input_span_kpa
        return (self.offset_interval[0] * s, self.offset_interval[1] * s)

    @property
    def params(self) -> ValveParams:
        """The identified valve as :class:`~valvewatch.valve.ValveParams`."""
        return ValveParams(
            stroke_time_s=self.stroke_time_s,
            time_constant_s=self.time_constant_s,
            friction=self.friction,
            input_low_kpa=self.input_low_kpa,
            input_high_kpa=self.input_high_kpa,
        )

    def candidate(self) -> Candidate:
        """The identified valve with its input offset, as a forward-model candidate."""
        return Candidate(self.params, offset=self.offset)

    def describe(self) -> str:
        """One line in words, e.g. ``'friction 4.9 % of stroke (4.8..5.0), ...'``."""
        fi, si, ci, oi = (
            self.friction_interval,
            self.stroke_time_interval_s,
            self.time_constant_interval_s,
            self.offset_interval_kpa,
        )
        return (
            f"friction {100 * self.friction:.2f} % of stroke "
            f"({100 * fi[0]:.2f}..{100 * fi[1]:.2f}), "
            f"stroke time {self.stroke_time_s:.3g} s "
            + (
                f"({si[0]:.3g}..{si[1]:.3g}), "
                if si[1] <= 100 * si[0]
                else "(not determined: the stem never reached its velocity limit), "
            )
            + f"time constant {self.time_constant_s:.3g} s ({ci[0]:.3g}..{ci[1]:.3g}), "
            f"input offset {self.offset_kpa:+.2f} {self.input_unit} ({oi[0]:+.2f}..{oi[1]:+.2f}); "
            f"residual rms {100 * self.residual_rms:.3f} % of stroke over "
            f"{self.n_samples} samples"
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict; :meth:`from_dict` reads it back exactly."""
        d: dict[str, Any] = {"kind": "physical_fit", "version": PHYSICAL_FIT_VERSION}
        for f in fields(self):
            v = getattr(self, f.name)
            d[f.name] = list(v) if isinstance(v, tuple) else v
        if self.input_unit == "kPa":
            del d["input_unit"]  # the files of a pressure input stay as they were
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PhysicalFit:
        """Read a dict written by :meth:`to_dict`, checking kind, version and every field.

        Raises
        ------
        ModelFileError
            If the dict is not a physical fit of a known version, lacks a field, has an
            unknown one, or a value is out of range.
        """
        if not isinstance(d, dict):
            raise ModelFileError(f"A physical fit must be a JSON object. Got {type(d).__name__}.")
        if d.get("kind") != "physical_fit":
            raise ModelFileError(
                f"A physical fit must have kind 'physical_fit'. Got {d.get('kind')!r}."
            )
        if d.get("version") != PHYSICAL_FIT_VERSION:
            raise ModelFileError(
                f"Physical fit version {d.get('version')!r} is not supported "
                f"(this valvewatch reads version {PHYSICAL_FIT_VERSION})."
            )
        names = {f.name for f in fields(cls)}
        given = set(d) - {"kind", "version"}
        missing = sorted(names - given - {"input_unit"})
        unknown = sorted(given - names)
        if missing:
            raise ModelFileError(f"The physical fit lacks the field(s) {missing}.")
        if unknown:
            raise ModelFileError(f"The physical fit has unknown field(s) {unknown}.")
        try:
            return cls(**{k: d[k] for k in names if k in d})
        except ParameterError as exc:
            raise ModelFileError(f"The physical fit is invalid: {exc}") from None


def _candidate(x: Array, base: ValveParams) -> Candidate:
    p = replace(
        base,
        friction=float(x[0]),
        stroke_time_s=math.exp(x[1]),
        time_constant_s=math.exp(x[2]),
    )
    return Candidate(p, offset=float(x[3]))


def _settled_starts(u: Array, y: Array) -> tuple[float, float] | None:
    """``(F, offset)`` from where the stem settled at the end of held inputs, if any."""
    change = np.flatnonzero(np.diff(u) != 0) + 1
    starts = np.r_[0, change]
    ends = np.r_[change, u.size]
    e_up: list[float] = []
    e_down: list[float] = []
    for s, e in zip(starts, ends, strict=True):
        if e - s < 5:
            continue
        moved = y[e - 1] - y[s]
        if abs(moved) < 0.01:
            continue
        (e_up if moved > 0 else e_down).append(float(y[e - 1] - u[e - 1]))
    if len(e_up) < 3 or len(e_down) < 3:
        return None
    up, down = float(np.median(e_up)), float(np.median(e_down))
    return (down - up) / 2, (down + up) / 2


def _starts(u: Array, y: Array, dt: float) -> list[Array]:
    guess = _settled_starts(u, y)
    f0, o0 = guess if guess is not None else (0.05, 0.0)
    f0 = min(max(f0, 0.002), 0.4)
    o0 = min(max(o0, -0.4), 0.4)
    speed = float(np.quantile(np.abs(np.diff(y)), 0.99)) / dt
    ts0 = min(max(1.0 / speed, 0.05), 100.0) if speed > 0 else 2.0
    grid = []
    for f in (0.6 * f0, f0, 1.4 * f0):
        for ts in ts0 * np.geomspace(0.7, 4.0, 5):
            for tc in np.geomspace(0.05, 20.0, 13):
                grid.append(np.array([f, math.log(ts), math.log(tc), o0]))
    return [np.clip(g, LOWER + 1e-9, UPPER - 1e-9) for g in grid]


def _physical_fit(best: Any, n: int, dt: float, lo: float, hi: float) -> PhysicalFit:
    """The estimates, standard errors and 95 % intervals at the optimum (module notes)."""
    x = best.x
    r = best.fun
    p = x.size
    n_eff = effective_samples(r)
    s2 = float(r @ r) / max(n - p, 1)
    jac = np.asarray(best.jac, dtype=np.float64)
    se = standard_errors(jac, s2 * n / n_eff)
    f, lts, ltc, off = (float(v) for v in x)
    ts, tc = math.exp(lts), math.exp(ltc)
    fit = PhysicalFit(
        friction=f,
        stroke_time_s=ts,
        time_constant_s=tc,
        offset=off,
        friction_se=float(se[0]),
        stroke_time_se_s=ts * float(se[1]),
        time_constant_se_s=tc * float(se[2]),
        offset_se=float(se[3]),
        friction_interval=(max(f - Z95 * se[0], 0.0), f + Z95 * se[0]),
        stroke_time_interval_s=(
            math.exp(max(lts - Z95 * se[1], -700.0)),
            math.exp(min(lts + Z95 * se[1], 700.0)),
        ),
        time_constant_interval_s=(
            math.exp(max(ltc - Z95 * se[2], -700.0)),
            math.exp(min(ltc + Z95 * se[2], 700.0)),
        ),
        offset_interval=(off - Z95 * se[3], off + Z95 * se[3]),
        residual_rms=max(math.sqrt(float(r @ r) / n), 1e-12),
        n_samples=n,
        n_effective=n_eff,
        dt=dt,
        input_low_kpa=lo,
        input_high_kpa=hi,
    )
    return fit


def identify_valve(
    u: ArrayLike,
    y: ArrayLike,
    dt: float,
    *,
    input_range_kpa: tuple[float, float] = (20.0, 100.0),
    segments: Sequence[tuple[int, int]] | None = None,
    rng: RngLike = None,
    input_unit: str = "kPa",
) -> PhysicalFit:
    """Identify the healthy valve's friction, stroke time, time constant and input offset.

    Parameters
    ----------
    u : array_like of shape (n_samples,)
        Valve input, normalised 0..1 over the input range.
    y : array_like of shape (n_samples,)
        Measured stem position, fraction of stroke.
    dt : float
        Sample time, s.
    input_range_kpa : (float, float)
        Pressures that the normalised input 0 and 1 stand for, kPa (reported offsets).
    segments : sequence of (start, stop), optional
        Contiguous stretches of the record (default: all of it), as
        :attr:`valvewatch.data.Dataset.segments`: each is simulated from its own first
        sample, none across a gap; stretches shorter than 20 samples are left out.
    rng : numpy.random.Generator, int or None
        Source of the jitter of one extra start (see the module notes).
    input_unit : str
        Unit of ``input_range_kpa`` and of the reported offsets (``'%'`` for a controller
        output read as 0..100 %).

    Returns
    -------
    PhysicalFit

    Raises
    ------
    ParameterError
        If the signals are not 1-D of one length, have fewer than 200 samples (in the
        stretches used), contain NaN, or ``dt``, ``input_range_kpa`` or ``segments`` is
        invalid.

    Examples
    --------
    >>> import numpy as np
    >>> from valvewatch.excitation import band_limited_uniform
    >>> from valvewatch.valve import simulate
    >>> u = band_limited_uniform(2000, rng=1)
    >>> y = simulate(u, noise_std=0.002, rng=2)
    >>> fit = identify_valve(u, y, 0.1, rng=0)
    >>> round(100 * fit.friction, 1), round(fit.stroke_time_s, 1), round(fit.time_constant_s, 1)
    (5.0, 2.0, 1.0)
    """
    ua, ya = check_record(u, y, dt, min_samples=MIN_SAMPLES)
    lo, hi = check_input_range(input_range_kpa)
    g = as_generator(rng)
    dt = float(dt)
    base = ValveParams(input_low_kpa=lo, input_high_kpa=hi)
    seg = stretches_of(ua, ya, segments, min_samples=MIN_SAMPLES)
    ua = np.concatenate([s.u for s in seg])
    ya = np.concatenate([s.y for s in seg])

    def predict(xs: Sequence[Array]) -> Array:
        parts = predict_segments(seg, [_candidate(x, base) for x in xs], dt)
        return np.concatenate(parts, axis=1)

    grid = _starts(ua, ya, dt)
    chunks = (predict(grid[i : i + GRID_CHUNK]) for i in range(0, len(grid), GRID_CHUNK))
    rss = np.concatenate([np.sum((pred - ya) ** 2, axis=1) for pred in chunks])
    order = np.argsort(rss)
    starts = [grid[i] for i in order[:3]]
    jitter = starts[0] * np.array([1.0, 1.0, 1.0, 1.0]) + g.normal(0, [0.01, 0.2, 0.3, 0.01])
    starts.append(np.clip(jitter, LOWER + 1e-9, UPPER - 1e-9))

    def fun(x: Array) -> Array:
        return predict([x])[0] - ya

    from scipy.optimize import least_squares  # scipy.optimize: only when a fit is made

    best = None
    for x0 in starts:
        res = least_squares(
            fun,
            x0,
            bounds=(LOWER, UPPER),
            diff_step=DIFF_STEP,
            x_scale=np.array([0.01, 0.1, 0.1, 0.01]),
            max_nfev=300,
        )
        if best is None or res.cost < best.cost:
            best = res
    assert best is not None
    fit = replace(_physical_fit(best, ya.size, dt, lo, hi), input_unit=input_unit)
    log.info("identified valve: %s", fit.describe())
    return fit
