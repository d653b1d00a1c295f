"""Ramping (incipient) faults: each hypothesis with a size that changes linearly in time.

A ramp hypothesis of a kind has the size ``s(k)`` of that kind's fault (in its unit)
linear in the record's sample number ``k`` from the first diagnosed sample ``k_a`` (a
slowly growing fault began before the stretch that was flagged) to the last, ``k_b``::

    s(k) = s_a + (s_b - s_a) (k - k_a) / (k_b - k_a)

Its two parameters are the internal values (as in :data:`HYPOTHESES`) of ``s_a`` and
``s_b``; reported are the size now, ``s_b``, and the rate ``(s_b - s_a) / (k_b - k_a) dt``
per hour. The constant hypothesis is the ramp with ``s_a = s_b``: the ramp has one
parameter more, and the BIC charges it one more than the constant version in either mode
(with onsets fitted too, where its start is not fitted: a ramp must then beat a step at a
fitted onset by more than ``ln(n_eff)``).

The forward model is the constant one (:mod:`~valvewatch.diagnosis._forward`) with the
changing quantity made a function of time: an input offset is added to the input sample
by sample, a sensor bias and gain are applied to the simulated position sample by sample,
a friction ramp is the simulator's own ramped friction fault
(:class:`~valvewatch.valve.FaultSpec` with ``ramp_samples``), and a stroke time or time
constant is held constant over ``CHUNKS`` (32) chunks of a segment (at the chunk's middle
value; chunks of at least ``MIN_CHUNK``, 25, samples), each chunk continuing from the position
where the last ended. Eight chunks of an 800-sample stretch were too coarse: a stroke time
ramping 3 -> 4.5 s over 90 s left 1.2..2.5 times the healthy residual on a low-friction
valve, 32 chunks 0.93..1.01 times.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from ..valve import FaultSpec, simulate
from ._fitting import HypothesisFit
from ._forward import Segment
from ._hypotheses import HypothesisKind
from ._identify import DIFF_STEP, Z95, PhysicalFit, effective_samples

__all__ = [
    "CHUNKS",
    "MIN_CHUNK",
    "RampFit",
    "fit_ramp",
    "predict_ramp",
    "ramp_kinds",
    "ramp_rate",
    "ramp_sentence",
    "rate_unit",
]

Array = NDArray[np.float64]
#: A ramping stroke time or time constant is held constant over at most this many chunks
#: of a segment, each of at least ``MIN_CHUNK`` samples.
CHUNKS = 32
MIN_CHUNK = 25
_HOUR = 3600.0

# size (in the kind's unit) -> the kind's internal parameter
_TO_X: dict[str, Callable[[PhysicalFit, Array], Array]] = {
    "friction": lambda h, s: s / 100.0,
    "pressure_offset": lambda h, s: s / h.input_span_kpa,
    "stroke_time": lambda h, s: np.log(s),
    "time_constant": lambda h, s: np.log(s),
    "sensor_bias": lambda h, s: s / 100.0,
    "sensor_gain": lambda h, s: s,
}


class RampFit(NamedTuple):
    """A ramp hypothesis fitted to the pooled segments.

    Attributes
    ----------
    start, end : float
        Internal values of the size at the ramp's start and at the last sample.
    residual : ndarray
        Prediction minus measurement, segments concatenated.
    cov : ndarray of shape (2, 2)
        Covariance of ``(start, end)`` (inf on the diagonal when undetermined).
    samples : int
        ``k_b - k_a``, the ramp's length over the diagnosed stretch, samples.
    """

    start: float
    end: float
    residual: Array
    cov: Array
    samples: int

    def as_fit(self) -> HypothesisFit:
        """The fit as a :class:`HypothesisFit` of its size now (for the common code)."""
        return HypothesisFit(self.end, self.residual, math.sqrt(self.cov[1, 1]), 0)


def rate_unit(kind: HypothesisKind) -> str:
    """The unit of a ramp's rate: the size's unit per hour."""
    return f"{kind.unit}/h" if kind.unit != "ratio" else "1/h"


def _sizes(kind: HypothesisKind, h: PhysicalFit, xs: Array, xe: Array, k: Array, ka: int,
           kb: int) -> Array:  # fmt: skip
    """Per candidate and sample ``k``: the internal parameter of the ramp's size."""
    sa = np.array([kind.size(h, float(x)) for x in xs])[:, None]
    sb = np.array([kind.size(h, float(x)) for x in xe])[:, None]
    frac = (k[None, :] - ka) / max(kb - ka, 1)
    return _TO_X[kind.kind](h, sa + (sb - sa) * frac)


def _run(kind: HypothesisKind, h: PhysicalFit, u: Array, x: Array, y0: Array, dt: float) -> Array:
    """True stem position of each candidate over one stretch, its parameter ``x`` per sample."""
    nc, n = x.shape
    p = h.params
    if kind.kind == "pressure_offset":
        return simulate(u[None, :] + h.offset + x, p, dt=dt, y0=y0)
    ub = np.ascontiguousarray(np.broadcast_to(u + h.offset, (nc, n)))
    if kind.kind in ("sensor_bias", "sensor_gain"):
        return simulate(ub, p, dt=dt, y0=y0)
    if kind.kind == "friction":
        f = np.clip(x, 0.0, 0.999)
        slope = (f[:, -1] - f[:, 0]) / max(n - 1, 1)
        f_before = np.clip(f[:, 0] - slope, 0.0, 0.999)
        params = [replace(p, friction=float(a)) for a in f_before]
        faults = [
            [FaultSpec("friction", float(min(max(a + s * n, 0.0), 0.999)), 0, n)]
            for a, s in zip(f_before, slope, strict=True)
        ]
        return simulate(ub, params, dt=dt, faults=faults, y0=y0)
    field = "stroke_time_s" if kind.kind == "stroke_time" else "time_constant_s"
    out = np.empty((nc, n))
    yc = y0
    chunk = max(-(-n // CHUNKS), MIN_CHUNK)
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        mid = np.exp(x[:, (a + b - 1) // 2])
        params = [replace(p, **{field: float(v)}) for v in mid]
        # the chunk starts where the last ended: simulate from its last sample on
        lo = max(a - 1, 0)
        seg = simulate(ub[:, lo:b], params, dt=dt, y0=yc)
        out[:, a:b] = seg[:, a - lo :]
        yc = out[:, b - 1].copy()
    return out


def _measured(kind: HypothesisKind, yt: Array, x: Array) -> Array:
    if kind.kind == "sensor_bias":
        return yt + x
    if kind.kind == "sensor_gain":
        return x * yt
    return yt


def _start_position(kind: HypothesisKind, y: Array, x: Array) -> Array:
    """The first simulation's start: the first measured sample through bias and gain."""
    if kind.kind == "sensor_bias":
        return np.clip(y[0] - x[:, 0], 0.0, 1.0)
    if kind.kind == "sensor_gain":
        return np.clip(y[0] / x[:, 0], 0.0, 1.0)
    return np.full(x.shape[0], float(np.clip(y[0], 0.0, 1.0)))


def _rest_start(kind: HypothesisKind, h: PhysicalFit, seg: Segment, x: Array,
                dt: float) -> tuple[Array, Array]:  # fmt: skip
    """Each candidate's start on a segment (as in ``_forward``: the first measured sample,
    or while the stem stays at rest the mean of the measured positions), and the true
    position simulated from it."""
    y0 = _start_position(kind, seg.y, x)
    yt = _run(kind, h, seg.u, x, y0, dt)
    moved = yt != yt[:, :1]
    k = np.where(moved.any(axis=1), np.argmax(moved, axis=1), seg.n)
    rest = k > 1
    if not np.any(rest):
        return y0, yt
    mean = np.cumsum(seg.y)[k - 1] / k
    if kind.kind == "sensor_bias":
        est = mean - np.cumsum(x, axis=1)[np.arange(x.shape[0]), k - 1] / k
    elif kind.kind == "sensor_gain":
        est = mean / x[:, 0]
    else:
        est = mean
    y1 = np.where(rest, np.clip(est, 0.0, 1.0), y0)
    return y1, _run(kind, h, seg.u, x, y1, dt)


def _predict_segment(kind: HypothesisKind, h: PhysicalFit, seg: Segment, x: Array,
                     dt: float, start: float | None) -> Array:  # fmt: skip
    """Measured position of each candidate over a segment started from its own first sample
    (:func:`_rest_start`), or from the true position ``start`` when it is given."""
    if start is not None:
        y0 = np.full(x.shape[0], start)
        return _measured(kind, _run(kind, h, seg.u, x, y0, dt), x)
    return _measured(kind, _rest_start(kind, h, seg, x, dt)[1], x)


def _starts_of(kind: HypothesisKind, h: PhysicalFit, segs: Sequence[Segment],
               starts: Sequence[int], xs: float, xe: float, dt: float) -> list[float]:  # fmt: skip
    """One ramp's start position on every segment (:func:`_rest_start`)."""
    kb = int(starts[-1] + segs[-1].n - 1)
    out = []
    for seg, s0 in zip(segs, starts, strict=True):
        k = s0 + np.arange(seg.n, dtype=np.float64)
        x = _sizes(kind, h, np.array([xs]), np.array([xe]), k, 0, kb)
        out.append(float(_rest_start(kind, h, seg, x, dt)[0][0]))
    return out


def predict_ramp(
    kind: HypothesisKind,
    h: PhysicalFit,
    segs: Sequence[Segment],
    starts: Sequence[int],
    xs: Array,
    xe: Array,
    dt: float,
    y0: Sequence[float] | None = None,
) -> list[Array]:
    """Measured position of each ramp ``(xs[i], xe[i])`` on every segment.

    ``starts`` are the segments' first samples counted from the first segment's; the ramp
    runs from the first segment's first sample to the last sample of the last. Each
    segment is simulated from its own first measured sample, or from the true stem
    positions ``y0`` (one per segment) when they are given.
    """
    xs, xe = np.atleast_1d(xs), np.atleast_1d(xe)
    kb = int(starts[-1] + segs[-1].n - 1)
    out = []
    for i, (seg, s0) in enumerate(zip(segs, starts, strict=True)):
        k = s0 + np.arange(seg.n, dtype=np.float64)
        x = _sizes(kind, h, xs, xe, k, 0, kb)
        out.append(_predict_segment(kind, h, seg, x, dt, None if y0 is None else y0[i]))
    return out


def _rss(preds: list[Array], segs: Sequence[Segment]) -> Array:
    return np.asarray(sum(np.sum((p - s.y) ** 2, axis=1) for p, s in zip(preds, segs, strict=True)))


def _covariance(jac: Array, r: Array) -> Array:
    n = r.size
    s2 = float(r @ r) / max(n - 2, 1)
    jtj = jac.T @ jac
    if not np.all(np.isfinite(jtj)) or np.linalg.cond(jtj) > 1e12:
        return np.diag([math.inf, math.inf])
    cov: Array = np.asarray(np.linalg.inv(jtj), dtype=np.float64)
    return cov * (s2 * n / effective_samples(r))


def fit_ramp(
    kind: HypothesisKind,
    h: PhysicalFit,
    segs: Sequence[Segment],
    starts: Sequence[int],
    y_all: Array,
    dt: float,
    constant: HypothesisFit,
) -> RampFit:
    """Fit the ramp version of one hypothesis, starting from its constant fit.

    The ramp starts at the first diagnosed sample (a fault that grows slowly began before
    the stretch that was flagged). Starting points: the constant size, and ramps through it that
    depart from it by its distance from the healthy value at either
    end (a ramp from the healthy value is one of them); then bounded least squares in both
    parameters (forward-difference Jacobian, step 1e-3).
    """
    lo, hi = kind.bounds(h)
    x0 = float(constant.value)
    xh = float(_TO_X[kind.kind](h, np.array(kind.baseline(h) or 0.0)))
    d = max(abs(x0 - xh), 1e-3)
    t = np.array([-1.0, 0.0, 1.0])
    xs = np.clip(x0 - np.repeat(t, t.size) * d, lo, hi)
    xe = np.clip(x0 + np.tile(t, t.size) * d, lo, hi)
    rss = _rss(predict_ramp(kind, h, segs, starts, xs, xe, dt), segs)
    i = int(np.argmin(rss))
    a, b = float(xs[i]), float(xe[i])
    # the least squares keeps each segment's start position fixed (estimated for the best
    # starting point, then once more for the solution), which saves simulating every
    # candidate twice
    y0 = _starts_of(kind, h, segs, starts, a, b, dt)

    def batch(xs: Array, xe: Array) -> Array:
        p = predict_ramp(kind, h, segs, starts, xs, xe, dt, y0)
        return np.concatenate(p, axis=1) - y_all

    def fun(x: Array) -> Array:
        return batch(x[:1], x[1:])[0]

    def jac(x: Array) -> Array:
        # forward differences of step DIFF_STEP (towards the inside of the bounds), the
        # three predictions in one batched simulation
        st = np.where(x + DIFF_STEP <= hi, DIFF_STEP, -DIFF_STEP)
        r = batch(np.array([x[0], x[0] + st[0], x[0]]), np.array([x[1], x[1], x[1] + st[1]]))
        return np.stack([(r[1] - r[0]) / st[0], (r[2] - r[0]) / st[1]], axis=1)

    eps = 1e-9 * max(hi - lo, 1.0)
    x = np.clip([a, b], lo + eps, hi - eps)
    for _ in range(2):
        res = least_squares(fun, x, jac=jac, bounds=([lo, lo], [hi, hi]), max_nfev=30)
        x = np.clip(res.x, lo + eps, hi - eps)
        y1 = _starts_of(kind, h, segs, starts, float(x[0]), float(x[1]), dt)
        if np.allclose(y1, y0, rtol=0.0, atol=1e-9):
            break
        y0 = y1
    r = np.asarray(res.fun, dtype=np.float64)
    cov = _covariance(np.asarray(res.jac, dtype=np.float64), r)
    n_ramp = int(starts[-1] + segs[-1].n - 1)
    return RampFit(float(res.x[0]), float(res.x[1]), r, cov, n_ramp)


def ramp_rate(kind: HypothesisKind, h: PhysicalFit, fit: RampFit, dt: float) -> tuple[
        float, tuple[float, float] | None]:  # fmt: skip
    """The rate ``(s_b - s_a)`` per hour in the size's unit, and its 95 % interval (delta
    method on the covariance of the two parameters; None when the record does not
    determine the two ends)."""
    hours = max(fit.samples, 1) * dt / _HOUR
    sa, sb = kind.size(h, fit.start), kind.size(h, fit.end)
    rate = (sb - sa) / hours
    step = 1e-6

    def deriv(x: float) -> float:
        return (kind.size(h, x + step) - kind.size(h, x - step)) / (2 * step)

    g = np.array([-deriv(fit.start), deriv(fit.end)]) / hours
    if not np.all(np.isfinite(fit.cov)):
        return rate, None
    half = Z95 * math.sqrt(max(float(g @ fit.cov @ g), 0.0))
    return rate, (rate - half, rate + half)


_WORDS: dict[str, Callable[[float, float], str]] = {
    "friction": lambda s, r: (
        f"friction {'rising' if r >= 0 else 'falling'}, now about {s:.1f} % of stroke "
        f"({r:+.3g} %/h)"
    ),
    "pressure_offset": lambda s, r: (
        f"input pressure offset drifting, now about {s:+.1f} kPa ({r:+.3g} kPa/h; I/P "
        "converter calibration, spring or air line)"
    ),
    "stroke_time": lambda s, r: (
        f"stroke time {'rising' if r >= 0 else 'falling'}, now about {s:.3g} s "
        f"({r:+.3g} s/h; air supply pressure or air line)"
    ),
    "time_constant": lambda s, r: (
        f"time constant {'rising' if r >= 0 else 'falling'}, now about {s:.3g} s ({r:+.3g} s/h)"
    ),
    "sensor_bias": lambda s, r: (
        f"position sensor drifting, now reads about {abs(s):.1f} % of stroke "
        f"{'high' if s >= 0 else 'low'} ({r:+.3g} %/h; transmitter bias)"
    ),
    "sensor_gain": lambda s, r: f"position sensor gain drifting, now about {s:.3f} ({r:+.3g} /h)",
}


def ramp_sentence(kind: HypothesisKind, size: float, rate: float) -> str:
    """The ramp in words: ``'friction rising, now about 8.1 % of stroke (+2.3 %/h)'``."""
    return _WORDS[kind.kind](size, rate)


def ramp_kinds() -> tuple[str, ...]:
    """The hypothesis kinds that have a ramp version."""
    return tuple(_TO_X)
