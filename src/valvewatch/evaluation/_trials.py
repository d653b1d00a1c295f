"""The paper's trial protocol: short band-limited random records of a normal or faulty valve.

A trial is one record of ``n_samples`` (160 in the paper) driven by a fresh band-limited
uniform random input (levels uniform over the input range, held 5..30 samples), simulated
on the healthy valve or on the valve with a fault present from the first sample, with
Gaussian measurement noise on the position. The predictor is started from the measured
position at the first sample and runs free over the record; the record is one window.

The valve's state at the start of a trial
-----------------------------------------
The paper does not say where the stem is when a trial starts. The simulator, left alone,
starts the stem exactly at its first demand, a state a valve in service is never in (it
stops a friction band short of the demand, and never closes fully for demands >= 0), and
that the predictor never saw in training. Each trial is therefore cut from continuous
operation: the same random input runs for ``warmup`` samples (default 50, 5 s, longer
than a full stroke) before the scored ``n_samples``, and only the scored part is kept.
``warmup=0`` gives the bare variant; the difference matters for small faults (see
docs/detection.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from .._rng import RngLike, as_generator
from ..detection import Predictor, WindowEnergies, record_energies, residual
from ..excitation import band_limited_uniform
from ..valve import FaultSpec, ValveParams, simulate

__all__ = [
    "DEFAULT_NOISE_STD",
    "PAPER_VALVE",
    "PhysicalPredictor",
    "TrialSet",
    "random_inputs",
    "simulate_trials",
    "trial_energies",
]

DEFAULT_NOISE_STD = 0.002  # fraction of stroke, as in the predictor's accuracy target
PAPER_VALVE = ValveParams()  # Ts 2 s, Tc 1 s, F 5 %


class PhysicalPredictor:
    """The first-principles valve used as a predictor (a "perfect" model of itself).

    ``predict(u, y_init)`` simulates the valve noise-free from the position ``y_init``
    (clipped to 0..1). On noise-free data of the same valve its residual is exactly zero;
    with other parameters it is a deliberately imperfect model.

    Parameters
    ----------
    params : ValveParams
        The valve the predictor believes in.
    dt : float
        Sample time, s.
    """

    na = 1

    def __init__(self, params: ValveParams = PAPER_VALVE, dt: float = 0.1) -> None:
        self.params = params
        self.dt = dt

    def predict(
        self,
        u: NDArray[np.float64],
        y_init: NDArray[np.float64] | None = None,
        mode: str = "free-run",
    ) -> NDArray[np.float64]:
        if mode != "free-run":
            raise ParameterError(f"PhysicalPredictor predicts only in free-run mode; got {mode!r}")
        ua = np.asarray(u, dtype=np.float64)
        y0 = None if y_init is None else np.clip(np.asarray(y_init)[..., 0], 0.0, 1.0)
        return simulate(ua, self.params, dt=self.dt, y0=y0)


@dataclass(frozen=True, eq=False)
class TrialSet:
    """A batch of trials.

    Attributes
    ----------
    u, y : ndarray of shape (n_trials, n_samples)
        Normalised input and measured position of each trial.
    faulty : ndarray of bool, shape (n_trials,)
        Whether the valve of each trial had the fault.
    fault : FaultSpec or None
        The fault of the faulty trials.
    """

    u: NDArray[np.float64]
    y: NDArray[np.float64]
    faulty: NDArray[np.bool_]
    fault: FaultSpec | None

    def __len__(self) -> int:
        return int(self.faulty.size)


def random_inputs(n_trials: int, n_samples: int, rng: RngLike) -> NDArray[np.float64]:
    """``n_trials`` independent band-limited uniform inputs of ``n_samples`` each."""
    g = as_generator(rng)
    out = np.empty((n_trials, n_samples))
    for i in range(n_trials):
        out[i] = band_limited_uniform(n_samples, rng=g)
    return out


def simulate_trials(
    n_normal: int,
    n_faulty: int,
    fault: FaultSpec | None,
    *,
    params: ValveParams = PAPER_VALVE,
    n_samples: int = 160,
    dt: float = 0.1,
    noise_std: float = DEFAULT_NOISE_STD,
    warmup: int = 50,
    rng: RngLike = None,
) -> TrialSet:
    """Simulate ``n_normal`` healthy and ``n_faulty`` faulty trials (in that order).

    Parameters
    ----------
    n_normal, n_faulty : int
        Numbers of trials of the healthy and of the faulty valve.
    fault : FaultSpec or None
        The fault; may be None only when ``n_faulty == 0``.
    params : ValveParams
        The healthy valve (the paper's: Ts 2 s, Tc 1 s, F 5 %).
    n_samples : int
        Samples per trial (160 in the paper).
    dt : float
        Sample time, s.
    noise_std : float
        Standard deviation of the measurement noise on the position, fraction of stroke.
    warmup : int
        Samples of the same random input run before each trial and dropped, so the
        trial starts from a state reached in operation (see module docs).
    rng : numpy.random.Generator, int or None
        Source of the inputs and the noise.

    Returns
    -------
    TrialSet
    """
    for name, v in (("n_normal", n_normal), ("n_faulty", n_faulty)):
        if not (isinstance(v, int) and v >= 0):
            raise ParameterError(f"The '{name}' parameter must be an integer >= 0. Got {v!r}.")
    if n_normal + n_faulty == 0:
        raise ParameterError("simulate_trials needs at least one trial.")
    if n_faulty and fault is None:
        raise ParameterError("The 'fault' parameter is needed when n_faulty > 0.")
    if not (isinstance(warmup, int) and warmup >= 0):
        raise ParameterError(f"The 'warmup' parameter must be an integer >= 0. Got {warmup!r}.")
    g = as_generator(rng)
    n = n_normal + n_faulty
    u = random_inputs(n, n_samples + warmup, g)
    y = np.empty_like(u)
    if n_normal:
        y[:n_normal] = simulate(u[:n_normal], params, dt=dt, noise_std=noise_std, rng=g)
    if n_faulty:
        assert fault is not None
        y[n_normal:] = simulate(
            u[n_normal:], params, dt=dt, faults=[fault], noise_std=noise_std, rng=g
        )
    faulty = np.r_[np.zeros(n_normal, bool), np.ones(n_faulty, bool)]
    return TrialSet(
        np.ascontiguousarray(u[:, warmup:]), np.ascontiguousarray(y[:, warmup:]), faulty, fault
    )


def trial_energies(predictor: Predictor, trials: TrialSet) -> WindowEnergies:
    """Run the predictor over every trial (started at its first sample); one window each."""
    r, _ = residual(predictor, trials.u, trials.y)
    return record_energies(trials.u, trials.y, r)
