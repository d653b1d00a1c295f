"""The steps of :meth:`NarxPredictor.fit`, each a function of its own.

1. :func:`prepare`: hold out validation data (or take the given records), standardise the
   regressors and fix the output clip range;
2. :func:`run_analysis`: rank the basis families (the analysis step);
3. :func:`sweep`: grow the network through the sizes of the grid, warm started, and record
   the cross-validation curve;
4. :func:`final_fits`: fit the chosen size from several initialisations and rank the fits,
   stable ones first, by the selection criterion (validation NRMSE, or with
   ``selection="detection"`` the high quantile of the validation residual's window
   energies, see :func:`window_energy_quantile`; then :func:`candidate_pool` adds fresh
   starts at the largest size);
5. :func:`ensemble`: average the best fits while the average scores at least as well by
   the same criterion;
6. :func:`summarise`: the :class:`FitResult`.

Every error here is the free-run NRMSE of :func:`valvewatch.metrics.nrmse`
over the predicted samples (each segment without its first ``max_lag``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import require
from ..metrics import fit_percent, nrmse
from ..training import CVPoint, LMResult, choose_n_sigmoids, levenberg_marquardt
from ._analysis import AnalysisResult, analyse
from ._network import Orders, Scaling
from ._output_error import OutputError
from ._pieces import as_pieces, bounded_pieces, split_holdout
from ._records import Records, as_records, regressor_matrix
from ._result import FitResult, FitTimes, OrderTrial
from ._selection import SELECTIONS, window_energy_quantile
from ._stability import max_output_slopes, probe_stable
from ._synthesis import arx_init, grow, increment_direction, random_units

__all__ = [
    "SELECTIONS",
    "Candidate",
    "FitSettings",
    "Problem",
    "candidate_pool",
    "choose_size",
    "ensemble",
    "final_fits",
    "prepare",
    "run_analysis",
    "summarise",
    "sweep",
    "window_energy_quantile",
]


Report = Callable[[str], None]


@dataclass(frozen=True)
class FitSettings:
    """The estimator parameters the steps use (see :class:`NarxPredictor`)."""

    n_starts: int
    n_average: int
    max_iter: int
    sweep_iter: int
    prefit_iter: int
    stall_tol: float
    alpha: float
    cv_tol: float
    init_along: float
    selection: str = "nrmse"
    selection_starts: int = 0
    selection_window: int = 160
    selection_quantile: float = 0.99


@dataclass(frozen=True, eq=False)
class Problem:
    """What every step shares: the records, the orders, the scaling, the ARX start.

    Attributes
    ----------
    train, val : Records
        Training and validation records.
    xs, t : ndarray
        Standardised one-step regressors of the training records, and their targets.
    lin : ndarray
        Bias and linear weights of the least-squares ARX fit (the linear neuron's start).
    direction : ndarray
        The ARX increment direction new sigmoid units start along.
    validation : str
        Where the validation records came from.
    n_offered : int or None
        Training samples given, when more than the fit took (see :func:`bounded_pieces`).
    """

    orders: Orders
    scaling: Scaling
    train: Records
    val: Records
    xs: NDArray[np.float64]
    t: NDArray[np.float64]
    lin: NDArray[np.float64]
    direction: NDArray[np.float64]
    validation: str
    alpha: float
    n_offered: int | None = None

    def objective(self, rec: Records, n_sig: int, free: bool = True) -> OutputError:
        """The residual callback of the network with ``n_sig`` units on ``rec``."""
        return OutputError(rec, self.orders, self.scaling, n_sig, free_run=free, alpha=self.alpha)

    def prediction(
        self, rec: Records, thetas: Sequence[NDArray[np.float64]], n_sig: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Measured and mean free-run predicted output of ``thetas`` over the predicted samples."""
        obj = self.objective(rec, n_sig)
        yh = np.mean([obj.predict(np.ascontiguousarray(th)).copy() for th in thetas], axis=0)
        return rec.y[obj.mask], yh[obj.mask]

    def error(self, rec: Records, thetas: Sequence[NDArray[np.float64]], n_sig: int) -> float:
        """Free-run NRMSE of the mean prediction of ``thetas`` on ``rec``."""
        return nrmse(*self.prediction(rec, thetas, n_sig))

    def energy_quantile(
        self, rec: Records, thetas: Sequence[NDArray[np.float64]], n_sig: int, s: FitSettings
    ) -> float:
        """The ``s.selection_quantile`` of the residual's ``s.selection_window``-sample
        window energies of the mean prediction of ``thetas`` on ``rec``."""
        obj = self.objective(rec, n_sig)
        yh = np.mean([obj.predict(np.ascontiguousarray(th)).copy() for th in thetas], axis=0)
        return self._quantile(rec, obj.mask, yh, s)

    @staticmethod
    def _quantile(rec: Records, mask: NDArray[np.bool_], yh: NDArray[np.float64], s: FitSettings,
                  ) -> float:  # fmt: skip
        r = np.where(mask, rec.y - yh, 0.0)
        return window_energy_quantile(
            r, rec.starts, rec.stops, s.selection_window, s.selection_quantile
        )

    def score(self, thetas: Sequence[NDArray[np.float64]], n_sig: int, s: FitSettings) -> float:
        """The selection criterion of ``thetas`` on the validation records (lower is better)."""
        if s.selection == "detection":
            q = self.energy_quantile(self.val, thetas, n_sig, s)
            if np.isfinite(q):
                return q
        return self.error(self.val, thetas, n_sig)

    def checks(self, theta: NDArray[np.float64], n_sig: int, s: FitSettings | None = None,
               ) -> tuple[float, float, float]:  # fmt: skip
        """Training and validation NRMSE of one network and (with ``s``) its :meth:`score`,
        from one free run over each record."""
        v, obj = self.val, self.objective(self.val, n_sig)
        yh = obj.predict(np.ascontiguousarray(theta))
        e_va, q = nrmse(v.y[obj.mask], yh[obj.mask]), np.nan
        if s is not None and s.selection == "detection":
            q = self._quantile(v, obj.mask, yh, s)
        return self.error(self.train, [theta], n_sig), e_va, q if np.isfinite(q) else e_va


@dataclass(frozen=True, eq=False)
class Candidate:
    """One final fit: its start, result, errors, stability and time (s, with its prefit).

    ``score`` is the selection criterion on the validation records (the
    validation NRMSE, or the window-energy quantile with
    ``selection="detection"``); ``n_sigmoids`` the fit's size.
    """

    start: int
    result: LMResult
    train_error: float
    val_error: float
    stable: bool
    seconds: float
    score: float = float("nan")
    n_sigmoids: int = 0


def prepare(
    u: ArrayLike | Sequence[ArrayLike],
    y: ArrayLike | Sequence[ArrayLike],
    u_val: ArrayLike | Sequence[ArrayLike] | None,
    y_val: ArrayLike | Sequence[ArrayLike] | None,
    orders: Orders,
    *,
    val_fraction: float,
    clip_margin: float,
    alpha: float,
    max_fit_samples: int | None = None,
) -> Problem:
    """Step 1: the training and validation records, the scaling and the ARX start.

    With ``max_fit_samples``, training records longer than that are fitted on
    :func:`bounded_pieces` of them (the validation records are used whole).
    """
    missing, other = ("y_val", "u_val") if y_val is None else ("u_val", "y_val")
    require((u_val is None) == (y_val is None), missing, f"given with '{other}', or neither", None)
    n_offered: int | None = None
    if u_val is None or y_val is None:
        tu, ty, vu, vy = split_holdout(u, y, val_fraction)
        n = sum(len(a) for a in (*tu, *vu))
        ok, long_enough = bool(vu and tu), "records long enough to hold out a validation part"
        require(ok, "u", long_enough, u, shown=f"{n} samples")
        if max_fit_samples is not None:
            n_offered = int(sum(len(a) for a in tu))
            tu, ty = bounded_pieces(tu, ty, max_fit_samples, orders.max_lag + 2)
        rec = as_records(tu, ty, orders)
        recv = as_records(vu, vy, orders, names=("u (held-out part)", "y (held-out part)"))
        source = f"last {100 * val_fraction:g} % of the samples"
    else:
        tr_u: ArrayLike | Sequence[ArrayLike] = u
        tr_y: ArrayLike | Sequence[ArrayLike] = y
        if max_fit_samples is not None:
            pu, py = as_pieces(u), as_pieces(y)
            n_offered = int(sum(len(a) for a in pu))
            if n_offered > max_fit_samples and len(pu) == len(py):
                tr_u, tr_y = bounded_pieces(pu, py, max_fit_samples, orders.max_lag + 2)
        rec = as_records(tr_u, tr_y, orders)
        recv = as_records(u_val, y_val, orders, names=("u_val", "y_val"))
        source = "given"
    x_raw, t = regressor_matrix(rec, orders)
    x_off = x_raw.mean(axis=0)
    x_scale = x_raw.std(axis=0)
    x_scale = np.where(x_scale > 1e-9, x_scale, 1.0)
    ylo, yhi = float(rec.y.min()), float(rec.y.max())
    span = max(yhi - ylo, 1e-6)
    scaling = Scaling(
        x_offset=np.ascontiguousarray(x_off),
        x_scale=np.ascontiguousarray(x_scale),
        y_low=ylo - clip_margin * span,
        y_high=yhi + clip_margin * span,
    )
    xs = (x_raw - x_off) / x_scale
    lin = arx_init(xs, t)
    direction = increment_direction(lin, orders, x_scale)
    n_offered = None if n_offered is None or n_offered <= rec.n_samples else n_offered
    return Problem(orders, scaling, rec, recv, xs, t, lin, direction, source, alpha, n_offered)


def run_analysis(
    xs: NDArray[np.float64], t: NDArray[np.float64], rng: np.random.Generator, report: Report
) -> AnalysisResult:
    """Step 2: the analysis network's table of basis families."""
    analysis = analyse(xs, t, rng)
    shares = [f"{r.family} {100 * r.share:.1f} %" for r in analysis.rows if r.share > 0]
    report("analysis: " + ", ".join(shares))
    extra = [f for f in analysis.dominant if f not in ("linear", "sigmoid")]
    if extra:
        report(
            f"analysis: {', '.join(extra)} also dominant; the synthesis network uses the "
            "linear neuron and sigmoid units, which approximate them"
        )
    return analysis


def sweep(
    p: Problem,
    grid: Sequence[int],
    rng: np.random.Generator,
    s: FitSettings,
    report: Report,
) -> tuple[list[CVPoint], dict[int, NDArray[np.float64]]]:
    """Step 3: the cross-validation sweep, growing one network through ``grid`` (ascending).

    Returns the curve and the fitted parameters of each size (warm starts for step 4).
    """
    curve: list[CVPoint] = []
    swept: dict[int, NDArray[np.float64]] = {}
    d = p.orders.n_regressors
    theta = p.lin.copy()
    n_cur = 0
    for n_sig in grid:
        new = random_units(p.xs, p.direction, n_sig - n_cur, rng, along=s.init_along, out_scale=0.0)
        theta = grow(theta, d, new)
        n_cur = n_sig
        res = levenberg_marquardt(
            p.objective(p.train, n_sig), theta, max_iter=s.sweep_iter, stall_tol=s.stall_tol
        )
        theta = res.x
        e_tr, e_va, _ = p.checks(theta, n_sig)
        curve.append(CVPoint(n_sig, e_tr, e_va))
        swept[n_sig] = theta
        report(f"N = {n_sig:2d}: train NRMSE {e_tr:.4f}, validation NRMSE {e_va:.4f}")
    return curve, swept


def choose_size(
    p: Problem,
    g: np.random.Generator,
    settings: FitSettings,
    n_sigmoids: int | str,
    grid: Sequence[int],
    cv_tol: float,
    report: Callable[[str], None],
) -> tuple[list[CVPoint], dict[int, NDArray[np.float64]], int]:
    """The sweep and the size it picks, or the given size (no sweep: an empty curve)."""
    if n_sigmoids != "auto":
        return [], {}, int(n_sigmoids)
    sizes = sorted(set(int(v) for v in grid))
    curve, swept = sweep(p, sizes, g, settings, report)
    return curve, swept, choose_n_sigmoids(curve, tol=cv_tol)


def final_fits(
    p: Problem,
    n_sig: int,
    warm: NDArray[np.float64] | None,
    rng: np.random.Generator,
    s: FitSettings,
    report: Report,
    *,
    first: int = 0,
) -> list[Candidate]:
    """Step 4: fit size ``n_sig`` from each start; stable fits first, then by the criterion.

    The starts are ``warm`` (the sweep's fit of this size, when there is one)
    and fresh initialisations up to ``n_starts`` (one without sigmoid units,
    where every start is the same ARX fit); a fresh start is first fitted on
    the one-step error for ``prefit_iter`` steps. Starts are numbered from
    ``first``.
    """
    d = p.orders.n_regressors
    starts = [] if warm is None else [warm]
    n_fresh = s.n_starts - len(starts) if n_sig > 0 else (0 if starts else 1)
    for _ in range(max(n_fresh, 0)):
        units = random_units(p.xs, p.direction, n_sig, rng, along=s.init_along)
        starts.append(grow(p.lin.copy(), d, units))
    out = []
    for i, th in enumerate(starts):
        t0 = time.perf_counter()
        fresh = not (i == 0 and warm is not None)
        if fresh and s.prefit_iter > 0 and n_sig > 0:
            one_step = p.objective(p.train, n_sig, free=False)
            th = levenberg_marquardt(one_step, th, max_iter=s.prefit_iter).x
        res = levenberg_marquardt(
            p.objective(p.train, n_sig), th, max_iter=s.max_iter, stall_tol=s.stall_tol
        )
        seconds = time.perf_counter() - t0
        e_tr, e_va, score = p.checks(res.x, n_sig, s)
        stable = probe_stable(res.x, p.orders, p.scaling, p.train, n_sig)
        out.append(Candidate(first + i, res, e_tr, e_va, stable, seconds, score, n_sig))
        extra = f", validation q{100 * s.selection_quantile:g} energy {score:.3g}"
        report(
            f"final fit {first + i + 1} (N = {n_sig}): train NRMSE {e_tr:.4f}, "
            f"validation NRMSE {e_va:.4f}"
            + (extra if s.selection == "detection" else "")
            + ("" if stable else " (unstable, discarded)")
        )
    out.sort(key=rank_key)
    return out


def rank_key(c: Candidate) -> tuple[bool, float, float]:
    """Stable fits first, then by the selection criterion, then by validation NRMSE."""
    score = c.score if np.isfinite(c.score) else c.val_error
    return (not c.stable, score, c.val_error)


def candidate_pool(
    p: Problem,
    n_sig: int,
    warm: NDArray[np.float64] | None,
    n_large: int,
    rng: np.random.Generator,
    s: FitSettings,
    report: Report,
) -> list[Candidate]:
    """Step 4 with the pool of ``selection``: the final fits of ``n_sig``, ranked.

    With ``selection="detection"`` and ``selection_starts > 0``, that many
    fresh starts of size ``n_large`` (the largest size of the grid) join the
    pool; the best fit decides the size, and only fits of its size follow it
    (an ensemble averages networks of one size).
    """
    ranked = final_fits(p, n_sig, warm, rng, s, report)
    if s.selection != "detection" or s.selection_starts <= 0 or n_large <= 0:
        return ranked
    more = final_fits(
        p, n_large, None, rng, replace(s, n_starts=s.selection_starts), report, first=len(ranked)
    )
    pool = sorted([*ranked, *more], key=rank_key)
    size = pool[0].n_sigmoids
    return [c for c in pool if c.n_sigmoids == size] + [c for c in pool if c.n_sigmoids != size]


def ensemble(
    p: Problem,
    ranked: Sequence[Candidate],
    n_sig: int,
    n_average: int,
    report: Report,
    settings: FitSettings | None = None,
) -> tuple[list[NDArray[np.float64]], float, float]:
    """Step 5: the members of the average, and its training and validation NRMSE.

    Forward selection: the best fit is a member; when it is stable, the other
    stable fits of its size, in rank order, join while the average then scores
    at least as well by the selection criterion of ``settings`` (validation
    NRMSE without them; at most ``n_average`` members).
    """
    best = ranked[0]
    members = [best.result.x]
    e_tr, e_va = best.train_error, best.val_error
    if not best.stable or n_average <= 1:
        return members, e_tr, e_va
    score = best.val_error if settings is None else best.score
    for c in ranked[1:]:
        if len(members) >= n_average or not c.stable or c.n_sigmoids != best.n_sigmoids:
            break
        trial_set = [*members, c.result.x]
        if settings is None:
            trial = p.error(p.val, trial_set, n_sig)
        else:
            trial = p.score(trial_set, n_sig, settings)
        if trial <= score:
            members.append(c.result.x)
            score = trial
    if len(members) > 1:
        e_tr = p.error(p.train, members, n_sig)
        e_va = p.error(p.val, members, n_sig)
    report(
        f"average of {len(members)} fits: validation NRMSE {e_va:.4f} "
        f"(best single {best.val_error:.4f})"
    )
    return members, e_tr, e_va


def summarise(
    p: Problem,
    ranked: Sequence[Candidate],
    members: NDArray[np.float64],
    n_sig: int,
    errors: tuple[float, float],
    curve: tuple[CVPoint, ...],
    times: FitTimes,
    *,
    seed: int | None,
    swept: bool,
    cv_tol: float,
    settings: FitSettings | None = None,
    order_search: tuple[OrderTrial, ...] = (),
) -> FitResult:
    """The :class:`FitResult` of a finished fit: ``members`` (best first) and their
    ensemble's training and validation ``errors``."""
    best = ranked[0]
    slopes = max_output_slopes(members, p.xs, p.orders, p.scaling, n_sig)
    y_val, yhat_val = p.prediction(p.val, list(members), n_sig)
    selection = "nrmse" if settings is None else settings.selection
    q = None
    if settings is not None and selection == "detection":
        qv = p.energy_quantile(p.val, list(members), n_sig, settings)
        q = float(qv) if np.isfinite(qv) else None
    return FitResult(
        n_train=int(p.train.n_samples),
        n_train_offered=p.n_offered,
        n_val=int(p.val.n_samples),
        train_segments=int(p.train.starts.size),
        validation=p.validation,
        seed=seed,
        train_nrmse=float(errors[0]),
        validation_nrmse=float(errors[1]),
        validation_fit_pct=fit_percent(y_val, yhat_val),
        n_members=int(members.shape[0]),
        best_single_validation_nrmse=float(best.val_error),
        stable=bool(best.stable),
        max_abs_output_slope=float(np.max(np.sum(np.abs(slopes), axis=1))),
        lm_status=best.result.status,
        lm_iterations=int(best.result.n_iter),
        chosen_start=int(best.start),
        n_starts=len(ranked),
        n_lm_fits=(len(curve) if swept else 0) + len(ranked),
        cv_tol=cv_tol,
        seconds=times,
        cv_curve=curve,
        selection=selection,
        validation_energy_quantile=q,
        order_search=order_search,
    )
