"""A test plant: many simulated valves with known incipient faults, as files and a manifest.

Each valve draws its parameters uniformly from :data:`PARAMETER_RANGES` (stroke time
``Ts``, time constant ``Tc``, friction ``F``, measurement noise), is driven by the
paper's band-limited uniform input (levels held 5 to 30 s), and is written one
Parquet file per valve per day (``data/VALVE/day-NNN.parquet``, columns ``time``
(UTC date-time, written without a zone), ``pressure_kpa``, ``position``; the
position is clipped to 0..1 as a transmitter saturates). A fraction of the valves
(``fault_fraction``) develops, from a known onset, an incipient fault that grows
linearly to full size over ``ramp``: a friction rise or an input-pressure offset
(sizes in :data:`FAULT_RANGES`). Onsets are drawn uniformly between 10 % of the
record after the healthy span and 70 % of the record. Every valve is healthy during
the first ``healthy_s`` seconds (the commissioning span that ``fleet train`` learns
from: ``train-end`` in the manifest). ``truth.csv`` holds every valve's parameters
and fault; ``manifest.csv`` is ready for ``fleet train`` and ``fleet detect``.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._atomic import atomic_path
from .._errors import DataError, ParameterError
from .._rng import RngLike, as_generator
from .._validation import Interval, check
from ..excitation import band_limited_uniform
from ..valve import FaultSpec, ValveParams, simulate

__all__ = ["FAULT_RANGES", "PARAMETER_RANGES", "PlantValve", "simulate_fleet"]

#: Uniform ranges of the valve parameters.
PARAMETER_RANGES = {
    "stroke_time_s": (1.5, 4.0),
    "time_constant_s": (0.5, 2.0),
    "friction": (0.02, 0.08),
    "noise_std": (0.001, 0.004),
}
#: Full sizes of the faults: friction rise (fraction of stroke), offset (kPa, either sign).
FAULT_RANGES = {"friction": (0.06, 0.12), "pressure_offset": (4.0, 8.0)}
#: First sample of every record. Written without a zone (UTC, as the fleet reads it):
#: zone-less stamps read about five times faster than zoned ones.
START = pd.Timestamp("2026-01-01T00:00:00")


@dataclass(frozen=True)
class PlantValve:
    """One simulated valve: name, parameters, noise, and its fault (kind None if healthy)."""

    valve: str
    params: ValveParams
    noise_std: float
    fault: str | None
    size: float
    onset_s: float | None
    ramp_s: float


def _checked(
    n_valves: int,
    out: str | os.PathLike[str],
    days: float,
    dt: float,
    healthy_s: float | None,
    force: bool,
) -> tuple[int, float, float]:
    """The samples, the record's length and its healthy span (s), every argument checked."""
    check("simulate_fleet", "n_valves", n_valves, Interval(int, 1, None))
    check("simulate_fleet", "days", days, Interval(float, 0, None, closed="neither"))
    check("simulate_fleet", "dt", dt, Interval(float, 0, None, closed="neither"))
    if (Path(out) / "manifest.csv").exists() and not force:
        raise DataError(
            f"{Path(out) / 'manifest.csv'}: already exists; choose another folder or pass --force"
        )
    n = round(days * 86400 / dt)
    if n < 1000:
        raise ParameterError(
            parameter="days", expected=f"at least 1000 samples at dt {dt:g} s", given=days,
            owner="simulate_fleet", shown=f"{days:g} ({n} samples)",
        )  # fmt: skip
    total_s = n * dt
    healthy = min(total_s / 4, 2 * 3600.0) if healthy_s is None else float(healthy_s)
    if not 0 < healthy < total_s:
        raise ParameterError(
            parameter="healthy_s", expected=f"a span inside the record (0..{total_s:g} s)",
            given=healthy, owner="simulate_fleet",
        )  # fmt: skip
    return n, total_s, healthy


def simulate_fleet(
    n_valves: int,
    out: str | os.PathLike[str],
    *,
    days: float = 1.0,
    dt: float = 1.0,
    healthy_s: float | None = None,
    fault_fraction: float = 0.4,
    ramp_fraction: float = 0.1,
    manifest_options: Mapping[str, str] | None = None,
    rng: RngLike = None,
    force: bool = False,
) -> list[PlantValve]:
    """Simulate a plant of ``n_valves`` valves into ``out``; return the truth.

    Parameters
    ----------
    n_valves : int
        Valves, named ``V001``, ``V002``, ...
    out : path-like
        Folder (made if missing) for ``data/``, ``truth.csv`` and ``manifest.csv``.
    days : float
        Record length per valve, days (one file per started day).
    dt : float
        Sample time, s (a historian's 1 s or 10 s).
    healthy_s : float, optional
        Healthy span at the start of every record, s (default: a quarter of the record,
        at most 2 h); the manifest's ``train-end``.
    fault_fraction : float
        Share of the valves that develop a fault (at least one when ``n_valves >= 2``).
    ramp_fraction : float
        Ramp of a fault to full size, as a fraction of the record.
    manifest_options : mapping of str to str, optional
        More manifest columns, the same for every valve (``{"sigmoids": "2"}``).
    rng : numpy.random.Generator, int or None
        Everything random: parameters, which valves fail, when, the inputs and noise.
    force : bool
        Write into ``out`` even when it holds a ``manifest.csv`` already (a plant simulated
        before, or a user's manifest); without it that is refused before anything is
        written.

    Raises
    ------
    DataError
        ``out/manifest.csv`` exists and ``force`` is not given.
    """
    n, total_s, healthy = _checked(n_valves, out, days, dt, healthy_s, force)
    g = as_generator(rng)
    n_faulty = round(fault_fraction * n_valves)
    if n_valves >= 2:
        n_faulty = min(max(n_faulty, 1), n_valves - 1)
    faulty = set(g.choice(n_valves, size=n_faulty, replace=False).tolist())
    root = Path(out)
    (root / "data").mkdir(parents=True, exist_ok=True)
    truth: list[PlantValve] = []
    per_day = round(86400 / dt)
    lo_h, hi_h = max(1, round(5 / dt)), max(2, round(30 / dt))
    for i in range(n_valves):
        name = f"V{i + 1:03d}"
        r = PARAMETER_RANGES
        params = ValveParams(
            stroke_time_s=float(g.uniform(*r["stroke_time_s"])),
            time_constant_s=float(g.uniform(*r["time_constant_s"])),
            friction=float(g.uniform(*r["friction"])),
        )
        noise = float(g.uniform(*r["noise_std"]))
        kind, size, onset, ramp_s = None, 0.0, None, ramp_fraction * total_s
        faults: list[FaultSpec] = []
        if i in faulty:
            kind = "friction" if g.random() < 0.5 else "pressure_offset"
            size = float(g.uniform(*FAULT_RANGES[kind]))
            if kind == "pressure_offset":
                size *= 1 if g.random() < 0.5 else -1
            onset = float(g.uniform(healthy + 0.1 * total_s, 0.7 * total_s))
            onset = round(onset / dt) * dt
            value = params.friction + size if kind == "friction" else size
            spec = FaultSpec(kind, value, round(onset / dt), round(ramp_s / dt))
            faults.append(spec)
        u = band_limited_uniform(n, min_hold=lo_h, max_hold=max(hi_h, lo_h), rng=g)
        y = simulate(u, params, dt=dt, faults=faults, noise_std=noise, rng=g)
        y = np.clip(y, 0.0, 1.0)  # a position transmitter saturates at its range
        pressure = params.input_low_kpa + u * params.input_span_kpa
        folder = root / "data" / name
        folder.mkdir(exist_ok=True)
        for d, a in enumerate(range(0, n, per_day)):
            b = min(a + per_day, n)
            stamps = START + pd.to_timedelta(np.arange(a, b) * dt, unit="s")
            frame = pd.DataFrame(
                {"time": stamps, "pressure_kpa": pressure[a:b], "position": y[a:b]}
            )
            with atomic_path(folder / f"day-{d:03d}.parquet") as tmp:
                frame.to_parquet(tmp, index=False)
        truth.append(PlantValve(name, params, noise, kind, size, onset, ramp_s))
    _write_truth(root / "truth.csv", truth)
    extra = dict(manifest_options or {})
    cols = ["valve", "path", "time-col", "train-end", *extra]
    with atomic_path(root / "manifest.csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for v in truth:
            w.writerow(
                [v.valve, f"data/{v.valve}/day-*.parquet", "time", f"{healthy:g}", *extra.values()]
            )
    return truth


def _write_truth(path: Path, truth: list[PlantValve]) -> None:
    rows = []
    for v in truth:
        onset = None if v.onset_s is None else START + pd.Timedelta(seconds=v.onset_s)
        rows.append(
            {
                "valve": v.valve,
                "fault": v.fault or "none",
                "size": v.size,
                "unit": {"friction": "fraction", "pressure_offset": "kPa"}.get(v.fault or "", ""),
                "onset_s": v.onset_s,
                "onset_time": None if onset is None else onset.isoformat() + "Z",
                "ramp_s": v.ramp_s if v.fault else None,
                "stroke_time_s": v.params.stroke_time_s,
                "time_constant_s": v.params.time_constant_s,
                "friction": v.params.friction,
                "noise_std": v.noise_std,
            }
        )
    with atomic_path(path) as tmp:
        pd.DataFrame(rows).to_csv(tmp, index=False)
