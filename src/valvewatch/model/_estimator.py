"""The paper's neural predictor as an estimator: :class:`NarxPredictor`."""

from __future__ import annotations

import dataclasses
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, NotFittedError, ParameterError
from .._rng import RngLike, as_generator
from ..training import CVPoint
from ._analysis import AnalysisResult
from ._fit import (
    FitSettings,
    candidate_pool,
    choose_size,
    ensemble,
    prepare,
    run_analysis,
    summarise,
)
from ._io import ModelState, read_model_file, write_model_file
from ._many import FreeRun
from ._network import Orders, n_params
from ._orders import choose_orders, with_extra
from ._params import NARX_CONSTRAINTS, Constraint, Parameters, check_params, is_int
from ._prediction import Network
from ._records import n_extra_of
from ._result import Clock, FitResult, OrderTrial
from ._signals import (
    Mode,
    fit_signals,
    free_run_blocks_with,
    free_runner_with,
    predict_with,
    score_with,
)

__all__ = ["NarxPredictor"]

logger = logging.getLogger(__name__)

Progress = Callable[[str], None]

#: Default of ``max_fit_samples``: training records up to this are fitted on whole.
MAX_FIT_SAMPLES = 30_000


class NarxPredictor(Parameters):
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
    na : int or "auto"
        Number of lagged outputs (>= 1). ``"auto"`` (for any of ``na``,
        ``nb``, ``nk``, ``n_du``): chosen by :func:`valvewatch.model.select_orders`
        from a cheap fit of each candidate on the training records, scored by
        its free-run NRMSE on the validation records; the others stay fixed.
        The search is in ``fit_result_.order_search``.
    nb : int or "auto"
        Number of lagged inputs (>= 1).
    n_sigmoids : int or "auto"
        Number of sigmoid units, or ``"auto"`` to choose it from ``sigmoid_grid``
        by cross-validation (see :func:`valvewatch.training.choose_n_sigmoids`).
    nk : int or "auto"
        Input delay, samples (default 1: ``u[k-1]`` drives ``y[k]``, the
        simulator's timing).
    n_du : int or "auto"
        Number of lagged input increments among the regressors (default 0).
    extra_nb : int or "same"
        Lags of each extra measured input (``fit(..., extra=...)``), each at the
        input's delay ``nk`` (default 1: one regressor per extra input); ``"same"``:
        the input's ``nb``, searched with it.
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
    max_fit_samples : int
        Most training samples the weights are fitted on (default 30 000). A longer
        training record is fitted on 10 evenly spaced blocks of
        ``max_fit_samples // 10`` consecutive samples each, every block a segment of
        its own, so that training time stops growing with the record; the
        validation records are used whole. ``fit_result_.n_train`` is then the
        samples fitted on and ``fit_result_.n_train_offered`` those given.
    clip_margin : float
        The output is clipped to the training output range widened by this
        fraction of its span on each side.
    init_along : float
        Fraction of new sigmoid units started along the ARX increment direction
        (the rest in random directions); see :mod:`valvewatch.model._synthesis`.
    selection : {"nrmse", "detection"}
        How the final fits are ranked (stable fits always first).
        ``"nrmse"``: by validation NRMSE. ``"detection"``: by the
        ``selection_quantile`` of the energies of the validation residual over
        ``selection_window``-sample sliding windows, the statistic a one-class
        threshold is set from, which sees a heavy tail of healthy residual
        energy that the NRMSE averages away; ``selection_starts`` fresh starts
        of the largest size of ``sigmoid_grid`` (of ``n_sigmoids`` when given)
        join the candidates, and the best decides the size. The ensemble
        (``n_average``) grows by the same criterion. See docs/model.md for the
        evidence.
    selection_starts : int
        With ``selection="detection"``: the further fresh starts (0: none).
    selection_window : int
        With ``selection="detection"``: window length, samples (the detector's).
    selection_quantile : float
        With ``selection="detection"``: the quantile of the window energies.
    stall_tol : float
        Stop a Levenberg-Marquardt run when its last 10 steps together lowered
        the cost by less than this fraction (0: never).
    analysis : bool
        Run the analysis step.
    rng : numpy.random.Generator, int or None
        Source of the random initialisations and of the analysis units.
    progress : callable or None
        Called with one human-readable line for each step of ``fit`` (the
        analysis table, each size of the sweep, each final fit, the
        ensemble), e.g. ``print``. Default: none (the lines are logged at
        DEBUG level either way).

    Attributes
    ----------
    n_sigmoids_ : int
        The number of sigmoid units used.
    analysis_ : AnalysisResult or None
        Table of basis families and their shares.
    cv_curve_ : list of (int, float, float)
        ``(N, train_error, val_error)``, free-run NRMSE, for each size tried.
    theta_ : ndarray
        Network parameters (layout in :mod:`valvewatch.model._network`) of the best final fit.
    members_ : ndarray of shape (n_members, n_params)
        Parameters of every ensemble member, best first (``members_[0]`` is
        ``theta_``; one row unless ``n_average > 1``).
    orders_ : Orders
        Regressor orders.
    scaling_ : Scaling
        Regressor standardisation and output clip range.
    fit_result_ : FitResult or None
        What ``fit`` found and how (errors, sizes, times; see :class:`valvewatch.model.FitResult`);
        saved in the model file as its training summary. None for a loaded file without a full one.
    file_info_ : dict
        For a loaded model, the file's ``format_version`` and the
        ``package_version`` that wrote it; empty otherwise.

    Examples
    --------
    >>> import numpy as np
    >>> from valvewatch.excitation import band_limited_uniform
    >>> from valvewatch.valve import simulate
    >>> u = band_limited_uniform(1500, rng=1)
    >>> y = simulate(u)
    >>> m = NarxPredictor(n_sigmoids=4, n_starts=1, rng=0).fit(u, y)
    >>> yhat = m.predict(u, y_init=y[0])
    >>> from valvewatch.metrics import nrmse
    >>> bool(nrmse(y[1:], yhat[1:]) < 0.05)  # over the predicted samples
    True
    """

    #: The check of every constructor parameter, declared once (``check_params``).
    _parameter_constraints: ClassVar[dict[str, Constraint]] = NARX_CONSTRAINTS

    def __init__(
        self,
        na: int = 1,
        nb: int = 1,
        n_sigmoids: int | Literal["auto"] = "auto",
        *,
        nk: int = 1,
        n_du: int = 0,
        extra_nb: int | Literal["same"] = 1,
        sigmoid_grid: Sequence[int] = (0, 2, 4, 6, 8, 10, 12),
        n_starts: int = 3,
        n_average: int = 1,
        max_iter: int = 100,
        sweep_iter: int = 40,
        prefit_iter: int = 30,
        selection: Literal["nrmse", "detection"] = "detection",
        selection_starts: int = 8,
        selection_window: int = 160,
        selection_quantile: float = 0.99,
        stall_tol: float = 0.0,
        alpha: float = 0.0,
        cv_tol: float = 0.05,
        val_fraction: float = 0.25,
        max_fit_samples: int = MAX_FIT_SAMPLES,
        clip_margin: float = 0.1,
        init_along: float = 1.0,
        analysis: bool = True,
        rng: RngLike = 0,
        progress: Progress | None = None,
    ) -> None:
        self.na = na
        self.nb = nb
        self.n_sigmoids = n_sigmoids
        self.nk = nk
        self.n_du = n_du
        self.extra_nb = extra_nb
        self.sigmoid_grid = sigmoid_grid
        self.n_starts = n_starts
        self.n_average = n_average
        self.max_iter = max_iter
        self.sweep_iter = sweep_iter
        self.prefit_iter = prefit_iter
        self.selection = selection
        self.selection_starts = selection_starts
        self.selection_window = selection_window
        self.selection_quantile = selection_quantile
        self.stall_tol = stall_tol
        self.alpha = alpha
        self.cv_tol = cv_tol
        self.val_fraction = val_fraction
        self.max_fit_samples = max_fit_samples
        self.clip_margin = clip_margin
        self.init_along = init_along
        self.analysis = analysis
        self.rng = rng
        self.progress = progress
        self.file_info_: dict[str, Any] = {}

    def _check_params(self) -> Orders | None:
        """Check every parameter; the orders, or None when one is ``"auto"``."""
        check_params("NarxPredictor", self.get_params(), self._parameter_constraints)
        o = (self.na, self.nb, self.nk, self.n_du)
        if any(v == "auto" for v in o):
            return None
        return Orders(na=int(o[0]), nb=int(o[1]), nk=int(o[2]), n_du=int(o[3]))

    def _require_fitted(self) -> None:
        if not hasattr(self, "theta_"):
            raise NotFittedError(
                "This NarxPredictor is not fitted yet; call 'fit' or load a model file first."
            )

    def _report(self, line: str) -> None:
        logger.debug("%s", line)
        if self.progress is not None:
            self.progress(line)

    def _settings(self) -> FitSettings:
        names = [f.name for f in dataclasses.fields(FitSettings)]
        return FitSettings(**{k: getattr(self, k) for k in names})

    def fit(
        self,
        u: ArrayLike | Sequence[ArrayLike],
        y: ArrayLike | Sequence[ArrayLike],
        u_val: ArrayLike | Sequence[ArrayLike] | None = None,
        y_val: ArrayLike | Sequence[ArrayLike] | None = None,
        *,
        extra: ArrayLike | Sequence[ArrayLike] | None = None,
        extra_val: ArrayLike | Sequence[ArrayLike] | None = None,
    ) -> NarxPredictor:
        """Identify the predictor from healthy input/output records.

        The steps are those of :mod:`valvewatch.model._fit`: hold-out and
        scaling, the analysis step, the cross-validation sweep (when
        ``n_sigmoids="auto"``), the final fits from several starts, and the
        ensemble. The outcome is in ``fit_result_``.

        Parameters
        ----------
        u, y : array_like of shape (n,), (n, 1) or (n_records, n), or lists of 1-D arrays
            Normalised input and measured output (0..1). A list holds separate
            segments (a gap splits a record): no recurrence runs across them. A
            column (n, 1) is the signal (n,); several columns (n, k), 1 < k <= 16,
            k < n, are refused (give further inputs as ``extra``).
        u_val, y_val : same forms, optional
            Validation record(s) for the cross-validation and the choice among
            initialisations. Without them the last ``val_fraction`` of the
            samples is held out (and not trained on).
        extra, extra_val : array_like of shape (n, k), (n_records, n, k) or lists, optional
            ``k`` extra measured inputs (normalised, e.g. 0..1 of their range) aligned
            with ``u`` and ``u_val``: a multi-input predictor, whose regressors add
            ``extra_nb`` lags of each. ``predict`` then needs them too.

        Returns
        -------
        NarxPredictor
            ``self``, fitted.
        """
        clock = Clock()
        orders = self._check_params()
        u, y, u_val, y_val = fit_signals(u, y, u_val, y_val, extra, extra_val)
        if orders is not None:
            orders = with_extra(orders, n_extra_of(u), self.extra_nb)
        g = as_generator(self.rng)
        settings = self._settings()
        search: tuple[OrderTrial, ...] = ()
        if orders is None:
            with clock("orders"):
                orders, search = choose_orders(
                    self, u, y, u_val, y_val, g.spawn(1)[0], self._report
                )
        p = prepare(
            u, y, u_val, y_val, orders,
            val_fraction=float(self.val_fraction),
            clip_margin=self.clip_margin,
            alpha=self.alpha,
            max_fit_samples=int(self.max_fit_samples),
        )  # fmt: skip
        if p.n_offered is not None:
            self._report(
                f"training record of {p.n_offered} samples: fitting on {p.train.n_samples} "
                f"of them in {p.train.starts.size} evenly spaced blocks (max_fit_samples)"
            )
        with clock("analysis"):
            analysis = run_analysis(p.xs, p.t, g, self._report) if self.analysis else None
        with clock("sweep"):
            curve, swept, n_best = choose_size(
                p, g, settings, self.n_sigmoids, self.sigmoid_grid, self.cv_tol, self._report
            )
        n_large = max(int(v) for v in self.sigmoid_grid) if self.n_sigmoids == "auto" else n_best
        with clock("final"):
            ranked = candidate_pool(
                p, n_best, swept.get(n_best), n_large, g, settings, self._report
            )
            n_best = ranked[0].n_sigmoids
            members, e_tr, e_va = ensemble(
                p, ranked, n_best, self.n_average, self._report, settings
            )
        if not curve:  # no sweep: the curve is the one size fitted
            curve = [CVPoint(n_best, e_tr, e_va)]

        self.orders_ = orders
        self.scaling_ = p.scaling
        self.n_sigmoids_ = int(n_best)
        self.theta_ = np.ascontiguousarray(ranked[0].result.x)
        self.members_ = np.ascontiguousarray(np.vstack(members))
        self.analysis_: AnalysisResult | None = analysis
        self.cv_curve_ = [c.as_tuple() for c in curve]
        times = clock.times(tuple(c.seconds for c in sorted(ranked, key=lambda c: c.start)))
        self.fit_result_: FitResult | None = summarise(
            p, ranked, self.members_, self.n_sigmoids_, (e_tr, e_va), tuple(curve), times,
            seed=int(self.rng) if is_int(self.rng) else None,  # type: ignore[arg-type]
            swept=self.n_sigmoids == "auto",
            cv_tol=float(self.cv_tol),
            settings=settings,
            order_search=search,
        )  # fmt: skip
        return self

    @property
    def training_(self) -> dict[str, Any]:
        """The training summary as the model file stores it (read-only; see ``fit_result_``)."""
        self._require_fitted()
        fr = getattr(self, "fit_result_", None)
        return {} if fr is None else fr.to_dict()

    def _members(self) -> NDArray[np.float64]:
        """Parameter rows of the ensemble members (the single fit for older objects)."""
        m = getattr(self, "members_", None)
        return np.atleast_2d(self.theta_) if m is None or m.shape[0] < 2 else m

    @property
    def network_(self) -> Network:
        """The fitted network: orders, scaling, units and the parameter rows of its members."""
        self._require_fitted()
        return Network(self.orders_, self.scaling_, self.n_sigmoids_, self._members())

    def predict(
        self,
        u: ArrayLike,
        y: ArrayLike | None = None,
        *,
        y_init: ArrayLike | None = None,
        mode: Mode = "free-run",
        extra: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Predict the output for input ``u``.

        Parameters
        ----------
        u : array_like of shape (n,), (n, 1) or (batch, n)
            Normalised input. A column (n, 1), n > 1, is the input (n,) and gives
            shape (n,) back; any other 2-D array is a batch, one record per row.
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
        extra : array_like of shape (n, n_extra) or (batch, n, n_extra), optional
            The extra measured inputs, for a model fitted with them (required then).

        Returns
        -------
        ndarray of the shape of ``u``
            Predicted output (normalised). The first ``max_lag`` samples are
            the initial state.
        """
        return predict_with(self.network_, u, y, y_init=y_init, mode=mode, extra=extra)

    def free_run_blocks(
        self,
        u: ArrayLike,
        *,
        y_init: ArrayLike,
        stops: Sequence[int],
        extra: ArrayLike | None = None,
    ) -> Iterator[NDArray[np.float64]]:
        """The free run ``predict(u, y_init=y_init, extra=extra)`` of one record, piece by
        piece: the same numbers, without holding a long record's prediction at once.

        Parameters
        ----------
        u : array_like of shape (n,)
            Input, normalised.
        y_init : array_like
            The outputs that start the recurrence, as for :meth:`predict`.
        stops : sequence of int
            Where the pieces end: increasing, the last ``n``; the first beyond ``max_lag``.
        extra : array_like of shape (n, n_extra), optional
            The extra measured inputs, for a model fitted with them.

        Yields
        ------
        ndarray of shape (piece,)
            The prediction of each piece in turn. Each member of the ensemble carries its
            own last ``max_lag`` outputs from one piece to the next.
        """
        return free_run_blocks_with(self.network_, u, y_init=y_init, stops=stops, extra=extra)

    def free_runner(self) -> FreeRun:
        """A fast ``run(u, y_init)`` for many short free runs of checked 1-D inputs."""
        return free_runner_with(self.network_)

    def score(
        self, u: ArrayLike, y: ArrayLike, *, mode: Mode = "free-run", extra: ArrayLike | None = None
    ) -> float:
        """Fit %, ``100 (1 - ||y - yhat|| / ||y - mean(y)||)``, over the predicted samples."""
        return score_with(self.network_, u, y, mode=mode, extra=extra)

    @property
    def n_extra_inputs_(self) -> int:
        """Number of extra measured inputs the model takes (0: a single-input model)."""
        return self.max_lag_ and self.orders_.n_extra  # max_lag_ >= 1 checks it is fitted

    @property
    def max_lag_(self) -> int:
        """Samples of history (measured outputs) that start the free-run recurrence."""
        self._require_fitted()
        return self.orders_.max_lag

    #: ``max_lag_`` by the name :func:`valvewatch.detection.start_samples` reads.
    n_init_ = max_lag_

    @property
    def n_params_(self) -> int:
        """Number of parameters, over all ensemble members."""
        self._require_fitted()
        return len(self._members()) * n_params(self.orders_.n_regressors, self.n_sigmoids_)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the predictor alone to a model file (see :func:`valvewatch.model.save_model`).

        The file has no rule, data mapping or physical fit: those belong to a
        :class:`~valvewatch.model.ValveModel`, whose ``save`` writes them beside the
        predictor.
        """
        return write_model_file(self.to_state(), path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> NarxPredictor:
        """The predictor of a model file (see :func:`valvewatch.model.load_model`).

        The file's rule, data mapping and physical fit are not kept: read a
        :class:`~valvewatch.model.ValveModel` for them.

        Raises
        ------
        ModelFileError
            If the file is missing, not a regular file, too large, not JSON, of another
            format or format version, or any field is malformed.
        """
        model = NarxPredictor.from_state(read_model_file(path), str(path))
        if not isinstance(model, cls):  # pragma: no cover - a subclass asked for its own
            raise TypeError(f"{path}: holds a NarxPredictor, not a {cls.__name__}")
        return model

    def to_state(self) -> ModelState:
        """Everything a model file stores about this fitted model."""
        self._require_fitted()
        fr = getattr(self, "fit_result_", None)
        return ModelState(
            orders=self.orders_,
            scaling=self.scaling_,
            n_sigmoids=self.n_sigmoids_,
            members=self._members(),
            analysis=self.analysis_,
            cv_curve=[(int(a), float(b), float(c)) for a, b, c in self.cv_curve_],
            training={} if fr is None else fr.to_dict(),
            detector=None,
            estimator=self.get_params(),
            data=None,
            physical=None,
        )

    @classmethod
    def from_state(cls, state: ModelState, name: str = "model") -> NarxPredictor:
        """The fitted model a model file describes, an instance of ``cls``.

        ``na``, ``nb``, ``nk``, ``n_du`` and ``n_sigmoids`` are those of the
        fitted network; the other constructor parameters are the stored ones.
        """
        o = state.orders
        m = cls(na=o.na, nb=o.nb, n_sigmoids=state.n_sigmoids, nk=o.nk, n_du=o.n_du)
        fixed = {"na", "nb", "nk", "n_du", "n_sigmoids"}
        params = m.get_params()
        m.set_params(**{k: v for k, v in state.estimator.items() if k in params and k not in fixed})
        try:
            m._check_params()
        except ParameterError as exc:
            bad = [k for k in getattr(exc, "params", ()) if k in state.estimator] or ["?"]
            raise ModelFileError(f"{name}: field 'estimator.{bad[0]}': {exc}") from None
        m.orders_ = o
        m.scaling_ = state.scaling
        m.n_sigmoids_ = state.n_sigmoids
        m.theta_ = np.ascontiguousarray(state.members[0])
        m.members_ = np.ascontiguousarray(state.members)
        m.analysis_ = state.analysis
        m.cv_curve_ = list(state.cv_curve)
        curve = tuple(CVPoint(*p) for p in state.cv_curve)
        m.fit_result_ = FitResult.from_dict(state.training, curve)
        m.file_info_ = {
            "format_version": state.format_version,
            "package_version": state.package_version,
        }
        return m

    def __repr__(self) -> str:
        n = getattr(self, "n_sigmoids_", self.n_sigmoids)
        o: Any = getattr(self, "orders_", self)
        tail = f", extra={o.extra!r}" if getattr(o, "extra", ()) else ""
        return (
            f"NarxPredictor(na={o.na!r}, nb={o.nb!r}, n_sigmoids={n!r}, nk={o.nk!r}, "
            f"n_du={o.n_du!r}{tail})"
        )
