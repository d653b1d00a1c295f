"""A static model of the flow through a valve, for a second residual beside the position's.

Several faults of a valve change the flow but not the stem position (a leaky seat, an open
bypass, a blocked plug seen by the medium, a flow-sensor fault); a residual on the stem
position alone cannot see them. The flow through a valve is an algebraic function of the
stem position and the pressures at the same instant (there is no dynamics between them at
a 1 s sample time), so a static model serves.

The valve's flow equation (IEC 60534; DAMADICS: ``F = 100 Kv Kvr(X) sqrt(dp / rho)`` with
the equal-percentage characteristic ``Kvr = exp(-a X)``) is a product; its logarithm is
linear in ``X`` and in ``log dp``::

    log F = log(100 Kv / sqrt(rho)) + log Kvr(X) + 0.5 log(P1 - P2)

:class:`FlowRegression` fits ``log F' = theta . phi`` by linear least squares on healthy
measured data, with the small feature set ``phi = (1, X, X^2, X^3, log(P1 - P2),
log P1)``: the cubic in ``X`` absorbs the plug characteristic, its linear end near the
seat and the position-dependent pressure recovery; ``log(P1 - P2)`` is the square-root law
(its coefficient is free, so that a partly choked flow, which depends less on the drop,
is fitted); ``log P1`` the inlet pressure's share when the flow chokes. The medium's
temperature is left out: where it is constant, its density term is a constant absorbed in
the intercept. Only samples whose measured flow lies inside the transducer's range
(``lo < F' < hi``) are fitted; the prediction is clipped to the range 0..1 as the
transducer clips, so that a saturated reading is predicted as saturated.

:class:`GivenPrediction` lets such an external prediction pass through the detection
layer's :class:`~valvewatch.detection.Predictor` contract: its "input" is the prediction
itself, so :func:`~valvewatch.detection.calibrate_one_class_rule` and
:func:`~valvewatch.detection.detect` compute the residual ``F' - F_hat`` and its window
energies exactly as for the position's predictor.
"""

from __future__ import annotations

import logging
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, NotFittedError, ParameterError, check_param

__all__ = ["FLOW_FEATURES", "FlowRegression", "GivenPrediction"]

logger = logging.getLogger(__name__)

#: Names of the features of :class:`FlowRegression`, in order.
FLOW_FEATURES: tuple[str, ...] = ("1", "x", "x^2", "x^3", "log(p1 - p2)", "log(p1)")
_FORMAT = "valvewatch-flow-regression"
_TINY = 1e-6


def _signals(owner: str, **arrays: ArrayLike) -> dict[str, NDArray[np.float64]]:
    out = {k: np.asarray(v, dtype=np.float64) for k, v in arrays.items()}
    shape = next(iter(out.values())).shape
    for k, a in out.items():
        if a.ndim != 1 or a.size == 0:
            raise ParameterError(
                f"The '{k}' argument of {owner} must be 1-D and not empty. Got shape {a.shape}."
            )
        if a.shape != shape:
            raise ParameterError(
                f"The '{k}' argument of {owner} must have the shape {shape} of the others. "
                f"Got {a.shape}."
            )
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"The '{k}' argument of {owner} contains NaN or infinite values.")
    return out


def flow_features(x: ArrayLike, p1: ArrayLike, p2: ArrayLike) -> NDArray[np.float64]:
    """The feature matrix ``(1, X, X^2, X^3, log(P1 - P2), log P1)``, shape ``(n, 6)``.

    Pressures are clipped to at least 1e-6 (of the transducer range) before the logarithm.
    """
    s = _signals("flow_features", x=x, p1=p1, p2=p2)
    xa = s["x"]
    dp = np.maximum(s["p1"] - s["p2"], _TINY)
    return np.column_stack(
        [np.ones_like(xa), xa, xa**2, xa**3, np.log(dp), np.log(np.maximum(s["p1"], _TINY))]
    )


class FlowRegression:
    """Static model of the measured flow from the measured stem position and pressures.

    See the module docs for the model. All signals are the measured ones, normalised by
    their transducer ranges (0..1), at the same instants.

    Parameters
    ----------
    fit_range : (float, float)
        Only samples with ``lo < F' < hi`` are fitted (default 0.02..0.97): outside it the
        reading is clipped or lost in the noise.

    Attributes
    ----------
    coef_ : ndarray of shape (6,)
        Coefficients of :data:`FLOW_FEATURES`.
    n_fit_ : int
        Samples fitted.
    rms_ : float
        Root-mean-square residual ``F' - F_hat`` on all the training samples (normalised).
    spread_ : (float, float)
        ``(a, b)`` of the healthy error's variance ``a + b F_hat^2`` (see :meth:`spread`).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.linspace(0.3, 0.8, 200); p1 = np.full(200, 0.875); p2 = np.full(200, 0.65)
    >>> f = 0.9 * np.exp(-4 * x) * np.sqrt((p1 - p2) / 0.225)
    >>> m = FlowRegression().fit(x, p1, p2, f)
    >>> bool(np.max(np.abs(m.predict(x, p1, p2) - f)) < 1e-9)
    True
    """

    def __init__(self, fit_range: tuple[float, float] = (0.02, 0.97)) -> None:
        self.fit_range = fit_range

    def _check(self) -> tuple[float, float]:
        r = self.fit_range
        ok = (
            isinstance(r, tuple | list)
            and len(r) == 2
            and all(isinstance(v, int | float) for v in r)
            and 0 <= r[0] < r[1] <= 1
        )
        check_param("FlowRegression", "fit_range", ok, "a pair lo < hi inside 0..1", r)
        return float(r[0]), float(r[1])

    def fit(self, x: ArrayLike, p1: ArrayLike, p2: ArrayLike, flow: ArrayLike) -> FlowRegression:
        """Fit on a healthy record; returns ``self``.

        Parameters
        ----------
        x, p1, p2, flow : array_like of shape (n_samples,)
            Measured stem position, inlet and outlet pressures and flow, each normalised
            0..1 over its transducer range.

        Raises
        ------
        ParameterError
            For arrays of unequal shape, non-finite values, or fewer than 20 samples
            inside ``fit_range``.
        """
        lo, hi = self._check()
        s = _signals("FlowRegression.fit", x=x, p1=p1, p2=p2, flow=flow)
        phi = flow_features(s["x"], s["p1"], s["p2"])
        ok = (s["flow"] > lo) & (s["flow"] < hi)
        if int(ok.sum()) < 20:
            raise ParameterError(
                f"FlowRegression.fit needs at least 20 samples with the flow inside "
                f"{lo:g}..{hi:g} of its range; the record has {int(ok.sum())}."
            )
        coef, *_ = np.linalg.lstsq(phi[ok], np.log(s["flow"][ok]), rcond=None)
        self.coef_ = np.ascontiguousarray(coef)
        self.n_fit_ = int(ok.sum())
        fhat = self.predict(s["x"], s["p1"], s["p2"])
        e = s["flow"] - fhat
        self.rms_ = float(np.sqrt(np.mean(e * e)))
        # spread of the healthy error: var = a + b F_hat^2 (sensor noise + relative error)
        basis = np.column_stack([np.ones(int(ok.sum())), fhat[ok] ** 2])
        ab, *_ = np.linalg.lstsq(basis, e[ok] ** 2, rcond=None)
        a = max(float(ab[0]), 1e-12)
        b = max(float(ab[1]), 0.0)
        self.spread_ = (a, b)
        logger.info("flow regression: %d samples fitted, rms residual %.5f", self.n_fit_, self.rms_)
        return self

    def predict(self, x: ArrayLike, p1: ArrayLike, p2: ArrayLike) -> NDArray[np.float64]:
        """Predicted measured flow F', normalised and clipped to 0..1."""
        if not hasattr(self, "coef_"):
            raise NotFittedError("This FlowRegression is not fitted yet; call 'fit' first.")
        phi = flow_features(x, p1, p2)
        return np.clip(np.exp(np.clip(phi @ self.coef_, -50.0, 50.0)), 0.0, 1.0)

    def spread(self, fhat: ArrayLike) -> NDArray[np.float64]:
        """Standard deviation of the healthy error ``F' - F_hat`` at predictions ``fhat``.

        ``sqrt(a + b F_hat^2)``, fitted on the training residuals: a constant part (the
        transducer's noise) and a part proportional to the flow (the stem's noise moves an
        equal-percentage flow by a fixed fraction of itself).
        """
        if not hasattr(self, "spread_"):
            raise NotFittedError("This FlowRegression is not fitted yet; call 'fit' first.")
        a, b = self.spread_
        f = np.asarray(fhat, dtype=np.float64)
        return np.sqrt(a + b * f * f)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able description (format, features, coefficients)."""
        if not hasattr(self, "coef_"):
            raise NotFittedError("This FlowRegression is not fitted yet; call 'fit' first.")
        return {
            "format": _FORMAT,
            "features": list(FLOW_FEATURES),
            "coef": [float(c) for c in self.coef_],
            "fit_range": [float(v) for v in self._check()],
            "n_fit": self.n_fit_,
            "rms": self.rms_,
            "spread": list(self.spread_),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FlowRegression:
        """Inverse of :meth:`to_dict`.

        Raises
        ------
        ModelFileError
            If the description is not a flow regression of these features.
        """
        if not isinstance(d, dict) or d.get("format") != _FORMAT:
            raise ModelFileError(f"not a flow regression description (format {_FORMAT!r})")
        if list(d.get("features", [])) != list(FLOW_FEATURES):
            raise ModelFileError(
                f"the flow regression has features {d.get('features')}; expected "
                f"{list(FLOW_FEATURES)}"
            )
        try:
            coef = np.asarray(d["coef"], dtype=np.float64)
            lo, hi = (float(v) for v in d["fit_range"])
            m = cls((lo, hi))
            m.n_fit_ = int(d["n_fit"])
            m.rms_ = float(d["rms"])
            a, b = (float(v) for v in d["spread"])
            m.spread_ = (a, b)
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"the flow regression description is malformed ({exc})") from exc
        if coef.shape != (len(FLOW_FEATURES),) or not np.all(np.isfinite(coef)):
            raise ModelFileError("the flow regression has bad coefficients")
        m.coef_ = np.ascontiguousarray(coef)
        return m


class GivenPrediction:
    """A "predictor" whose input is the prediction: ``predict(u) == u``.

    Lets a prediction made outside the detection layer (a static model such as
    :class:`FlowRegression`) be scored by :func:`~valvewatch.detection.detect` and
    calibrated by :func:`~valvewatch.detection.calibrate_one_class_rule`: pass the
    prediction as ``u`` and the measured signal as ``y``; the residual is ``y - u``
    (zero at the first sample, as for every predictor started from a measured output).

    Parameters
    ----------
    name : str
        What the prediction is, for messages and the signature of the rule (e.g.
        ``'flow'``).
    """

    n_init_ = 1

    def __init__(self, name: str = "given") -> None:
        self.name = name

    def predict(
        self,
        u: NDArray[np.float64],
        *,
        y_init: NDArray[np.float64] | None = None,
        mode: Literal["free-run"] = "free-run",
    ) -> NDArray[np.float64]:
        """Return ``u`` itself (a copy), whatever ``y_init``."""
        if mode != "free-run":
            raise ParameterError(f"GivenPrediction predicts in free-run mode only. Got {mode!r}.")
        return np.array(u, dtype=np.float64, copy=True)

    def __repr__(self) -> str:
        return f"GivenPrediction({self.name!r})"
