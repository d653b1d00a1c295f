"""The DAMADICS benchmark's performance indices (Benchmark Definition v1.0, Appendix II).

Every index is a pure function of a binary decision signal sampled on a time axis, the
benchmark's time zones and, for the sensitivities, the fault strength on the same axis.

Time zones (Benchmark Definition, Step I and Table 1): the *set-up zone* ``[0, t_on)`` is
ignored; the *benchmark zone* ``[t_on, t_hor]`` holds the fault-free part ``[t_on,
t_from)`` and the faulty part ``[t_from, t_hor]``, with ``t_hor = t_from + t_fd + t_ov``
(``t_fd`` the fault's development time, ``t_ov`` 600 s); after ``t_hor`` is out of interest.

Detection indices, for the detection decision DD:

* detection time ``t_dt``: from ``t_from`` to the moment of the *last leading edge* of DD;
* false detection rate ``r_fd = sum_i t_fd,i / (t_from - t_on)``, the ``t_fd,i`` being
  the periods of high DD between ``t_on`` and ``t_from``;
* true detection rate ``r_td = sum_i t_td,i / (t_hor - t_from)``, the periods of high DD
  between ``t_from`` and ``t_hor``;
* detection sensitivity ``f_sd``: the fault strength at the last leading edge of DD.

The isolation indices ``t_it``, ``r_fi``, ``r_ti``, ``f_si`` are the same functions of the
primary isolation decision PID; the mismatch isolation rate is ``r_mi = int_{t_on}^{t_hor}
CID dt / (t_hor - t_on)`` for the complementary isolation decision CID (a count, 0..N-2).
PID, CID and the fault-free isolation decision FFID follow from an isolation decision (a set
of elementary diagnoses per sample, Appendix I) by :func:`isolation_signals`; the
diagnosis accuracies ``1 / L`` by :func:`diagnosis_accuracy`.

How a sampled signal is read
----------------------------
Sample ``k`` holds its value over ``[t_k, t_k + dt)`` (the zero-order hold of a SCADA
record; ``dt`` the sample time, uniform). A period of high DD counts with its overlap with
a zone, so on a whole-second axis ``r_fd`` is the fraction of the samples ``t_on <= t_k <
t_from`` at which DD is high. A *leading edge* is a sample at which DD is high and the
sample before it low; the first sample of the benchmark zone counts as a leading edge when
DD is already high there (whatever happened in the ignored set-up zone). Only edges up to
``t_hor`` count. The definition's detection time runs from ``t_from``: when the last
leading edge is before ``t_from`` (DD went high on the fault-free data and never fell),
there is no detection of the fault, and ``t_dt`` and ``f_sd`` are None. ``detected`` asks
more: a leading edge at or after ``t_from`` *and* DD high at the end of the zone (the
permanent true detection at which the definition's diagnosis accuracy is taken).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..._errors import ParameterError, check_param

__all__ = [
    "T_FROM_S",
    "T_ON_S",
    "T_OV_S",
    "DetectionIndices",
    "IsolationIndices",
    "TimeZones",
    "detection_indices",
    "diagnosis_accuracy",
    "high_time",
    "isolation_indices",
    "isolation_signals",
    "last_leading_edge",
    "mismatch_isolation_rate",
]

#: End of the set-up zone, s (Benchmark Definition Table 1).
T_ON_S = 300.0
#: Fault start, s.
T_FROM_S = 900.0
#: Period after the fault reaches its maximum strength, s.
T_OV_S = 600.0


def _finite(x: object) -> bool:
    ok = isinstance(x, int | float | np.floating) and not isinstance(x, bool)
    return ok and math.isfinite(x)  # type: ignore[arg-type]


@dataclass(frozen=True)
class TimeZones:
    """The time zones of one Step I scenario, s.

    Parameters
    ----------
    t_on : float
        End of the set-up zone (300 s).
    t_from : float
        Fault start (900 s).
    t_hor : float
        Horizon, the end of the benchmark zone (``t_from + t_fd + t_ov``).
    """

    t_on: float = T_ON_S
    t_from: float = T_FROM_S
    t_hor: float = T_FROM_S + T_OV_S

    def __post_init__(self) -> None:
        for name in ("t_on", "t_from", "t_hor"):
            v = getattr(self, name)
            check_param("TimeZones", name, _finite(v) and v >= 0, "a finite time >= 0 s", v)
        check_param(
            "TimeZones", "t_from", self.t_from > self.t_on, f"after t_on ({self.t_on})", self.t_from
        )
        check_param(
            "TimeZones",
            "t_hor",
            self.t_hor > self.t_from,
            f"after t_from ({self.t_from})",
            self.t_hor,
        )

    @classmethod
    def for_development(cls, t_fd: float, *, t_ov: float = T_OV_S) -> TimeZones:
        """Zones of a scenario whose fault develops over ``t_fd`` s (0 for abrupt).

        ``t_hor = t_from + t_fd + t_ov``.

        Examples
        --------
        >>> TimeZones.for_development(0.0).t_hor, TimeZones.for_development(900.0).t_hor
        (1500.0, 2400.0)
        """
        ok = _finite(t_fd) and t_fd >= 0
        check_param("TimeZones.for_development", "t_fd", ok, "a time >= 0 s", t_fd)
        ok = _finite(t_ov) and t_ov > 0
        check_param("TimeZones.for_development", "t_ov", ok, "a time > 0 s", t_ov)
        return cls(T_ON_S, T_FROM_S, T_FROM_S + float(t_fd) + float(t_ov))

    def to_dict(self) -> dict[str, float]:
        """``{"t_on": ., "t_from": ., "t_hor": .}``, s."""
        return {"t_on": self.t_on, "t_from": self.t_from, "t_hor": self.t_hor}


def _axis(
    decision: ArrayLike, time_s: ArrayLike, name: str
) -> tuple[NDArray[np.bool_], NDArray[np.float64], float]:
    d = np.asarray(decision)
    t = np.asarray(time_s, dtype=np.float64)
    if d.ndim != 1 or d.size < 2:
        raise ParameterError(
            f"The '{name}' argument must be a 1-D signal of at least 2 samples. "
            f"Got shape {d.shape}."
        )
    if t.shape != d.shape:
        raise ParameterError(
            f"The 'time_s' argument must have the shape of '{name}' {d.shape}. Got {t.shape}."
        )
    if not np.all(np.isfinite(t)):
        raise ParameterError("The 'time_s' argument contains NaN or infinite values.")
    steps = np.diff(t)
    dt = float(steps[0])
    if not (dt > 0 and np.allclose(steps, dt, rtol=1e-6, atol=1e-9 * max(1.0, dt))):
        raise ParameterError("The 'time_s' argument must be uniformly increasing.")
    if d.dtype != np.bool_:
        if not np.all(np.isin(d, (0, 1))):
            raise ParameterError(f"The '{name}' argument must be binary (bool, or 0 and 1).")
        d = d.astype(bool)
    return d, t, dt


def high_time(decision: ArrayLike, time_s: ArrayLike, start_s: float, stop_s: float) -> float:
    """Total time, s, during which ``decision`` is high inside ``[start_s, stop_s]``.

    Sample ``k`` holds its value over ``[t_k, t_k + dt)``.

    Examples
    --------
    >>> high_time([0, 1, 1, 0, 1], [0, 1, 2, 3, 4], 1.5, 4.5)  # 0.5 + 1 + 0.5
    2.0
    """
    d, t, dt = _axis(decision, time_s, "decision")
    lo = np.clip(t, start_s, stop_s)
    hi = np.clip(t + dt, start_s, stop_s)
    return float(np.sum((hi - lo)[d]))


def last_leading_edge(decision: ArrayLike, time_s: ArrayLike, zones: TimeZones) -> float | None:
    """Time, s, of the last leading edge of ``decision`` in the benchmark zone, or None.

    A leading edge is a high sample whose predecessor is low; a high first sample of the
    benchmark zone (at or after ``t_on``) counts as one. Edges after ``t_hor`` do not count.

    Examples
    --------
    >>> last_leading_edge([0, 1, 0, 1, 1], [0, 1, 2, 3, 4], TimeZones(0.5, 1.5, 10.0))
    3.0
    """
    d, t, _ = _axis(decision, time_s, "decision")
    zone = (t >= zones.t_on) & (t <= zones.t_hor)
    if not np.any(zone):
        return None
    idx = np.flatnonzero(zone)
    dz = d[idx]
    prev = np.concatenate(([False], dz[:-1]))
    edges = idx[dz & ~prev]
    return float(t[edges[-1]]) if edges.size else None


@dataclass(frozen=True)
class DetectionIndices:
    """The detection indices of one scenario (see the module docs).

    Attributes
    ----------
    t_dt : float or None
        Detection time, s, from ``t_from`` to the last leading edge of DD; None when
        there is no leading edge at or after ``t_from``.
    r_fd : float
        False detection rate, 0..1.
    r_td : float
        True detection rate, 0..1.
    f_sd : float or None
        Fault strength at the last leading edge (None with ``t_dt``).
    detected : bool
        A leading edge at or after ``t_from`` and DD high at the end of the zone.
    zones : TimeZones
        The zones the indices were computed for.
    """

    t_dt: float | None
    r_fd: float
    r_td: float
    f_sd: float | None
    detected: bool
    zones: TimeZones

    def to_dict(self) -> dict[str, Any]:
        """``{"t_dt", "r_fd", "r_td", "f_sd", "detected"}`` (times in s)."""
        return {
            "t_dt": self.t_dt,
            "r_fd": self.r_fd,
            "r_td": self.r_td,
            "f_sd": self.f_sd,
            "detected": self.detected,
        }


def _strength_at(strength: ArrayLike | None, t: NDArray[np.float64], when: float) -> float | None:
    if strength is None:
        return None
    s = np.asarray(strength, dtype=np.float64)
    if s.shape != t.shape:
        raise ParameterError(
            f"The 'strength' argument must have the shape of the decision {t.shape}. Got {s.shape}."
        )
    k = int(np.argmin(np.abs(t - when)))
    return float(abs(s[k]))


def detection_indices(
    decision: ArrayLike,
    time_s: ArrayLike,
    zones: TimeZones,
    strength: ArrayLike | None = None,
) -> DetectionIndices:
    """The detection indices t_dt, r_fd, r_td, f_sd of one scenario.

    Parameters
    ----------
    decision : array_like of bool, shape (n_samples,)
        Detection decision DD (True: faulty), sample ``k`` over ``[t_k, t_k + dt)``.
    time_s : array_like of shape (n_samples,)
        Uniform sample times, s.
    zones : TimeZones
        The scenario's time zones.
    strength : array_like of shape (n_samples,), optional
        Fault strength ``fs(t)`` on the same axis (its magnitude is used), for ``f_sd``.

    Returns
    -------
    DetectionIndices

    Examples
    --------
    >>> t = [float(k) for k in range(20)]
    >>> dd = [k >= 12 for k in range(20)]
    >>> r = detection_indices(dd, t, TimeZones(4.0, 10.0, 19.0))
    >>> r.t_dt, r.r_fd, round(r.r_td, 3), r.detected
    (2.0, 0.0, 0.778, True)
    """
    d, t, _ = _axis(decision, time_s, "decision")
    r_fd = high_time(d, t, zones.t_on, zones.t_from) / (zones.t_from - zones.t_on)
    r_td = high_time(d, t, zones.t_from, zones.t_hor) / (zones.t_hor - zones.t_from)
    edge = last_leading_edge(d, t, zones)
    in_zone = np.flatnonzero(t <= zones.t_hor)
    high_at_end = bool(in_zone.size and d[in_zone[-1]])
    if edge is None or edge < zones.t_from:
        if strength is not None:
            _strength_at(strength, t, 0.0)  # checks its shape
        return DetectionIndices(None, r_fd, r_td, None, False, zones)
    f_sd = _strength_at(strength, t, edge)
    return DetectionIndices(edge - zones.t_from, r_fd, r_td, f_sd, high_at_end, zones)


@dataclass(frozen=True)
class IsolationIndices:
    """The isolation indices of one scenario (Appendix II, Figure 4).

    Attributes
    ----------
    t_it : float or None
        Isolation time, s: from ``t_from`` to the last leading edge of PID.
    r_fi : float
        False isolation rate: high PID between ``t_on`` and ``t_from``.
    r_ti : float
        True isolation rate: high PID between ``t_from`` and ``t_hor``.
    r_mi : float or None
        Mismatch isolation rate, the mean of CID over ``[t_on, t_hor]`` (None without CID).
    f_si : float or None
        Fault strength at the last leading edge of PID.
    zones : TimeZones
    """

    t_it: float | None
    r_fi: float
    r_ti: float
    r_mi: float | None
    f_si: float | None
    zones: TimeZones

    def to_dict(self) -> dict[str, Any]:
        """``{"t_it", "r_fi", "r_ti", "r_mi", "f_si"}`` (times in s)."""
        return {
            "t_it": self.t_it,
            "r_fi": self.r_fi,
            "r_ti": self.r_ti,
            "r_mi": self.r_mi,
            "f_si": self.f_si,
        }


def mismatch_isolation_rate(cid: ArrayLike, time_s: ArrayLike, zones: TimeZones) -> float:
    """``r_mi = int_{t_on}^{t_hor} CID dt / (t_hor - t_on)``.

    Parameters
    ----------
    cid : array_like of shape (n_samples,)
        Complementary isolation decision: the number of elementary diagnoses other than
        the primary one and DGN0 pointed at (integers >= 0), held over each sample.
    time_s : array_like of shape (n_samples,)
        Uniform sample times, s.
    zones : TimeZones

    Examples
    --------
    >>> mismatch_isolation_rate([0, 2, 2, 0], [0, 1, 2, 3], TimeZones(0.0, 1.0, 4.0))
    1.0
    """
    c = np.asarray(cid, dtype=np.float64)
    t = np.asarray(time_s, dtype=np.float64)
    _, t, dt = _axis(np.zeros(t.shape, dtype=bool), t, "cid")
    if c.shape != t.shape:
        raise ParameterError(
            f"The 'cid' argument must have the shape of 'time_s' {t.shape}. Got {c.shape}."
        )
    if not (np.all(np.isfinite(c)) and np.all(c >= 0)):
        raise ParameterError("The 'cid' argument must hold counts >= 0.")
    lo = np.clip(t, zones.t_on, zones.t_hor)
    hi = np.clip(t + dt, zones.t_on, zones.t_hor)
    return float(np.sum((hi - lo) * c) / (zones.t_hor - zones.t_on))


def isolation_indices(
    pid: ArrayLike,
    time_s: ArrayLike,
    zones: TimeZones,
    strength: ArrayLike | None = None,
    cid: ArrayLike | None = None,
) -> IsolationIndices:
    """The isolation indices t_it, r_fi, r_ti, r_mi, f_si of one scenario.

    The first four of them are the detection indices of the primary isolation decision
    PID (:func:`detection_indices`); ``r_mi`` is :func:`mismatch_isolation_rate` of CID.

    Parameters
    ----------
    pid : array_like of bool, shape (n_samples,)
        Primary isolation decision.
    time_s : array_like of shape (n_samples,)
        Uniform sample times, s.
    zones : TimeZones
    strength : array_like, optional
        Fault strength on the same axis, for ``f_si``.
    cid : array_like, optional
        Complementary isolation decision, for ``r_mi``.

    Returns
    -------
    IsolationIndices
    """
    d = detection_indices(pid, time_s, zones, strength)
    r_mi = None if cid is None else mismatch_isolation_rate(cid, time_s, zones)
    return IsolationIndices(d.t_dt, d.r_fd, d.r_td, r_mi, d.f_sd, zones)


def isolation_signals(
    decision: ArrayLike, primary: int, n_diagnoses: int | None = None
) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.bool_]]:
    """PID, CID and FFID of an isolation decision (Benchmark Definition, Appendix I).

    The elementary diagnoses are numbered ``0 .. N-1``, 0 being DGN0 (the fault-free
    state and the undetectable faults). The isolation decision ID at each sample is the
    set of elementary diagnoses it points at; PID is high when the set holds the primary
    diagnosis (the one holding the simulated fault), CID counts the others except DGN0
    (0..N-2), and FFID is high when the set holds DGN0.

    Parameters
    ----------
    decision : array_like of int, shape (n_samples,), or of bool, shape (n_samples, N)
        One elementary diagnosis per sample, or the set (a row of flags) per sample.
    primary : int
        Index of the primary diagnosis (0 when the simulated fault is in DGN0).
    n_diagnoses : int, optional
        N, for an integer decision (default: one more than its largest value).

    Returns
    -------
    pid : ndarray of bool
    cid : ndarray of int
    ffid : ndarray of bool

    Examples
    --------
    >>> pid, cid, ffid = isolation_signals([0, 2, 1, 1], primary=1, n_diagnoses=3)
    >>> pid.astype(int).tolist(), cid.tolist(), ffid.astype(int).tolist()
    ([0, 0, 1, 1], [0, 1, 0, 0], [1, 0, 0, 0])
    """
    d = np.asarray(decision)
    if d.ndim == 1:
        if d.size == 0 or not np.issubdtype(d.dtype, np.integer) or np.any(d < 0):
            raise ParameterError(
                "An integer 'decision' must hold one elementary diagnosis (>= 0) per sample."
            )
        n = int(d.max()) + 1 if n_diagnoses is None else int(n_diagnoses)
        if int(d.max()) >= n:
            raise ParameterError(
                f"The 'decision' points at diagnosis {int(d.max())}; there are {n}."
            )
        flags = np.zeros((d.size, n), dtype=bool)
        flags[np.arange(d.size), d] = True
    elif d.ndim == 2 and d.dtype == np.bool_:
        flags = d
        n = d.shape[1]
    else:
        raise ParameterError(
            "The 'decision' argument must be 1-D of ints or 2-D of bools "
            f"(n_samples, N). Got shape {d.shape}, dtype {d.dtype}."
        )
    check_param("isolation_signals", "primary", isinstance(primary, int | np.integer)
                and 0 <= primary < n, f"an elementary diagnosis 0..{n - 1}", primary)  # fmt: skip
    pid = flags[:, primary].copy()
    others = flags[:, 1:].sum(axis=1, dtype=np.int64)
    cid = others - (flags[:, primary].astype(np.int64) if primary != 0 else 0)
    return pid, cid, flags[:, 0].copy()


def diagnosis_accuracy(sizes: ArrayLike) -> tuple[NDArray[np.float64], float]:
    """Theoretical diagnosis accuracies ``1 / L_i`` and their mean ``dacc_tm``.

    Parameters
    ----------
    sizes : array_like of int
        ``L_i``, the number of faults in each elementary diagnosis ``0 .. N-1``; for DGN0
        the fault-free state OK counts as one.

    Examples
    --------
    >>> acc, mean = diagnosis_accuracy([3, 1, 2, 1])
    >>> [round(float(a), 3) for a in acc], round(mean, 3)
    ([0.333, 1.0, 0.5, 1.0], 0.708)
    """
    s = np.asarray(sizes, dtype=np.float64)
    if s.ndim != 1 or s.size == 0 or np.any(s < 1) or np.any(s != np.round(s)):
        raise ParameterError("The 'sizes' argument must hold whole numbers >= 1.")
    acc = 1.0 / s
    return acc, float(acc.mean())
