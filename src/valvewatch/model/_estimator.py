"""The paper's neural predictor as an estimator: :class:`NarxPredictor`."""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import NotFittedError, ParameterError, check_param
from .._rng import RngLike, as_generator
from ..training._cv import CVPoint, choose_n_sigmoids
from ..training._lm import levenberg_marquardt
from ..training._records import Records, as_records, regressor_matrix
from ..training._through_time import OutputError, Scaling
from ._analysis import AnalysisResult, analyse
from ._network import Orders, forward, free_run_batch, n_params, output_slopes
from ._synthesis import arx_init, grow, increment_direction, random_units

__all__ = ["NarxPredictor"]

logger = logging.getLogger(__name__)

Mode = Literal["free-run", "one-step"]


def _is_int(v: object) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool)


def _split_holdout(
    u: ArrayLike | Sequence[ArrayLike],
    y: ArrayLike | Sequence[ArrayLike],
    fraction: float,
) -> tuple[
    list[NDArray[np.float64]],
    list[NDArray[np.float64]],
    list[NDArray[np.float64]],
    list[NDArray[np.float64]],
]:
    """Hold out the last ``fraction`` of the samples (the tail of the last records)."""
    ua = u if isinstance(u, list | tuple) else list(np.atleast_2d(np.asarray(u, dtype=float)))
    ya = y if isinstance(y, list | tuple) else list(np.atleast_2d(np.asarray(y, dtype=float)))
    ua = [np.asarray(a, dtype=np.float64) for a in ua]
    ya = [np.asarray(a, dtype=np.float64) for a in ya]
    total = sum(a.size for a in ua)
    want = round(fraction * total)
    tu, ty = list(ua), list(ya)
    vu: list[NDArray[np.float64]] = []
    vy: list[NDArray[np.float64]] = []
    while want > 0 and tu:
        a, b = tu.pop(), ty.pop()
        if a.size <= want or (a.size - want) < 0.1 * a.size:
            vu.insert(0, a)
            vy.insert(0, b)
            want -= a.size
        else:
            cut = a.size - want
            tu.append(a[:cut])
            ty.append(b[:cut])
            vu.insert(0, a[cut:])
            vy.insert(0, b[cut:])
            want = 0
    return tu, ty, vu, vy


class NarxPredictor:
    """Recurrent NARX predictor of a valve: the paper's analysis and synthesis networks.

    The model predicts the stem position from lagged inputs and its own
    lagged predictions (free-run, parallel mode)::

        yhat[k] = clip(b + w . xs[k] + sum_j v_j tanh(a_j . xs[k] + c_j), y_low, y_high)

    with ``xs[k]`` the standardised regressors ``u[k-nk] .. u[k-nk-nb+1]``,
    ``du[k-nk] .. du[k-nk-n_du+1]`` and ``yhat[k-1] .. yhat[k-na]``. ``fit``
    runs the analysis step (ranks basis families), then the synthesis step:
    one linear neuron plus ``N`` sigmoids trained by Levenberg-Marquardt on
    the free-run output error, with the Jacobian propagated through the
    recurrence, ``N`` chosen by cross-validation when ``n_sigmoids="auto"``.

    Parameters
    ----------
    na : int
        Number of lagged outputs (>= 1).
    nb : int
        Number of lagged inputs (>= 1).
    n_sigmoids : int or "auto"
        Number of sigmoid units, or ``"auto"`` to choose it from ``sigmoid_grid``
        by cross-validation (see :func:`valvewatch.training.choose_n_sigmoids`).
    nk : int
        Input delay, samples (default 1: ``u[k-1]`` drives ``y[k]``, the
        simulator's timing).
    n_du : int
        Number of lagged input increments among the regressors (default 0).
    sigmoid_grid : sequence of int
        Sizes tried by the cross-validation sweep.
    n_starts : int
        Initialisations of the final fit (the sweep's model counts as one).
    n_average : int
        Largest size of an ensemble of final fits (default 1: the single best
        fit; at most ``n_starts`` members are possible). The best stable fit
        is a member; the other stable fits, in order of validation error, join
        while the average of the members' free-run predictions validates at
        least as well with them as without. Each member runs its own
        recurrence on its own past predictions; ``predict`` returns the mean
        of the members' outputs.
    max_iter : int
        Levenberg-Marquardt steps of each final free-run fit.
    sweep_iter : int
        Levenberg-Marquardt steps of each size in the sweep.
    prefit_iter : int
        One-step (equation-error) steps before the free-run fit of a fresh start.
    alpha : float
        Weight decay on the sigmoid parameters (relative to the mean squared error).
    cv_tol : float
        Tolerance of the cross-validation rule: sizes whose validation error is
        within this fraction of the best are candidates, and the one whose
        training and validation errors are closest to equal is chosen.
    val_fraction : float
        Fraction of the samples held out for validation when ``fit`` gets no
        validation record (the end of the data).
    clip_margin : float
        The output is clipped to the training output range widened by this
        fraction of its span on each side.
    init_along : float
        Fraction of new sigmoid units started along the ARX increment direction
        (the rest in random directions); see :mod:`valvewatch.model._synthesis`.
    analysis : bool
        Run the analysis step.
    rng : numpy.random.Generator, int or None
        Source of the random initialisations and of the analysis units.

    Attributes
    ----------
    n_sigmoids_ : int
        The number of sigmoid units used.
    analysis_ : AnalysisResult or None
        Table of basis families and their shares.
    cv_curve_ : list of (int, float, float)
        ``(N, train_error, val_error)``, free-run NRMSE, for each size tried.
    theta_ : ndarray
        Network parameters (layout in :mod:`valvewatch.model._network`) of the
        best final fit.
    members_ : ndarray of shape (n_members, n_params)
        Parameters of every ensemble member, best first (``members_[0]`` is
        ``theta_``; one row unless ``n_average > 1``).
    orders_ : Orders
        Regressor orders.
    scaling_ : Scaling
        Regressor standardisation and output clip range.
    training_ : dict
        Training summary (JSON-serialisable); saved in the model file.
    detector_ : dict or None
        Free slot for a detector calibrated on this model (JSON-serialisable);
        saved and loaded verbatim.

    Examples
    --------
    >>> import numpy as np
    >>> from valvewatch.excitation import band_limited_uniform
    >>> from valvewatch.valve import simulate
    >>> u = band_limited_uniform(1500, rng=1)
    >>> y = simulate(u)
    >>> m = NarxPredictor(n_sigmoids=4, n_starts=1, rng=0).fit(u, y)
    >>> yhat = m.predict(u, y_init=y[0])
    >>> bool(np.sqrt(np.mean((y - yhat) ** 2)) / y.std() < 0.05)
    True
    """

    def __init__(
        self,
        na: int = 1,
        nb: int = 1,
        n_sigmoids: int | Literal["auto"] = "auto",
        *,
        nk: int = 1,
        n_du: int = 0,
        sigmoid_grid: Sequence[int] = (0, 2, 4, 6, 8, 10, 12),
        n_starts: int = 3,
        n_average: int = 1,
        max_iter: int = 100,
        sweep_iter: int = 40,
        prefit_iter: int = 30,
        stall_tol: float = 0.0,
        alpha: float = 0.0,
        cv_tol: float = 0.05,
        val_fraction: float = 0.25,
        clip_margin: float = 0.1,
        init_along: float = 1.0,
        analysis: bool = True,
        rng: RngLike = 0,
    ) -> None:
        self.na = na
        self.nb = nb
        self.n_sigmoids = n_sigmoids
        self.nk = nk
        self.n_du = n_du
        self.sigmoid_grid = sigmoid_grid
        self.n_starts = n_starts
        self.n_average = n_average
        self.max_iter = max_iter
        self.sweep_iter = sweep_iter
        self.prefit_iter = prefit_iter
        self.stall_tol = stall_tol
        self.alpha = alpha
        self.cv_tol = cv_tol
        self.val_fraction = val_fraction
        self.clip_margin = clip_margin
        self.init_along = init_along
        self.analysis = analysis
        self.rng = rng
        self.detector_: dict[str, Any] | None = None

    # ------------------------------------------------------------------ checks
    def _check_params(self) -> Orders:
        name = "NarxPredictor"
        ns = self.n_sigmoids
        check_param(
            name,
            "n_sigmoids",
            ns == "auto" or (_is_int(ns) and 0 <= int(ns) <= 200),
            "'auto' or an integer 0..200",
            ns,
        )
        grid = list(self.sigmoid_grid)
        check_param(
            name,
            "sigmoid_grid",
            bool(grid) and all(_is_int(g) and 0 <= g <= 200 for g in grid),
            "a non-empty sequence of integers 0..200",
            self.sigmoid_grid,
        )
        for p in ("n_starts", "n_average", "max_iter", "sweep_iter"):
            v = getattr(self, p)
            check_param(name, p, _is_int(v) and v >= 1, "a positive integer", v)
        check_param(
            name,
            "prefit_iter",
            _is_int(self.prefit_iter) and self.prefit_iter >= 0,
            "an integer >= 0",
            self.prefit_iter,
        )
        for p in ("alpha", "cv_tol", "clip_margin"):
            v = getattr(self, p)
            check_param(
                name,
                p,
                isinstance(v, int | float) and np.isfinite(v) and v >= 0,
                "a number >= 0",
                v,
            )
        check_param(
            name,
            "init_along",
            isinstance(self.init_along, int | float) and 0 <= self.init_along <= 1,
            "a fraction in [0, 1]",
            self.init_along,
        )
        check_param(
            name,
            "val_fraction",
            isinstance(self.val_fraction, int | float) and 0 < self.val_fraction < 1,
            "a fraction in (0, 1)",
            self.val_fraction,
        )
        return Orders(na=self.na, nb=self.nb, nk=self.nk, n_du=self.n_du)

    def _require_fitted(self) -> None:
        if not hasattr(self, "theta_"):
            raise NotFittedError(
                "This NarxPredictor is not fitted yet; call 'fit' or load a model file first."
            )

    # --------------------------------------------------------------------- fit
    def fit(
        self,
        u: ArrayLike | Sequence[ArrayLike],
        y: ArrayLike | Sequence[ArrayLike],
        u_val: ArrayLike | Sequence[ArrayLike] | None = None,
        y_val: ArrayLike | Sequence[ArrayLike] | None = None,
    ) -> NarxPredictor:
        """Identify the predictor from healthy input/output records.

        Parameters
        ----------
        u, y : array_like of shape (n,) or (n_records, n), or lists of 1-D arrays
            Normalised input and measured output (0..1). A list holds separate
            segments (a gap splits a record): no recurrence runs across them.
        u_val, y_val : same forms, optional
            Validation record(s) for the cross-validation and the choice among
            initialisations. Without them the last ``val_fraction`` of the
            samples is held out (and not trained on).

        Returns
        -------
        NarxPredictor
            ``self``, fitted.
        """
        t_start = time.perf_counter()
        orders = self._check_params()
        g = as_generator(self.rng)
        seed_note = self.rng if _is_int(self.rng) else None
        if (u_val is None) != (y_val is None):
            raise ParameterError("Give both 'u_val' and 'y_val', or neither.")
        if u_val is None:
            tu, ty, vu, vy = _split_holdout(u, y, float(self.val_fraction))
            if not vu or not tu:
                raise ParameterError("The data are too short to hold out a validation part.")
            rec = as_records(tu, ty, orders)
            recv = as_records(vu, vy, orders, names=("u (held-out part)", "y (held-out part)"))
            val_source = f"last {100 * self.val_fraction:g} % of the samples"
        else:
            rec = as_records(u, y, orders)
            recv = as_records(u_val, y_val, orders, names=("u_val", "y_val"))  # type: ignore[arg-type]
            val_source = "given"

        x_raw, t = regressor_matrix(rec, orders)
        x_off = x_raw.mean(axis=0)
        x_scale = x_raw.std(axis=0)
        x_scale = np.where(x_scale > 1e-9, x_scale, 1.0)
        ylo, yhi = float(rec.y.min()), float(rec.y.max())
        span = max(yhi - ylo, 1e-6)
        scaling = Scaling(
            x_offset=np.ascontiguousarray(x_off),
            x_scale=np.ascontiguousarray(x_scale),
            y_low=ylo - self.clip_margin * span,
            y_high=yhi + self.clip_margin * span,
        )
        xs = (x_raw - x_off) / x_scale
        d = orders.n_regressors

        t0 = time.perf_counter()
        analysis = analyse(xs, t, g) if self.analysis else None
        t_analysis = time.perf_counter() - t0
        if analysis is not None:
            logger.info(
                "analysis: %s",
                ", ".join(
                    f"{r.family} {100 * r.share:.1f} %" for r in analysis.rows if r.share > 0
                ),
            )
            extra = [f for f in analysis.dominant if f not in ("linear", "sigmoid")]
            if extra:
                logger.info(
                    "analysis: %s also dominant; the synthesis network uses the linear neuron "
                    "and sigmoid units, which approximate them",
                    ", ".join(extra),
                )

        lin = arx_init(xs, t)
        dirv = increment_direction(lin, orders, x_scale)
        y_std_tr = float(np.std(rec.y[rec.scored(orders.max_lag)])) or 1.0
        y_std_val = float(np.std(recv.y[recv.scored(orders.max_lag)])) or 1.0

        def objective(r: Records, n_sig: int, free: bool = True) -> OutputError:
            return OutputError(r, orders, scaling, n_sig, free_run=free, alpha=self.alpha)

        def errors(theta: NDArray[np.float64], n_sig: int) -> tuple[float, float]:
            return (
                objective(rec, n_sig).rms(theta) / y_std_tr,
                objective(recv, n_sig).rms(theta) / y_std_val,
            )

        def mean_rms(r: Records, thetas: list[NDArray[np.float64]], n_sig: int) -> float:
            obj = objective(r, n_sig)
            yh = np.mean([obj.predict(np.ascontiguousarray(th)).copy() for th in thetas], axis=0)
            e = yh[obj.mask] - r.y[obj.mask]
            return float(np.sqrt(np.mean(e * e)))

        # ---- cross-validation sweep (growing the network, warm-started)
        t0 = time.perf_counter()
        auto = self.n_sigmoids == "auto"
        grid = sorted(set(int(v) for v in self.sigmoid_grid)) if auto else [int(self.n_sigmoids)]
        curve: list[CVPoint] = []
        swept: dict[int, NDArray[np.float64]] = {}
        n_lm = 0
        if auto:
            theta = lin.copy()
            n_cur = 0
            for n_sig in grid:
                theta = grow(
                    theta,
                    d,
                    random_units(xs, dirv, n_sig - n_cur, g, along=self.init_along, out_scale=0.0),
                )
                n_cur = n_sig
                res = levenberg_marquardt(
                    objective(rec, n_sig), theta, max_iter=self.sweep_iter, stall_tol=self.stall_tol
                )
                n_lm += 1
                theta = res.x
                e_tr, e_va = errors(theta, n_sig)
                curve.append(CVPoint(n_sig, e_tr, e_va))
                swept[n_sig] = theta
                logger.info("N = %2d: train NRMSE %.4f, validation NRMSE %.4f", n_sig, e_tr, e_va)
            n_best = choose_n_sigmoids(curve, tol=self.cv_tol)
        else:
            n_best = grid[0]
        t_sweep = time.perf_counter() - t0

        # ---- final fit: several initialisations, keep the best stable one on validation
        t0 = time.perf_counter()
        starts: list[NDArray[np.float64]] = []
        if n_best in swept:
            starts.append(swept[n_best])
        n_fresh = self.n_starts - len(starts) if n_best > 0 else (0 if starts else 1)
        for _ in range(max(n_fresh, 0)):
            starts.append(
                grow(lin.copy(), d, random_units(xs, dirv, n_best, g, along=self.init_along))
            )
        candidates = []
        t_lm_fits = []
        for i, th0 in enumerate(starts):
            t1 = time.perf_counter()
            th = th0
            fresh = not (i == 0 and n_best in swept)
            if fresh and self.prefit_iter > 0 and n_best > 0:
                th = levenberg_marquardt(
                    objective(rec, n_best, free=False), th, max_iter=self.prefit_iter
                ).x
            res = levenberg_marquardt(
                objective(rec, n_best), th, max_iter=self.max_iter, stall_tol=self.stall_tol
            )
            n_lm += 1
            t_lm_fits.append(time.perf_counter() - t1)
            e_tr, e_va = errors(res.x, n_best)
            stable = self._probe_stable(res.x, orders, scaling, rec, n_best)
            candidates.append((not stable, e_va, e_tr, i, res))
            logger.info(
                "final fit %d/%d (N = %d): train NRMSE %.4f, validation NRMSE %.4f%s",
                i + 1,
                len(starts),
                n_best,
                e_tr,
                e_va,
                "" if stable else " (unstable, discarded)",
            )
        candidates.sort(key=lambda c: (c[0], c[1]))
        unstable, e_va, e_tr, which, best_res = candidates[0]
        e_va_single = e_va
        members = [best_res.x]
        if not unstable and self.n_average > 1:
            # forward selection: in order of validation error, a stable fit joins
            # the average when the average then validates at least as well
            for c in candidates[1:]:
                if len(members) >= self.n_average or c[0]:
                    break
                trial = mean_rms(recv, [*members, c[4].x], n_best) / y_std_val
                if trial <= e_va:
                    members.append(c[4].x)
                    e_va = trial
            if len(members) > 1:
                e_tr = mean_rms(rec, members, n_best) / y_std_tr
            logger.info(
                "average of %d fits: validation NRMSE %.4f (best single %.4f)",
                len(members),
                e_va,
                e_va_single,
            )
        t_final = time.perf_counter() - t0
        if not auto:
            curve = [CVPoint(n_best, e_tr, e_va)]

        self.orders_ = orders
        self.scaling_ = scaling
        self.n_sigmoids_ = int(n_best)
        self.theta_ = np.ascontiguousarray(best_res.x)
        self.members_ = np.ascontiguousarray(np.vstack(members))
        self.analysis_: AnalysisResult | None = analysis
        self.cv_curve_ = [p.as_tuple() for p in curve]
        slopes = self._output_slopes(xs)
        self.training_: dict[str, Any] = {
            "n_train": int(rec.n_samples),
            "n_val": int(recv.n_samples),
            "train_segments": int(rec.starts.size),
            "validation": val_source,
            "seed": seed_note,
            "train_nrmse": float(e_tr),
            "val_nrmse": float(e_va),
            "val_fit_pct": float(100.0 * (1.0 - e_va)),
            "n_members": len(members),
            "best_single_val_nrmse": float(e_va_single),
            "stable": bool(not unstable),
            "max_abs_output_slope": float(np.max(np.sum(np.abs(slopes), axis=1))),
            "lm_status": best_res.status,
            "lm_iterations": int(best_res.n_iter),
            "chosen_start": int(which),
            "n_starts": len(starts),
            "n_lm_fits": n_lm,
            "cv_tol": float(self.cv_tol),
            "seconds": {
                "analysis": t_analysis,
                "sweep": t_sweep,
                "final": t_final,
                "lm_fits": t_lm_fits,
                "total": time.perf_counter() - t_start,
            },
        }
        return self

    def _output_slopes(self, xs: NDArray[np.float64]) -> NDArray[np.float64]:
        """Slopes of each member's output map on its lagged outputs; the largest magnitude."""
        o = self.orders_
        best = np.zeros((xs.shape[0], o.na))
        out = np.empty((xs.shape[0], o.na))
        for th in self._members():
            output_slopes(
                th,
                np.ascontiguousarray(xs),
                self.scaling_.x_scale,
                o.nb + o.n_du,
                o.na,
                self.n_sigmoids_,
                out,
            )
            pick = np.sum(np.abs(out), axis=1) > np.sum(np.abs(best), axis=1)
            best[pick] = out[pick]
        return best

    def _members(self) -> NDArray[np.float64]:
        """Parameter rows of the ensemble members (the single fit for older objects)."""
        m = getattr(self, "members_", None)
        return np.atleast_2d(self.theta_) if m is None or m.shape[0] < 2 else m

    @staticmethod
    def _probe_stable(
        theta: NDArray[np.float64],
        orders: Orders,
        scaling: Scaling,
        rec: Records,
        n_sig: int,
        hold: int = 150,
    ) -> bool:
        """Free-run under held inputs across the training range: no oscillation, no runaway.

        A staircase of held levels (2nd..98th percentile of the training
        input, up, down and interleaved, ``hold`` samples each) is run in
        free-run. The model is *stable* when every output is finite and, at
        the end of every hold, (a) the output does not oscillate: over the
        last 50 samples either its peak-to-peak is below 0.2 % of the output
        span or its increments change sign at most twice (a slow monotone
        approach to rest is allowed; the paper's valve itself creeps to rest
        inside its friction band), and (b) it has not run into the output
        clip, which lies outside everything seen in training.
        """
        lo, hi = np.quantile(rec.u, [0.02, 0.98])
        levels = np.linspace(lo, hi, 8)
        seq = np.concatenate([levels, levels[::-1], levels[::2], levels[1::2][::-1]])
        u = np.repeat(seq, hold)[None, :]
        lag = orders.max_lag
        y0 = np.full((1, lag), float(np.clip(seq[0], scaling.y_low, scaling.y_high)))
        out = np.empty_like(u)
        free_run_batch(
            theta, u, y0, orders.na, orders.nb, orders.nk, orders.n_du,
            scaling.x_offset, scaling.x_scale, scaling.y_low, scaling.y_high, n_sig, out,
        )  # fmt: skip
        if not np.all(np.isfinite(out)):
            return False
        span = scaling.y_high - scaling.y_low
        tails = out[0].reshape(-1, hold)[:, -50:]
        ptp = tails.max(axis=1) - tails.min(axis=1)
        steps = np.diff(tails, axis=1)
        sig = np.where(np.abs(steps) > 1e-6 * span, np.sign(steps), 0.0)
        changes = np.array([np.count_nonzero(np.diff(r[r != 0])) for r in sig])
        oscillating = (ptp > 0.002 * span) & (changes > 2)
        margin = 1e-9 * span
        at_clip = (tails[:, -1] <= scaling.y_low + margin) | (
            tails[:, -1] >= scaling.y_high - margin
        )
        return bool(not np.any(oscillating) and not np.any(at_clip))

    # ----------------------------------------------------------------- predict
    def _initial_state(
        self,
        u2: NDArray[np.float64],
        y2: NDArray[np.float64] | None,
        y_init: ArrayLike | None,
    ) -> NDArray[np.float64]:
        lag = self.orders_.max_lag
        nb_, n = u2.shape
        s = self.scaling_
        if y_init is not None:
            yi = np.asarray(y_init, dtype=np.float64)
            if yi.ndim == 0:
                out = np.full((nb_, lag), float(yi))
            elif yi.shape == (lag,):
                out = np.broadcast_to(yi, (nb_, lag)).copy()
            elif yi.shape == (nb_, lag):
                out = yi.copy()
            elif lag == 1 and yi.shape == (nb_,):
                out = yi.reshape(nb_, 1).copy()
            else:
                raise ParameterError(
                    f"The 'y_init' argument must be a scalar, shape ({lag},) or "
                    f"({nb_}, {lag}) for this model (max lag {lag}). Got shape {yi.shape}."
                )
            if not np.all(np.isfinite(out)):
                raise ParameterError("The 'y_init' argument contains NaN or infinite values.")
            return np.ascontiguousarray(out)
        m = min(lag, n)
        src = y2 if y2 is not None else u2
        out = np.empty((nb_, lag))
        out[:, :m] = src[:, :m]
        if m < lag:
            out[:, m:] = src[:, m - 1 : m]
        if y2 is None:
            out = np.clip(out, s.y_low, s.y_high)
        return np.ascontiguousarray(out)

    def predict(
        self,
        u: ArrayLike,
        y: ArrayLike | None = None,
        *,
        y_init: ArrayLike | None = None,
        mode: Mode = "free-run",
    ) -> NDArray[np.float64]:
        """Predict the output for input ``u``.

        Parameters
        ----------
        u : array_like of shape (n,) or (batch, n)
            Normalised input.
        y : array_like of the shape of ``u``, optional
            Measured output. Required for ``mode="one-step"``; in free-run mode
            only its first ``max_lag`` samples are used, as the initial state
            (when ``y_init`` is not given).
        y_init : float or array_like of shape (max_lag,) or (batch, max_lag), optional
            The outputs that start the free-run recurrence: ``yhat[k] =
            y_init[k]`` for ``k < max_lag`` (oldest first), the recurrence
            runs from ``k = max_lag``. For ``max_lag == 1`` a shape (batch,)
            is accepted too. Default: the first ``max_lag`` samples of ``y``
            if given, else of ``u`` clipped to the output range (a valve at
            rest at its first demand, as the simulator starts).
        mode : {"free-run", "one-step"}
            Free-run (parallel: the model feeds back its own predictions) or
            one-step-ahead (series-parallel: the lagged outputs are ``y``).

        Returns
        -------
        ndarray of the shape of ``u``
            Predicted output (normalised). The first ``max_lag`` samples are
            the initial state.
        """
        self._require_fitted()
        if mode not in ("free-run", "one-step"):
            raise ParameterError(
                f"The 'mode' parameter of predict must be 'free-run' or 'one-step'. Got {mode!r}."
            )
        ua = np.asarray(u, dtype=np.float64)
        if ua.ndim not in (1, 2) or ua.shape[-1] == 0:
            raise ParameterError(
                f"The 'u' argument must have shape (n,) or (batch, n), n >= 1. Got {ua.shape}."
            )
        if not np.all(np.isfinite(ua)):
            raise ParameterError("The 'u' argument contains NaN or infinite values.")
        single = ua.ndim == 1
        u2 = np.ascontiguousarray(np.atleast_2d(ua))
        y2 = None
        if y is not None:
            ya = np.asarray(y, dtype=np.float64)
            if ya.shape != ua.shape:
                raise ParameterError(
                    f"The 'y' argument must have the shape of 'u' {ua.shape}. Got {ya.shape}."
                )
            if not np.all(np.isfinite(ya)):
                raise ParameterError("The 'y' argument contains NaN or infinite values.")
            y2 = np.ascontiguousarray(np.atleast_2d(ya))
        o, s = self.orders_, self.scaling_
        if mode == "one-step":
            if y2 is None:
                raise ParameterError("predict(mode='one-step') needs the measured output 'y'.")
            nb_, n = u2.shape
            uf, yf = u2.ravel(), y2.ravel()
            starts = np.arange(nb_, dtype=np.int64) * n
            stops = starts + n
            out = np.empty(uf.size)
            acc = np.zeros(uf.size)
            for th in self._members():
                forward(
                    th, uf, yf, starts, stops, o.na, o.nb, o.nk, o.n_du,
                    s.x_offset, s.x_scale, s.y_low, s.y_high, self.n_sigmoids_,
                    False, False, out, np.empty((0, 0)),
                )  # fmt: skip
                acc += out
            res = (acc / len(self._members())).reshape(u2.shape)
        else:
            y0 = self._initial_state(u2, y2, y_init)
            out2 = np.empty_like(u2)
            res = np.zeros_like(u2)
            for th in self._members():
                free_run_batch(
                    th, u2, y0, o.na, o.nb, o.nk, o.n_du,
                    s.x_offset, s.x_scale, s.y_low, s.y_high, self.n_sigmoids_, out2,
                )  # fmt: skip
                res += out2
            res /= len(self._members())
            if u2.shape[1] < y0.shape[1]:
                res[:] = y0[:, : u2.shape[1]]
        return res[0] if single else res

    def score(self, u: ArrayLike, y: ArrayLike, *, mode: Mode = "free-run") -> float:
        """Fit %, ``100 (1 - ||y - yhat|| / ||y - mean(y)||)``, over the predicted samples."""
        ya = np.asarray(y, dtype=np.float64)
        yhat = self.predict(u, ya, mode=mode)
        lag = self.orders_.max_lag
        e = (ya - yhat)[..., lag:]
        c = ya[..., lag:] - np.mean(ya[..., lag:], axis=-1, keepdims=True)
        return float(
            100.0 * (1.0 - float(np.linalg.norm(e)) / max(float(np.linalg.norm(c)), 1e-300))
        )

    @property
    def max_lag_(self) -> int:
        """Samples of history (measured outputs) that start the free-run recurrence."""
        self._require_fitted()
        return self.orders_.max_lag

    @property
    def n_init_(self) -> int:
        """Number of measured outputs ``y_init`` that start the recurrence (``max_lag_``).

        The name used by :func:`valvewatch.detection.start_samples`.
        """
        return self.max_lag_

    # ------------------------------------------------------------------ files
    @property
    def n_params_(self) -> int:
        """Number of parameters, over all ensemble members."""
        self._require_fitted()
        return len(self._members()) * n_params(self.orders_.n_regressors, self.n_sigmoids_)

    def save(self, path: str | Path) -> Path:
        """Write the model to a JSON file (see :func:`valvewatch.model.save_model`)."""
        from ._io import save_model

        return save_model(self, path)

    def __repr__(self) -> str:
        n = getattr(self, "n_sigmoids_", self.n_sigmoids)
        return (
            f"NarxPredictor(na={self.na}, nb={self.nb}, n_sigmoids={n!r}, nk={self.nk}, "
            f"n_du={self.n_du})"
        )
