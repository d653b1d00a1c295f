"""Public simulation of the DAMADICS actuator: inputs, faults, noise and the response object."""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..._errors import ParameterError
from ..._rng import RngLike, as_generator
from ..._validation import Interval, Options, check, require
from . import _model as mdl
from ._faults import DAMADICS_FAULTS, ActuatorFault, fault_signal
from ._params import ActuatorParams, get_actuator

__all__ = ["NOISE_STD", "ActuatorResponse", "simulate_actuator"]

logger = logging.getLogger(__name__)

#: Standard deviation of DABLib's band-limited white measurement noise (covariance
#: 0.0025 * 2e-6 at a 0.0025 s sample time), in units of the normalised measurement.
NOISE_STD = math.sqrt(0.0025 * 2 / 1e6 / 0.0025)
#: Amplitude of the 50 Hz mains disturbance added to every measurement (normalised).
HUM_AMPLITUDE = 0.0025

_ActuatorArg = str | ActuatorParams
_FaultsArg = Sequence[ActuatorFault] | Sequence[Sequence[ActuatorFault]]


@dataclass(frozen=True)
class ActuatorResponse:
    """The DAMADICS actuator's response on its sample-time axis.

    Arrays are ``(n_samples,)`` for one actuator and ``(n_actuators, n_samples)`` for a batch;
    sample ``k`` is at ``time_s[k]``. Physical signals first, then the measured ones: each
    normalised 0..1 over its transducer range and disturbed by DABLib's noise (when enabled),
    as the ``Act`` / ``ExtAct`` blocks output them.

    Attributes
    ----------
    time_s : ndarray of shape (n_samples,)
        Sample times, s.
    cv : ndarray
        Controller output driving the actuator, fraction 0..1 (as given, undisturbed).
    x : ndarray
        Stem position, fraction of the stroke (0 open, 1 closed).
    flow_t_per_h : ndarray
        Flow through the valve and the bypass, t/h.
    ps_pa : ndarray
        Servomotor chamber pressure, Pa (gauge).
    ep : ndarray
        Positioner controller output driving the E/P transducer (DABLib's CVI), -1..1.
    pz_pa : ndarray
        Positioner supply pressure (after fault f16), Pa.
    p1_pa, p2_pa : ndarray
        Valve inlet and outlet pressures entering the model (after fault f17), Pa.
    t1_degc : ndarray
        Medium temperature entering the model (after fault f7), degC.
    x_meas, flow_meas, p1_meas, p2_meas, t1_meas : ndarray
        DABLib's X', F', P1', P2', T1': normalised 0..1 by the stroke, the flow, pressure and
        temperature ranges of the actuator's transducers; X' carries sensor fault f13 and F'
        fault f19.
    ps_meas, pz_meas, ep_meas : ndarray
        ExtAct's Ps' (with fault f14), Pz' (both over ``chamber_range_pa``) and CVI'
        (``(ep + 1) / 2``).
    dt : float
        Sample time, s.
    actuators : tuple of ActuatorParams
        The actuator of each row.
    faults : tuple of tuples of ActuatorFault
        The faults of each row.
    noise : bool
        Whether the measured signals (and CV at the actuator's input) were disturbed.
    """

    time_s: NDArray[np.float64]
    cv: NDArray[np.float64]
    x: NDArray[np.float64]
    flow_t_per_h: NDArray[np.float64]
    ps_pa: NDArray[np.float64]
    ep: NDArray[np.float64]
    pz_pa: NDArray[np.float64]
    p1_pa: NDArray[np.float64]
    p2_pa: NDArray[np.float64]
    t1_degc: NDArray[np.float64]
    x_meas: NDArray[np.float64]
    flow_meas: NDArray[np.float64]
    p1_meas: NDArray[np.float64]
    p2_meas: NDArray[np.float64]
    t1_meas: NDArray[np.float64]
    ps_meas: NDArray[np.float64]
    pz_meas: NDArray[np.float64]
    ep_meas: NDArray[np.float64]
    dt: float
    actuators: tuple[ActuatorParams, ...]
    faults: tuple[tuple[ActuatorFault, ...], ...]
    noise: bool

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time_s.size)

    def fault_strength(self, kind: str) -> NDArray[np.float64]:
        """Strength ``fs(t)`` of fault ``kind`` on the time axis (zeros where absent)."""
        rows = []
        for group in self.faults:
            s = np.zeros(self.time_s.size)
            for fl in group:
                if fl.kind == kind:
                    s = fl.strength_at(self.time_s)
            rows.append(s)
        arr = np.array(rows)
        return arr[0] if self.x.ndim == 1 else arr


_POSITIVE = Interval(float, 0, None, "neither")


def _positive(name: str, v: object) -> float:
    require(_POSITIVE.holds(v), name, "a positive number of seconds", v)
    return float(v)  # type: ignore[arg-type]


def _signal(name: str, v: ArrayLike, unit: str) -> NDArray[np.float64]:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(parameter=name, expected=f"numbers in {unit}", given=v) from None
    require(
        a.ndim <= 2,
        name,
        "a scalar, (n_samples,) or (n_actuators, n_samples)",
        v,
        shown=f"shape {a.shape}",
    )
    bad = int(a.size - np.count_nonzero(np.isfinite(a)))
    require(
        bad == 0,
        name,
        f"finite numbers in {unit}",
        v,
        shown=f"{bad} NaN or infinite value{'s' if bad > 1 else ''}",
    )
    return a


def _per_row_faults(faults: _FaultsArg, nv: int) -> list[tuple[ActuatorFault, ...]]:
    """The faults of each of the ``nv`` rows: one list for all rows, or one list per row."""
    flist: list[object] = list(faults)
    groups: list[tuple[object, ...]]
    if not flist or all(isinstance(f, ActuatorFault) for f in flist):
        groups = [tuple(flist)] * nv
    else:
        require(
            len(flist) == nv,
            "faults",
            f"a list of ActuatorFault for every actuator, or one list per actuator ({nv})",
            faults,
            shown=f"{len(flist)} lists",
        )
        groups = [tuple(g) if isinstance(g, Sequence) else (g,) for g in flist]
    checked: list[tuple[ActuatorFault, ...]] = []
    for i, g in enumerate(groups):
        items = [f for f in g if isinstance(f, ActuatorFault)]
        bad = [type(f).__name__ for f in g if not isinstance(f, ActuatorFault)]
        require(
            not bad,
            "faults",
            "ActuatorFault values",
            faults,
            shown=f"a {bad[0] if bad else ''}",
        )
        kinds = [f.kind for f in items]
        require(
            len(set(kinds)) == len(kinds),
            "faults",
            "no two faults of the same kind on one actuator",
            faults,
            shown=f"actuator {i} with the kinds {kinds}",
        )
        checked.append(tuple(items))
    return checked


_FaultArrays = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                     NDArray[np.float64]]  # fmt: skip


def _fault_arrays(groups: list[tuple[ActuatorFault, ...]]) -> _FaultArrays:
    """Encode each row's faults for the kernel: (n_actuators, n_faults) arrays of the fault
    elements, one column per row of the fault table.

    The signed strength ``fd * fs`` (0 where a fault is absent), the start time (s), the
    development time (s, 0 for an abrupt fault) and the stop time (s, ``inf`` for never).
    """
    nv, nf = len(groups), len(DAMADICS_FAULTS)
    val = np.zeros((nv, nf))
    start = np.zeros((nv, nf))
    ramp = np.zeros((nv, nf))
    stop = np.full((nv, nf), np.inf)
    for i, g in enumerate(groups):
        for fl in g:
            j = fl.index - 1
            val[i, j] = fl.effective_direction * fl.strength
            start[i, j] = fl.start_s
            ramp[i, j] = fl.effective_ramp_s
            stop[i, j] = fl.stop_s
    return val, start, ramp, stop


def _timing(
    dt: float, internal_dt: float, interpolation: str, settle_s: float
) -> tuple[float, int]:
    """Check the timing arguments; the output sample time (s) and internal steps per sample."""
    dt = _positive("dt", dt)
    h = _positive("internal_dt", internal_dt)
    sub = round(dt / h)
    ok = sub >= 1 and abs(sub * h - dt) <= 1e-9 * dt
    require(ok, "dt", f"an integer multiple of internal_dt ({h:g} s)", dt)
    check(None, "interpolation", interpolation, Options(("hold", "linear")))
    ok = Interval(float, 0, None).holds(settle_s)
    require(ok, "settle_s", "a non-negative number of seconds", settle_s)
    return dt, sub


def _inputs(
    cv: ArrayLike, p1: ArrayLike, p2: ArrayLike, t1: ArrayLike
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]], bool]:
    """Check the input signals and broadcast them to (n_actuators, n_samples).

    Returns CV, the list ``[p1, p2, t1]`` (C-contiguous) and whether ``cv`` was one actuator.
    """
    cva = _signal("cv", cv, "fraction 0..1")
    require(
        cva.ndim > 0 and cva.shape[-1] > 0,
        "cv",
        "an array of shape (n_samples,) or (n_actuators, n_samples) with at least one sample",
        cv,
        shown=f"shape {cva.shape}",
    )
    single = cva.ndim == 1
    cv2 = cva.reshape(1, -1) if single else cva
    nv, n = cv2.shape
    ins = []
    for name, v, unit in (("p1", p1, "Pa"), ("p2", p2, "Pa"), ("t1", t1, "degC")):
        a = _signal(name, v, unit)
        try:
            ins.append(np.ascontiguousarray(np.broadcast_to(a, (nv, n)), dtype=np.float64))
        except ValueError:
            raise ParameterError(
                parameter=name,
                expected=f"a scalar or an array of the shape of 'cv' {cva.shape}",
                given=v,
                shown=f"shape {a.shape}",
            ) from None
    return cv2, ins, single


def _actuators(actuator: _ActuatorArg | Sequence[_ActuatorArg], nv: int) -> list[ActuatorParams]:
    """The actuator of each of the ``nv`` rows."""
    if isinstance(actuator, str | ActuatorParams):
        return [get_actuator(actuator)] * nv
    acts = [get_actuator(a) for a in actuator]
    require(
        len(acts) == nv,
        "actuator",
        f"one actuator or one per row ({nv})",
        actuator,
        shown=f"{len(acts)} actuators",
    )
    return acts


def _integrate(
    acts: list[ActuatorParams], signals: list[NDArray[np.float64]],
    groups: list[tuple[ActuatorFault, ...]], dt: float, sub: int, linear: bool,
    noise: bool, gen: np.random.Generator, settle_s: float,
) -> NDArray[np.float64]:  # fmt: skip
    """Run the kernel: settle on the first inputs, then the record in chunks of CV noise.

    ``signals`` are CV, P1, P2 and T1, each (n_actuators, n_samples); returns the kernel's
    outputs, (n_actuators, N_OUT, n_samples).
    """
    nv, n = signals[0].shape
    prm = np.array([mdl.pack_params(a) for a in acts])
    state = np.array([mdl.initial_state(a) for a in acts])
    # The kernel reads one sample past the last for linear interpolation.
    cvp, p1p, p2p, t1p = (np.concatenate([a, a[:, -1:]], axis=1) for a in signals)
    empty_noise = np.zeros((nv, 0))
    n_settle = math.ceil(settle_s / dt) if settle_s > 0 else 0
    if n_settle:
        c, q1, q2, q3 = (np.repeat(a[:, :1], n_settle + 1, axis=1) for a in (cvp, p1p, p2p, t1p))
        scratch = np.empty((nv, mdl.N_OUT, n_settle))
        z0, z1, z2, z3 = _fault_arrays([()] * nv)
        mdl.run(prm, c, q1, q2, q3, False, empty_noise, z0, z1, z2, z3, -n_settle * dt, dt, sub,
                state, scratch)  # fmt: skip
    fa = _fault_arrays(groups)
    out = np.empty((nv, mdl.N_OUT, n))
    chunk = max(1, min(n, 2_000_000 // max(1, nv * sub))) if noise else n
    for k0 in range(0, n, chunk):
        k1 = min(n, k0 + chunk)
        cvn = gen.normal(0.0, NOISE_STD, size=(nv, (k1 - k0) * sub)) if noise else empty_noise
        buf = np.empty((nv, mdl.N_OUT, k1 - k0))
        c, q1, q2, q3 = (np.ascontiguousarray(a[:, k0 : k1 + 1]) for a in (cvp, p1p, p2p, t1p))
        mdl.run(prm, c, q1, q2, q3, linear, cvn, fa[0], fa[1], fa[2], fa[3], k0 * dt, dt, sub,
                state, buf)  # fmt: skip
        out[:, :, k0:k1] = buf
    return out


def _measurements(
    out: NDArray[np.float64], acts: list[ActuatorParams],
    groups: list[tuple[ActuatorFault, ...]], time: NDArray[np.float64], noise: bool,
    gen: np.random.Generator,
) -> dict[str, NDArray[np.float64]]:  # fmt: skip
    """The measured signals, normalised over their transducer ranges, with f14, f19 and noise."""
    nv, n = out.shape[0], out.shape[2]

    def col(attr: str) -> NDArray[np.float64]:
        return np.array([getattr(a, attr) for a in acts])[:, None]

    def sensor(v: NDArray[np.float64], kind: str | None = None) -> NDArray[np.float64]:
        m = np.clip(v, 0.0, 1.0)
        if kind is not None:
            for i, g in enumerate(groups):
                for fl in g:
                    if fl.kind == kind:
                        m[i] = np.clip(m[i] * (1.0 - fault_signal(fl, time)), 0.0, 1.0)
        return m

    chamber = col("chamber_range_pa")
    meas = {
        "x_meas": sensor(out[:, mdl.O_XM]),
        "flow_meas": sensor(out[:, mdl.O_F] / col("flow_range_t_per_h"), "f19"),
        "p1_meas": sensor(out[:, mdl.O_P1] / col("pressure_range_pa")),
        "p2_meas": sensor(out[:, mdl.O_P2] / col("pressure_range_pa")),
        "t1_meas": sensor(out[:, mdl.O_T1] / col("temperature_range_degc")),
        "ps_meas": sensor(out[:, mdl.O_PS] / chamber, "f14"),
        "pz_meas": sensor(out[:, mdl.O_PZ] / chamber),
        "ep_meas": sensor(0.5 * (out[:, mdl.O_CVI] + 1.0)),
    }
    if noise:
        hum = HUM_AMPLITUDE * np.sin(2 * np.pi * 50.0 * time)
        for key in meas:
            meas[key] = np.clip(
                meas[key] + hum + gen.normal(0.0, NOISE_STD, size=(nv, n)), 0.0, 1.0
            )
    return meas


def _response(
    time: NDArray[np.float64], cv: NDArray[np.float64], out: NDArray[np.float64],
    meas: dict[str, NDArray[np.float64]], single: bool, dt: float,
    acts: list[ActuatorParams], groups: list[tuple[ActuatorFault, ...]], noise: bool,
) -> ActuatorResponse:  # fmt: skip
    """Assemble the response: the kernel's physical outputs and the measured signals.

    Rows are (n_actuators, n_samples) arrays; with ``single`` each becomes (n_samples,).
    """

    def shape(a: NDArray[np.float64]) -> NDArray[np.float64]:
        a = np.ascontiguousarray(a)
        return a[0] if single else a

    return ActuatorResponse(
        time_s=time,
        cv=shape(cv.copy()),
        x=shape(out[:, mdl.O_X]),
        flow_t_per_h=shape(out[:, mdl.O_F]),
        ps_pa=shape(out[:, mdl.O_PS]),
        ep=shape(out[:, mdl.O_CVI]),
        pz_pa=shape(out[:, mdl.O_PZ]),
        p1_pa=shape(out[:, mdl.O_P1]),
        p2_pa=shape(out[:, mdl.O_P2]),
        t1_degc=shape(out[:, mdl.O_T1]),
        **{k: shape(v) for k, v in meas.items()},
        dt=dt,
        actuators=tuple(acts),
        faults=tuple(groups),
        noise=bool(noise),
    )


def simulate_actuator(
    cv: ArrayLike,
    p1: ArrayLike,
    p2: ArrayLike,
    t1: ArrayLike,
    *,
    actuator: _ActuatorArg | Sequence[_ActuatorArg] = "A3",
    faults: _FaultsArg = (),
    dt: float = 1.0,
    internal_dt: float = 0.0025,
    noise: bool = True,
    rng: RngLike = None,
    interpolation: Literal["hold", "linear"] = "hold",
    settle_s: float = 300.0,
) -> ActuatorResponse:
    """Simulate the DAMADICS actuator (DABLib ``Act``/``ExtAct``) for one or many valves.

    Parameters
    ----------
    cv : array_like of shape (n_samples,) or (n_actuators, n_samples)
        Controller output, fraction 0..1 (1 closes the fail-open valve).
    p1, p2 : array_like, scalar or of the shape of ``cv``
        Valve inlet and outlet pressures, Pa (absolute; DABLib's A3 works at about 3.5 and
        2.6 MPa).
    t1 : array_like, scalar or of the shape of ``cv``
        Medium temperature, degC.
    actuator : {'A1', 'A2', 'A3'} or ActuatorParams, or one per row
        The actuator (by name or tag, e.g. ``'LC74_20'``).
    faults : sequence of ActuatorFault, or one sequence per row
        Faults to inject, at most one of each kind per actuator; times are on the output axis
        (sample ``k`` at ``k * dt``).
    dt : float
        Output sample time, s; an integer multiple of ``internal_dt``.
    internal_dt : float
        Integration step, s (DABLib: ode4 at 0.0025 s).
    noise : bool
        Disturb CV at the actuator's input and every measured output with DABLib's noise
        (white noise of standard deviation :data:`NOISE_STD` plus a 50 Hz hum of amplitude
        0.0025; on CV drawn afresh at every internal step, DABLib's 0.0025 s). The physical
        outputs are never disturbed directly.
    rng : numpy.random.Generator, int or None
        Source of the noise.
    interpolation : {'hold', 'linear'}
        Inputs held over each sample (``u[k]`` over ``[t_k, t_k+1)``) or interpolated
        linearly between samples, as Simulink's From File block does.
    settle_s : float
        Before ``t = 0`` the actuator runs this long on the first sample's inputs without
        faults or noise, so that it starts at rest (A1 and A2 need a few minutes to creep
        through the E/P dead zone); 0 starts as DABLib does (valve open, chamber vented).

    Returns
    -------
    ActuatorResponse

    Examples
    --------
    >>> import numpy as np
    >>> r = simulate_actuator(np.full(30, 0.5), 3.5e6, 2.6e6, 43.0, noise=False)
    >>> bool(abs(r.x[-1] - 0.5) < 0.01)
    True
    """
    dt, sub = _timing(dt, internal_dt, interpolation, settle_s)
    cv2, ins, single = _inputs(cv, p1, p2, t1)
    nv, n = cv2.shape
    acts = _actuators(actuator, nv)
    groups = _per_row_faults(faults, nv)
    gen = as_generator(rng)
    logger.debug(
        "DAMADICS run: %d actuator(s), %d samples at %g s, %d internal steps each, %d fault(s)",
        nv, n, dt, sub, sum(len(g) for g in groups),
    )  # fmt: skip
    out = _integrate(acts, [np.ascontiguousarray(cv2), *ins], groups, dt, sub,
                     interpolation == "linear", noise, gen, settle_s)  # fmt: skip
    time = np.arange(n, dtype=np.float64) * dt
    meas = _measurements(out, acts, groups, time, noise, gen)
    return _response(time, cv2, out, meas, single, dt, acts, groups, noise)
