"""DGen's records: the simulated actuator driven by its test signals, sampled at 1 s.

The simulator integrates at DABLib's 2.5 ms and samples at 0.25 s (:data:`SIM_DT`), fed
with DGen's sines interpolated linearly between those samples; the detector sees every
fourth sample, the 1 s record that DGen's zero-order hold outputs (see
:mod:`valvewatch.evaluation.damadics._benchmark`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...valve.damadics import ActuatorFault, simulate_actuator
from ._checks import check_actuator
from ._scenarios import DamadicsScenario, dgen_inputs

__all__ = ["SAMPLE_S", "SIM_DT", "DgenRecord", "FaultEffect", "dgen_record", "fault_effect"]

SIM_DT = 0.25  # simulator output step, s
SAMPLE_S = 1.0  # the record's sample time, s (DGen's zero-order hold)


@dataclass(frozen=True, eq=False)
class DgenRecord:
    """One DGen record at 1 s: the measured signals (normalised 0..1) and the fault's strength.

    Attributes
    ----------
    time_s, cv, x, flow, p1, p2 : ndarray of shape (n_samples,)
        Time (s), controller output, and the measured X', F', P1', P2'.
    strength : ndarray of shape (n_samples,)
        Fault strength ``fs(t)`` (zeros for a healthy record).
    x_true, flow_t_per_h : ndarray of shape (n_samples,)
        The physical stem position and flow (t/h), for figures and analysis.
    """

    time_s: NDArray[np.float64]
    cv: NDArray[np.float64]
    x: NDArray[np.float64]
    flow: NDArray[np.float64]
    p1: NDArray[np.float64]
    p2: NDArray[np.float64]
    strength: NDArray[np.float64]
    x_true: NDArray[np.float64]
    flow_t_per_h: NDArray[np.float64]


def dgen_record(
    n_samples: int,
    *,
    actuator: str = "A3",
    fault: ActuatorFault | None = None,
    rng: np.random.Generator | int | None = None,
) -> DgenRecord:
    """Simulate DGen: the actuator driven by its test signals, sampled at 1 s.

    Parameters
    ----------
    n_samples : int
        Samples at 1 s (from t = 0).
    actuator : {'A1', 'A2', 'A3'}
        The simulated actuator, driven by its own test signals
        (:data:`~valvewatch.evaluation.damadics._scenarios.DGEN_SIGNALS`).
    fault : ActuatorFault, optional
    rng : numpy.random.Generator, int or None
        Source of the measurement noise.

    Returns
    -------
    DgenRecord
    """
    act = check_actuator("dgen_record", actuator)
    per = round(SAMPLE_S / SIM_DT)
    t = np.arange(n_samples * per) * SIM_DT
    cv, p1, p2, t1 = dgen_inputs(t, act)
    r = simulate_actuator(
        cv,
        p1,
        p2,
        t1,
        actuator=act,
        faults=() if fault is None else (fault,),
        dt=SIM_DT,
        rng=rng,
        interpolation="linear",
    )
    k = slice(None, None, per)
    ts = t[k]
    strength = np.zeros(ts.size) if fault is None else fault.strength_at(ts)
    return DgenRecord(
        time_s=np.asarray(ts, dtype=np.float64),
        cv=cv[k].copy(),
        x=r.x_meas[k].copy(),
        flow=r.flow_meas[k].copy(),
        p1=r.p1_meas[k].copy(),
        p2=r.p2_meas[k].copy(),
        strength=strength,
        x_true=r.x[k].copy(),
        flow_t_per_h=r.flow_t_per_h[k].copy(),
    )


@dataclass(frozen=True)
class FaultEffect:
    """How much a scenario's fault changes the signals the detector sees (no noise).

    Differences between the faulty and the healthy actuator, both noise-free and driven
    by DGen's inputs, over ``[t_from, t_hor]``: the measured stem position X' (fraction of
    the stroke) and the measured flow F' (fraction of its transducer range), against
    DABLib's sensor noise :data:`~valvewatch.valve.damadics.NOISE_STD` (0.0014).

    Attributes
    ----------
    label : str
    dx_max, dx_rms : float
        Largest and rms change of X'.
    dflow_max, dflow_rms : float
        Largest and rms change of F'.
    """

    label: str
    dx_max: float
    dx_rms: float
    dflow_max: float
    dflow_rms: float

    def to_dict(self) -> dict[str, Any]:
        """All fields."""
        return {
            "scenario": self.label,
            "dx_max": self.dx_max,
            "dx_rms": self.dx_rms,
            "dflow_max": self.dflow_max,
            "dflow_rms": self.dflow_rms,
        }


def fault_effect(scenario: DamadicsScenario, *, actuator: str = "A3") -> FaultEffect:
    """The change a scenario's fault makes to X' and F', without noise (see FaultEffect)."""
    act = check_actuator("fault_effect", actuator)
    per = round(SAMPLE_S / SIM_DT)
    t = np.arange(scenario.n_samples * per) * SIM_DT
    cv, p1, p2, t1 = dgen_inputs(t, act)
    faults = [[], [scenario.actuator_fault()]]
    r = simulate_actuator(
        np.vstack([cv, cv]), p1, p2, t1, actuator=act, faults=faults, dt=SIM_DT,
        noise=False, interpolation="linear",
    )  # fmt: skip
    k = slice(None, None, per)
    ts = t[k]
    z = (ts >= scenario.zones.t_from) & (ts <= scenario.zones.t_hor)
    dx = (r.x_meas[1, k] - r.x_meas[0, k])[z]
    df = (r.flow_meas[1, k] - r.flow_meas[0, k])[z]
    return FaultEffect(
        scenario.label,
        float(np.max(np.abs(dx))),
        float(np.sqrt(np.mean(dx * dx))),
        float(np.max(np.abs(df))),
        float(np.sqrt(np.mean(df * df))),
    )
