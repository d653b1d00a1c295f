"""A Hammerstein stiction-model fit: a sticking valve followed by a linear process.

After Srinivasan, Rengaswamy and Miller, "Control loop performance assessment. 2.
Hammerstein model approach for stiction diagnosis", Ind. Eng. Chem. Res. 44 (2005)
6719-6728, and Jelali, "Estimation of valve stiction in control loops using separable
least-squares and global search algorithms", Journal of Process Control 18 (2008)
632-642: the OP drives Choudhury's two-parameter valve (size ``S``, slip jump ``J``), whose
position drives a linear process: a gain with a first-order lag and a dead time for a
self-regulating loop; for a level, the same from the valve to the level's rate of change
(the PV's first difference), since the level integrates the flow. The valve is driven by
the OP with its reversals' corners put back between samples (``op_corners``: a sampled OP
misses the extreme where the valve stuck or slipped). For each ``(S, J)``, the
valve's starting point inside its band, the lag and the dead time on a grid, the gain and
offset are the least-squares fit (separable least squares), so the search is global over
the grid; around the two best sizes (local minima of the profile) the sizes between their
neighbours are searched again with a finer grid of J, then finer still in size and
starting point. ``S = 0`` is the best linear model. The gain must have the sign the
controller's action gives the process (:func:`process_sign`): closed-loop records also
carry the feedback path, the OP answering the PV, whose gain has the other sign.

The fit quantifies the stiction: ``S`` and ``J`` in % of the valve's span, with the
interval of ``S`` whose best fit is not worse than the best by more than a likelihood
ratio of ``chi2_0.95(1)`` (with the stiction model's residuals' effective number of
samples), widened to the next size of the coarse grid on either side (the search's
resolution between its local refinements) and then by the OP's median step at the
fitted valve's slips (the valve slipped somewhere within that sample: its band is not
known finer than what the OP moved in it). Alone, it
detects stiction by the likelihood ratio of the stiction model against the linear one:
above ``chi2_0.99(3)`` (``S``, ``J`` and the starting point more), the sticking valve
explains the PV better than any linear valve. The combined verdict reads its effect size
instead (see ``_verdict``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._hammerstein_kernel import _lag, _position, hammerstein_grid, op_corners
from ._prepare import LoopSignals
from ._result import CANNOT_TELL, NO_STICTION, STICTION, MethodResult

__all__ = [
    "HAMMERSTEIN_REFERENCE",
    "HammersteinFit",
    "fit_hammerstein",
    "hammerstein_test",
    "process_sign",
]

HAMMERSTEIN_REFERENCE = (
    "Srinivasan, Rengaswamy, Miller, Ind. Eng. Chem. Res. 44 (2005) 6719-6728; "
    "Jelali, Journal of Process Control 18 (2008) 632-642"
)
_CHI2_99_3 = 11.344866730144373
_CHI2_95_1 = 3.841458820694124
_JUMPS = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
_OFFSETS = np.array([0.0, -0.9, -0.5, 0.5, 0.9])
#: Lag time constants, in samples.
_TAUS = np.array([0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0])
_N_SIZES = 30
_N_MID, _N_REFINE = 9, 17
_CANDIDATES = 2
#: The refinement's finer grids of J (fractions of S) and of the starting point.
_FINE_JUMPS = np.linspace(0.0, 1.0, 11)
_FINE_OFFSETS = np.linspace(-0.95, 0.95, 9)
#: Dead times tried: up to 60 s, and at least 6 and at most 10 samples.
_MAX_DELAY_S, _MIN_DELAY, _MAX_DELAY = 60.0, 6, 10


@dataclass(frozen=True, eq=False)
class HammersteinFit:
    """The best stiction model and the best linear model of a loop's OP-to-PV path.

    Attributes
    ----------
    size_pct, slip_jump_pct : float
        S and J, % of the valve's span (the OP's units when it is not in %).
    interval_pct : (float, float)
        The sizes S whose fit is within the likelihood-ratio bound of the best, widened to
        the next size of the coarse grid on either side and by ``slip_step_pct``.
    likelihood_ratio : float
        ``n_eff ln(SSE_linear / SSE_stiction)``.
    explained : float
        The share of the fitted signal's variance (the PV; its first difference for a
        level) the stiction model explains beyond the linear one.
    linear_r2, stiction_r2 : float
        The share of that variance each model explains.
    effective_samples : float
        Samples of independent residuals (from the linear model's lag-1 correlation).
    time_constant_s, delay_s, gain : float
        The linear process of the stiction model.
    sizes_pct, profile : ndarray
        The sizes S tried and the least residual sum of squares at each.
    position_pct, target, target_fit : ndarray
        The stiction model's valve position, the signal fitted (PV, or its first
        difference) and the model's fit of it.
    slip_step_pct : float
        The OP's median step (absolute, % of span) over the samples at which the fitted
        valve slipped: how finely the record shows where the valve broke free.
    """

    size_pct: float
    slip_jump_pct: float
    interval_pct: tuple[float, float]
    likelihood_ratio: float
    explained: float
    linear_r2: float
    stiction_r2: float
    effective_samples: float
    time_constant_s: float
    delay_s: float
    gain: float
    sizes_pct: NDArray[np.float64]
    profile: NDArray[np.float64]
    position_pct: NDArray[np.float64]
    target: NDArray[np.float64]
    target_fit: NDArray[np.float64]
    slip_step_pct: float = 0.0


def _size_grid(op: NDArray[np.float64], noise: float) -> NDArray[np.float64]:
    span = float(np.ptp(op))
    lo = max(0.01 * span, 0.5 * noise, 1e-6)
    if span <= lo:
        return np.zeros(1)
    return np.r_[0.0, np.geomspace(lo, span, _N_SIZES)]


def _line(target: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The least-squares line of ``target`` on ``x`` (a constant when ``x`` is one)."""
    a = np.column_stack([x, np.ones(x.size)])
    return np.asarray(a @ np.linalg.lstsq(a, target, rcond=None)[0], dtype=np.float64)


def _effective_samples(target: NDArray[np.float64], fit: NDArray[np.float64]) -> float:
    """``n (1 - rho) / (1 + rho)`` from the lag-1 correlation of a fit's residual."""
    r = target - fit
    den = float(r @ r)
    rho = float(r[1:] @ r[:-1]) / den if den > 0 else 0.0
    rho = min(max(rho, 0.0), 0.99)
    return float(np.clip(target.size * (1 - rho) / (1 + rho), 10.0, target.size))


def _refine(
    op: NDArray[np.float64],
    target: NDArray[np.float64],
    sizes: NDArray[np.float64],
    k: int,
    poles: NDArray[np.float64],
    delays: NDArray[np.int64],
    sign: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Around the grid size ``k``: the sizes between its neighbours with a finer grid of J,
    every lag and dead time; then a finer grid of sizes and starting points at the best
    J, lag and dead time."""
    lo, hi = sizes[max(k - 1, 1)], sizes[min(k + 1, sizes.size - 1)]
    mid = np.linspace(lo, hi, _N_MID)
    best, arg = hammerstein_grid(op, target, mid, _FINE_JUMPS, _OFFSETS, poles, delays, sign)
    i = int(np.argmin(best))
    jf = np.array([arg[i, 0] / mid[i] if mid[i] > 0 else 0.0])
    a, b = mid[max(i - 1, 0)], mid[min(i + 1, mid.size - 1)]
    fine = np.linspace(a, b, _N_REFINE)
    fbest, farg = hammerstein_grid(op, target, fine, jf, _FINE_OFFSETS, arg[i : i + 1, 2].copy(),
                                   arg[i : i + 1, 3].astype(np.int64), sign)  # fmt: skip
    return np.r_[mid, fine], np.r_[best, fbest], np.r_[arg, farg]


def _candidates(best: NDArray[np.float64]) -> list[int]:
    """The best grid sizes that are local minima of the profile (at most :data:`_CANDIDATES`)."""
    inner = [
        i
        for i in range(1, best.size)
        if best[i] <= best[i - 1] and (i + 1 == best.size or best[i] <= best[i + 1])
    ]
    return sorted(inner, key=lambda i: best[i])[:_CANDIDATES]


def process_sign(s: LoopSignals) -> float:
    """The sign of the process's gain from the controller's action: +1 when the OP moves
    with the control error ``SP - PV`` (its proportional kicks: the correlation of their
    first differences), -1 against it, 0 when that is not clear.

    In a stable feedback loop the controller's gain has the sign of the process's; a fit
    of the other sign has found the feedback path (the OP answering the PV), not the
    valve driving the process."""
    e = s.error if s.oscillation.signal == "error" else -s.pv
    de, dop = np.diff(e), np.diff(s.op)
    den = float(np.sqrt((de @ de) * (dop @ dop)))
    if den <= 0:
        return 0.0
    r = float(de @ dop) / den
    return float(np.sign(r)) if abs(r) > 3.0 / np.sqrt(de.size) else 0.0


def fit_hammerstein(s: LoopSignals, *, gain_sign: float | None = None) -> HammersteinFit | None:
    """The Hammerstein fit of a stretch; None when the OP or the PV does not move.

    ``gain_sign`` is the sign the process's gain must have (+1, -1, or 0 for either); by
    default :func:`process_sign` reads it from the controller's action, which holds for a
    record in closed loop (an open-loop test, a bump test, needs it given)."""
    op = s.op[:-1] if s.integrating else s.op
    target = np.diff(s.pv) if s.integrating else s.pv
    sst = float(np.sum((target - target.mean()) ** 2))
    sizes = _size_grid(op, s.op_noise)
    if sst <= 0 or sizes.size < 2:
        return None
    poles = np.where(_TAUS > 0, np.exp(-1.0 / np.maximum(_TAUS, 1e-9)), 0.0)
    max_d = int(min(_MAX_DELAY, max(_MIN_DELAY, round(_MAX_DELAY_S / s.dt))))
    delays = np.arange(0, max_d + 1, dtype=np.int64)
    sign = process_sign(s) if gain_sign is None else float(np.sign(gain_sign))
    best, arg = hammerstein_grid(op, target, sizes, _JUMPS, _OFFSETS, poles, delays, sign)
    grid = (sizes, best, arg)
    for k in _candidates(grid[1]):
        fine, fbest, farg = _refine(op, target, grid[0], k, poles, delays, sign)
        sizes, best, arg = np.r_[sizes, fine], np.r_[best, fbest], np.r_[arg, farg]
    order = np.argsort(sizes, kind="stable")
    sizes, best, arg = sizes[order], best[order], arg[order]
    return _result(s, op, target, sst, sizes, best, arg, int(np.argmin(best)), grid[0])


def _result(
    s: LoopSignals,
    op: NDArray[np.float64],
    target: NDArray[np.float64],
    sst: float,
    sizes: NDArray[np.float64],
    best: NDArray[np.float64],
    arg: NDArray[np.float64],
    k: int,
    coarse: NDArray[np.float64],
) -> HammersteinFit:
    j, off, pole, d, g = arg[k]
    x_lin = np.empty(op.size)
    _lag(op, arg[0, 2], int(arg[0, 3]), x_lin)
    n_eff = _effective_samples(target, _line(target, x_lin))
    size = float(sizes[k])
    fine, at = op_corners(op)
    position = _position(fine, at, size, float(j), float(op[0] + off * 0.5 * (size + j)))
    x = np.empty(op.size)
    _lag(position, float(pole), int(d), x)
    fitted = _line(target, x)
    floor = max(best[k], 1e-12 * sst)
    lr = n_eff * float(np.log(max(best[0], floor) / floor))
    # the interval: the stiction model's own residuals say how many samples are independent
    n_int = _effective_samples(target, fitted)
    ok = sizes[n_int * np.log(np.maximum(best, floor) / floor) <= _CHI2_95_1]
    # widened to the coarse grid's next sizes either side: the resolution the search has
    # between local refinements (the profile is jagged at a finer scale)
    below, above = coarse[coarse < ok.min()], coarse[coarse > ok.max()]
    step = _slip_step(op, position)
    interval = (max(float(below.max()) if below.size else float(ok.min()), step) - step,
                (float(above.min()) if above.size else float(ok.max())) + step)  # fmt: skip
    return HammersteinFit(
        size_pct=size, slip_jump_pct=float(j),
        interval_pct=interval,
        likelihood_ratio=lr, explained=float((best[0] - best[k]) / sst),
        linear_r2=float(1 - best[0] / sst), stiction_r2=float(1 - best[k] / sst),
        effective_samples=n_eff,
        time_constant_s=float(-s.dt / np.log(pole)) if 0 < pole < 1 else 0.0,
        delay_s=float(d) * s.dt, gain=float(g), sizes_pct=sizes, profile=best,
        position_pct=position, target=target, target_fit=fitted, slip_step_pct=step,
    )  # fmt: skip


def _slip_step(op: NDArray[np.float64], position: NDArray[np.float64]) -> float:
    """The OP's median absolute step into the samples at which ``position`` moved (0 when
    it never did)."""
    moved = np.flatnonzero(np.abs(np.diff(position)) > 1e-9) + 1
    return float(np.median(np.abs(op[moved] - op[moved - 1]))) if moved.size else 0.0


def hammerstein_test(s: LoopSignals, fit: HammersteinFit | None = None) -> MethodResult:
    """The likelihood-ratio test of the Hammerstein stiction model against a linear valve."""
    fit = fit_hammerstein(s) if fit is None else fit
    if fit is None:
        return MethodResult("hammerstein", CANNOT_TELL, None, HAMMERSTEIN_REFERENCE,
                            "the OP or the PV does not move")  # fmt: skip
    found = fit.likelihood_ratio > _CHI2_99_3 and fit.size_pct > 0
    what = "the level's rate of change" if s.integrating else "the PV"
    return MethodResult(
        "hammerstein", STICTION if found else NO_STICTION, fit.likelihood_ratio,
        HAMMERSTEIN_REFERENCE,
        f"a sticking valve (S {fit.size_pct:.3g}, J {fit.slip_jump_pct:.3g}) explains "
        f"{100 * fit.explained:.1f} % more of {what} than a linear one",
        {"size": fit.size_pct, "slip_jump": fit.slip_jump_pct, "explained": fit.explained,
         "linear_r2": fit.linear_r2, "stiction_r2": fit.stiction_r2,
         "effective_samples": fit.effective_samples, "threshold": _CHI2_99_3},
    )  # fmt: skip
