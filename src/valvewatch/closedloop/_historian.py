"""What a plant historian does to the recorded signals: sampling, quantisation, spikes, freezes.

The loop runs at its simulation step; :class:`Historian` turns its traces into the record a
historian would keep, in this order:

1. **sampling** every ``sample_s`` (a whole number of simulation steps): ``'hold'`` keeps the
   value at each sample instant (sample-and-hold), ``'mean'`` the mean over the interval
   that starts there (an averaging historian);
2. **quantisation** to a step of ``quantum`` of each column's span (0.001 = 0.1 % of stroke
   for the position; the PV, OP and SP spans are 100 %, the pressure's its input range);
3. **frozen stretches**: ``round(frozen_per_hour * hours)`` stretches of ``frozen_s``, at
   random starts, where the columns hold the value of the stretch's first sample (a stale
   tag);
4. **spikes**: ``spike_fraction`` of the samples (chosen at random outside the frozen
   stretches) get a spike of random sign and a size uniform in ``spike_size`` (fractions of
   the span), clipped to the span.

Spikes and freezes touch the columns listed in ``columns`` (by default the position only);
quantisation every column in ``quantised``. The samples they touch are returned as masks, so
that tests know the answer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError, check_param
from .._rng import RngLike, as_generator

__all__ = ["SAMPLING_MODES", "Historian"]

SAMPLING_MODES = ("hold", "mean")
Array = NDArray[np.float64]


def _finite(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


@dataclass(frozen=True)
class Historian:
    """How the historian records the loop (see the module notes).

    Parameters
    ----------
    sample_s : float, optional
        Recording interval, s; a whole multiple of the simulation step (default: every step).
    sampling : {'hold', 'mean'}
        Sample-and-hold or the interval's mean.
    position_noise_std : float
        Gaussian noise on the position transmitter, fraction of stroke, added at the
        simulation step before sampling (it does not enter the loop: the controller reads
        the PV).
    quantum : float
        Quantisation step, fraction of each quantised column's span (0: none).
    quantised : tuple of str
        Columns quantised.
    spike_fraction : float
        Fraction of the recorded samples that carry a spike (0..1).
    spike_size : (float, float)
        Range of a spike's size, fraction of the span (0.02..0.10: 2..10 % of stroke).
    frozen_per_hour : float
        Frozen stretches per hour of record.
    frozen_s : float
        Duration of a frozen stretch, s.
    columns : tuple of str
        Columns that spikes and frozen stretches touch.
    """

    sample_s: float | None = None
    sampling: str = "hold"
    position_noise_std: float = 0.0
    quantum: float = 0.0
    quantised: tuple[str, ...] = ("position",)
    spike_fraction: float = 0.0
    spike_size: tuple[float, float] = (0.02, 0.10)
    frozen_per_hour: float = 0.0
    frozen_s: float = 30.0
    columns: tuple[str, ...] = ("position",)

    def __post_init__(self) -> None:
        o = "Historian"
        s = self.sample_s
        check_param(o, "sample_s", s is None or (_finite(s) and s > 0),
                    "None or a positive number of seconds", s)  # fmt: skip
        check_param(o, "sampling", self.sampling in SAMPLING_MODES, "'hold' or 'mean'",
                    self.sampling)  # fmt: skip
        for name in ("position_noise_std", "quantum", "frozen_per_hour"):
            v = getattr(self, name)
            check_param(o, name, _finite(v) and v >= 0, "a non-negative number", v)
        f = self.spike_fraction
        check_param(o, "spike_fraction", _finite(f) and 0 <= f <= 1, "a fraction 0..1", f)
        lo, hi = (*tuple(self.spike_size), math.nan, math.nan)[:2]
        check_param(o, "spike_size", _finite(lo) and _finite(hi) and 0 <= lo <= hi,
                    "a pair (low, high) of fractions, 0 <= low <= high",
                    self.spike_size)  # fmt: skip
        object.__setattr__(self, "spike_size", (float(lo), float(hi)))
        check_param(o, "frozen_s", _finite(self.frozen_s) and self.frozen_s > 0,
                    "a positive number of seconds", self.frozen_s)  # fmt: skip
        object.__setattr__(self, "quantised", tuple(self.quantised))
        object.__setattr__(self, "columns", tuple(self.columns))

    def every(self, dt: float) -> int:
        """Simulation steps per recorded sample."""
        if self.sample_s is None:
            return 1
        m = round(self.sample_s / dt)
        if m < 1 or abs(m * dt - self.sample_s) > 1e-9 * self.sample_s:
            raise ParameterError(
                f"The historian's interval ({self.sample_s:g} s) must be a whole multiple of "
                f"the simulation step ({dt:g} s).",
                params=("sample_s",),
            )
        return m

    def sample(self, x: Array, m: int) -> Array:
        """One trace sampled every ``m`` steps (hold or mean)."""
        if m == 1:
            return x.copy()
        n = x.size // m
        if self.sampling == "hold":
            return x[: n * m : m].copy()
        return x[: n * m].reshape(n, m).mean(axis=1)

    def apply(
        self, columns: dict[str, Array], spans: dict[str, float], dt_record: float,
        rng: RngLike = None,
    ) -> tuple[dict[str, Array], NDArray[np.bool_], NDArray[np.bool_]]:  # fmt: skip
        """Quantise, freeze and spike recorded columns (already sampled).

        Returns the new columns, the mask of spiked samples and that of frozen samples.
        """
        g = as_generator(rng)
        out = {k: v.copy() for k, v in columns.items()}
        for name in (*self.quantised, *self.columns):
            if name not in out:
                raise ParameterError(
                    f"The historian names the column {name!r}, which the record does not have "
                    f"(it has {', '.join(out)}).",
                    params=("columns",),
                )
        n = next(iter(out.values())).size
        if self.quantum > 0:
            for name in self.quantised:
                q = self.quantum * spans[name]
                out[name] = np.round(out[name] / q) * q
        frozen = np.zeros(n, bool)
        for a, b in self._frozen_stretches(n, dt_record, g):
            frozen[a:b] = True
            for name in self.columns:
                out[name][a:b] = out[name][a]
        spikes = np.zeros(n, bool)
        free = np.flatnonzero(~frozen)
        count = min(round(self.spike_fraction * n), free.size)
        if count:
            where = np.sort(g.choice(free, size=count, replace=False))
            size = g.uniform(*self.spike_size, size=count) * g.choice([-1.0, 1.0], size=count)
            spikes[where] = True
            for name in self.columns:
                lo, hi = (0.0, spans[name]) if name != "pressure_kpa" else (-math.inf, math.inf)
                v = out[name]
                v[where] = np.clip(v[where] + size * spans[name], lo, hi)
        return out, spikes, frozen

    def _frozen_stretches(self, n: int, dt: float, g: np.random.Generator) -> list[tuple[int, int]]:
        """``(start, stop)`` sample indices of the frozen stretches."""
        count = round(self.frozen_per_hour * n * dt / 3600.0)
        length = max(2, round(self.frozen_s / dt))
        out = []
        for _ in range(count):
            start = int(g.integers(0, max(1, n - length)))
            out.append((start, min(n, start + length)))
        return out

    def describe(self) -> str:
        """One line of what the historian does."""
        parts = [f"every {self.sample_s:g} s ({self.sampling})" if self.sample_s else "every step"]
        if self.position_noise_std:
            parts.append(f"position noise {100 * self.position_noise_std:g} % of stroke")
        if self.quantum:
            parts.append(f"quantised to {100 * self.quantum:g} % ({', '.join(self.quantised)})")
        if self.spike_fraction:
            lo, hi = self.spike_size
            parts.append(f"spikes on {100 * self.spike_fraction:g} % of samples "
                         f"({100 * lo:g}..{100 * hi:g} %)")  # fmt: skip
        if self.frozen_per_hour:
            parts.append(f"{self.frozen_per_hour:g} frozen stretch(es) of {self.frozen_s:g} s "
                         "per hour")  # fmt: skip
        return ", ".join(parts)
