"""The simulated plant's valves: samples generated block by block, continuous across blocks.

:class:`PlantSimulator` drives N of the paper's valves (:func:`valvewatch.valve.simulate`)
with band-limited uniform noise (:func:`valvewatch.excitation.band_limited_uniform`) and
the faults scheduled by :class:`PlantFault`, and returns the samples in blocks of any
size. The valve's state is carried from block to block (each block starts from the last
noise-free position and the last held input), and a fault that starts or ramps across
a block boundary is split exactly, so the positions of a run in blocks equal those of
one :func:`simulate` call over the whole input with the same faults (tested). Only the
excitation restarts its hold at a block boundary (a new level is drawn there), which
keeps it band-limited and uniform.

Nothing here needs OPC UA: the server (:mod:`valvewatch.live.opcua._simplant`) publishes what
this produces.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .. import excitation
from .._errors import ParameterError
from .._rng import RngLike, as_generator
from .._validation import check_param
from ..valve import FaultSpec, ValveParams, fault_kind, simulate
from .store import check_valve_name

__all__ = ["PLANT_MODEL", "PlantBlock", "PlantFault", "PlantSimulator", "valve_names"]

#: Fault kinds of the command line -> the simulator's kinds.
#: The fault kinds (and aliases) sim-plant accepts: the paper valve's kinds of the fault table.
PLANT_MODEL = "paper"


def valve_names(n: int) -> list[str]:
    """``V001``, ``V002``, ... for ``n`` valves."""
    return [f"V{i:03d}" for i in range(1, n + 1)]


@dataclass(frozen=True)
class PlantFault:
    """A fault scheduled on one valve of the simulated plant.

    Parameters
    ----------
    valve : str
        The valve (``V002``).
    kind : str
        A kind of the paper valve's fault table or an alias of one
        (``valvewatch.valve.fault_kinds('paper')``): ``friction``: the Coulomb friction
        becomes ``size`` (fraction of stroke, e.g. 0.10); ``offset``: ``size`` kPa are added
        to the actuator pressure (e.g. -5); ``sensor_bias``: the reading is shifted.
    size : float
        The fault's full size.
    start_s : float
        Simulated time at which it starts, s from the start of the run.
    ramp_s : float
        0 for an abrupt fault; else it grows linearly to full size over this time, s.
    """

    valve: str
    kind: str
    size: float
    start_s: float
    ramp_s: float = 0.0

    def __post_init__(self) -> None:
        o = "PlantFault"
        check_valve_name(self.valve)
        try:
            entry = fault_kind(self.kind, PLANT_MODEL)
        except ParameterError as exc:
            raise ParameterError(
                f"The 'kind' parameter of {o}: {exc}.", parameter="kind",
                expected="a fault kind of the plant's valve", given=self.kind, owner=o,
            ) from None  # fmt: skip
        for name in ("size", "start_s", "ramp_s"):
            v = getattr(self, name)
            check_param(o, name, isinstance(v, int | float) and math.isfinite(v), "a number", v)
        check_param(o, "start_s", self.start_s >= 0, "a time >= 0 in s", self.start_s)
        check_param(o, "ramp_s", self.ramp_s >= 0, "a duration >= 0 in s", self.ramp_s)
        check_param(o, "size", entry.accepts(self.size), entry.expected, self.size)

    @classmethod
    def parse(cls, text: str) -> PlantFault:
        """Read ``VALVE:KIND:SIZE:START_S[:RAMP_S]`` (``V002:friction:0.10:60:600``).

        Examples
        --------
        >>> PlantFault.parse("V003:offset:-5:60")
        PlantFault(valve='V003', kind='offset', size=-5.0, start_s=60.0, ramp_s=0.0)
        """
        parts = text.split(":")
        if len(parts) not in (4, 5):
            raise ParameterError(
                f"expected VALVE:KIND:SIZE:START_S[:RAMP_S] (e.g. V002:friction:0.10:60), "
                f"got {text!r}",
                parameter="fault", expected="VALVE:KIND:SIZE:START_S[:RAMP_S]", given=text,
            )  # fmt: skip
        valve, kind = parts[0], parts[1]
        try:
            nums = [float(p) for p in parts[2:]]
        except ValueError:
            raise ParameterError(
                f"SIZE, START_S and RAMP_S must be numbers in the fault {text!r}",
                parameter="fault", expected="VALVE:KIND:SIZE:START_S[:RAMP_S]", given=text,
            ) from None  # fmt: skip
        return cls(valve, kind, *nums)

    def spec(self, dt: float) -> FaultSpec:
        """The simulator's :class:`FaultSpec` of this fault at sample time ``dt``."""
        return FaultSpec(
            fault_kind(self.kind, PLANT_MODEL).name,
            float(self.size),
            start_sample=round(self.start_s / dt),
            ramp_samples=round(self.ramp_s / dt),
        )


@dataclass(frozen=True)
class PlantBlock:
    """Samples ``first .. first + n - 1`` of every valve.

    Attributes
    ----------
    first : int
        Index of the block's first sample (sample ``k`` is at ``k * dt`` s).
    pressure_kpa : ndarray of shape (n_valves, n)
        Actuator input pressure as the controller sends it (without any offset fault).
    position_pct : ndarray of shape (n_valves, n)
        Measured stem position, % of stroke (with measurement noise).
    """

    first: int
    pressure_kpa: NDArray[np.float64]
    position_pct: NDArray[np.float64]

    @property
    def n(self) -> int:
        return int(self.pressure_kpa.shape[1])


class PlantSimulator:
    """N simulated valves, sample by sample in blocks.

    Parameters
    ----------
    n_valves : int
        Number of valves, named ``V001``, ``V002``, ... unless ``names`` is given.
    dt : float
        Sample time, s (default 0.1).
    noise_std : float
        Measurement noise on the position, fraction of stroke (as :func:`simulate`).
    faults : sequence of PlantFault
        Scheduled faults (at most one of each kind per valve).
    params : ValveParams, optional
        The valve (default: the paper's valve, :func:`simulate`'s defaults).
    min_hold, max_hold : int
        Hold lengths of the band-limited input, samples (the excitation's defaults).
    rng : numpy.random.Generator, int or None
        Source of the inputs and the noise.
    names : sequence of str, optional
        Valve names.
    """

    def __init__(
        self,
        n_valves: int,
        *,
        dt: float = 0.1,
        noise_std: float = 0.0,
        faults: Sequence[PlantFault] = (),
        params: ValveParams | None = None,
        min_hold: int = 5,
        max_hold: int = 30,
        rng: RngLike = None,
        names: Sequence[str] | None = None,
    ) -> None:
        o = "PlantSimulator"
        check_param(
            o,
            "n_valves",
            isinstance(n_valves, int) and not isinstance(n_valves, bool) and n_valves >= 1,
            "a positive integer",
            n_valves,
        )
        check_param(
            o, "dt", isinstance(dt, int | float) and math.isfinite(dt) and dt > 0, "> 0 s", dt
        )
        check_param(
            o,
            "noise_std",
            isinstance(noise_std, int | float) and math.isfinite(noise_std) and noise_std >= 0,
            "a number >= 0",
            noise_std,
        )
        self.names = list(valve_names(n_valves) if names is None else names)
        check_param(o, "names", len(self.names) == n_valves, f"{n_valves} names", names)
        for n in self.names:
            check_valve_name(n)
        self.dt = float(dt)
        self.noise_std = float(noise_std)
        self.params = ValveParams() if params is None else params
        self.min_hold, self.max_hold = min_hold, max_hold
        excitation.band_limited_uniform(1, min_hold=min_hold, max_hold=max_hold, rng=0)  # checks
        self.faults = tuple(faults)
        self._specs: list[list[FaultSpec]] = [[] for _ in self.names]
        for f in self.faults:
            if f.valve not in self.names:
                raise ParameterError(
                    f"fault on valve {f.valve!r}, but the plant has {self.names[0]}.."
                    f"{self.names[-1]}",
                    parameter="faults", expected=f"faults of {self.names[0]}..{self.names[-1]}",
                    given=f.valve, owner="PlantSimulator",
                )  # fmt: skip
            i = self.names.index(f.valve)
            spec = f.spec(self.dt)
            if any(s.kind == spec.kind for s in self._specs[i]):
                raise ParameterError(
                    f"valve {f.valve} has more than one {f.kind} fault", parameter="faults",
                    expected="one fault of each kind per valve", given=f.kind,
                    owner="PlantSimulator",
                )  # fmt: skip
            self._specs[i].append(spec)
        g = as_generator(rng)
        self._input_rngs = g.spawn(n_valves)
        self._noise_rng = g.spawn(1)[0]
        self.n_generated = 0
        self._last_u: NDArray[np.float64] | None = None  # input held over the last sample
        self._last_y: NDArray[np.float64] | None = None  # noise-free position at it

    def next_block(self, n: int) -> PlantBlock:
        """The next ``n`` samples of every valve."""
        check_param(
            "PlantSimulator.next_block",
            "n",
            isinstance(n, int) and not isinstance(n, bool) and n >= 1,
            "a positive integer",
            n,
        )
        p = self.params
        u_new = np.stack(
            [
                excitation.band_limited_uniform(
                    n, min_hold=self.min_hold, max_hold=self.max_hold, rng=g
                )
                for g in self._input_rngs
            ]
        )
        first = self.n_generated
        if self._last_u is None:
            u_ext, offset, y0 = u_new, 0, None
        else:
            assert self._last_y is not None
            u_ext = np.concatenate([self._last_u[:, None], u_new], axis=1)
            offset, y0 = first - 1, self._last_y
        y_ext = simulate(
            u_ext,
            p,
            dt=self.dt,
            faults=[list(specs) for specs in self._specs],
            y0=y0,
            noise_std=0.0,
            first_sample=offset,
        )
        y_new = y_ext if self._last_u is None else y_ext[:, 1:]
        # the state carried into the next block: the last input and its position
        self._last_u = u_new[:, -1].copy()
        self._last_y = y_new[:, -1].copy()
        self.n_generated += n
        meas = y_new
        if self.noise_std > 0:
            meas = y_new + self._noise_rng.normal(0.0, self.noise_std, size=y_new.shape)
        return PlantBlock(
            first=first,
            pressure_kpa=p.input_low_kpa + u_new * p.input_span_kpa,
            position_pct=100.0 * meas,
        )

    def fault_specs(self, valve: str) -> list[FaultSpec]:
        """The simulator's fault specs of one valve (global sample numbers)."""
        return list(self._specs[self.names.index(valve)])
