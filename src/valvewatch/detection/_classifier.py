"""The paper's classifier: sigmoid neurons on the energies ``(E_u, E_y, E_r)``.

The paper feeds the three energies to "a simple classifier composed of sigmoid neurons"
trained on labelled normal and faulty windows. :class:`SigmoidClassifier` is that: a
hidden layer of ``n_hidden`` logistic units and one logistic output unit giving the
probability that a window is faulty (``n_hidden=0`` is a single logistic unit).

Inputs are ``log10`` of the energies, standardised on the training windows: energies
are positive and span decades (a healthy residual energy is ~1e-3, a faulty one ~1e-1),
and on a log scale the healthy/faulty boundary is close to a plane. The weights are fitted
by minimising the mean cross-entropy plus an L2 penalty ``alpha/2 * |w|^2`` (which keeps
the weights finite when the classes are separable) with L-BFGS from ``n_init`` random
starts drawn from ``rng``; the best start wins, so a seed gives one answer.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ModelFileError, check_param
from .._rng import RngLike, as_generator
from ._base import DecisionRule, as_features, check_labels
from ._energies import WindowEnergies

__all__ = ["SigmoidClassifier"]

logger = logging.getLogger(__name__)

_FLOOR = 1e-12  # energies below this are treated as this before the log


def _log_features(e: WindowEnergies) -> NDArray[np.float64]:
    return np.log10(np.maximum(e.features(), _FLOOR))


class SigmoidClassifier(DecisionRule):
    """Sigmoid-neuron classifier of windows on ``log10(E_u, E_y, E_r)``.

    Parameters
    ----------
    n_hidden : int
        Logistic hidden units (default 3); 0 gives one logistic unit on the features.
    alpha : float
        L2 penalty on the weights (not the biases).
    n_init : int
        Random initialisations; the one with the lowest penalised loss is kept.
    max_iter : int
        Iteration limit of each L-BFGS run.
    rng : numpy.random.Generator, int or None
        Source of the initial weights (default 0, so fits are reproducible).

    Attributes
    ----------
    mean_, scale_ : ndarray of shape (3,)
        Standardisation of the log-energies.
    weights_ : dict of ndarray
        ``W1`` (3, n_hidden), ``b1`` (n_hidden,), ``w2`` (n_hidden or 3,), ``b2`` ().
    loss_ : float
        Final penalised mean cross-entropy.
    training_accuracy_ : float
        Fraction of training windows classified correctly.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> healthy = np.c_[rng.uniform(5, 50, 40), rng.uniform(5, 50, 40), rng.uniform(1e-3, 2e-3, 40)]
    >>> faulty = healthy * [1, 1, 100]
    >>> clf = SigmoidClassifier().fit(np.r_[healthy, faulty], np.r_[np.zeros(40), np.ones(40)])
    >>> clf.predict(np.r_[healthy, faulty]).sum()
    np.int64(40)
    """

    kind = "classifier"

    def __init__(
        self,
        n_hidden: int = 3,
        *,
        alpha: float = 1e-3,
        n_init: int = 3,
        max_iter: int = 500,
        rng: RngLike = 0,
    ) -> None:
        self.n_hidden = n_hidden
        self.alpha = alpha
        self.n_init = n_init
        self.max_iter = max_iter
        self.rng = rng
        self.mean_: NDArray[np.float64] | None = None
        self.scale_: NDArray[np.float64] | None = None
        self.weights_: dict[str, NDArray[np.float64]] | None = None
        self.loss_: float | None = None
        self.training_accuracy_: float | None = None

    def _check_params(self) -> None:
        o = "SigmoidClassifier"
        for name, low in (("n_hidden", 0), ("n_init", 1), ("max_iter", 1)):
            v = getattr(self, name)
            check_param(
                o,
                name,
                isinstance(v, int) and not isinstance(v, bool) and v >= low,
                f"an integer >= {low}",
                v,
            )
        a = self.alpha
        check_param(
            o, "alpha", isinstance(a, int | float) and np.isfinite(a) and a >= 0, "a number >= 0", a
        )

    # parameters packed in one vector for the optimiser
    def _unpack(self, theta: NDArray[np.float64], d: int) -> dict[str, NDArray[np.float64]]:
        h = self.n_hidden
        if h == 0:
            return {"w2": theta[:d], "b2": theta[d]}
        i = 0
        w1 = theta[i : i + d * h].reshape(d, h)
        i += d * h
        b1 = theta[i : i + h]
        i += h
        w2 = theta[i : i + h]
        return {"W1": w1, "b1": b1, "w2": w2, "b2": theta[i + h]}

    def _forward(
        self, x: NDArray[np.float64], w: dict[str, NDArray[np.float64]]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        from scipy import special

        hid = special.expit(x @ w["W1"] + w["b1"]) if "W1" in w else x
        return hid @ w["w2"] + w["b2"], hid

    def _loss_grad(
        self, theta: NDArray[np.float64], x: NDArray[np.float64], t: NDArray[np.float64]
    ) -> tuple[float, NDArray[np.float64]]:
        from scipy import special

        n, d = x.shape
        w = self._unpack(theta, d)
        z, hid = self._forward(x, w)
        # mean cross-entropy with logits: softplus(z) - t z
        loss = float(np.mean(np.logaddexp(0.0, z) - t * z))
        dz = (special.expit(z) - t) / n
        grads: list[NDArray[np.float64]] = []
        w2 = w["w2"]
        loss += 0.5 * self.alpha * float(w2 @ w2)
        gw2 = hid.T @ dz + self.alpha * w2
        gb2 = np.array([dz.sum()])
        if "W1" in w:
            w1 = w["W1"]
            loss += 0.5 * self.alpha * float(np.sum(w1 * w1))
            da = np.outer(dz, w2) * hid * (1.0 - hid)
            grads = [(x.T @ da + self.alpha * w1).ravel(), da.sum(axis=0)]
        return loss, np.concatenate([*grads, gw2, gb2])

    def fit(self, energies: WindowEnergies | ArrayLike, labels: ArrayLike) -> SigmoidClassifier:
        """Learn from labelled windows.

        Parameters
        ----------
        energies : WindowEnergies or array_like of shape (n_windows, 3)
            Energies ``E_u, E_y, E_r`` of each training window.
        labels : array_like of shape (n_windows,)
            True (or 1) for a faulty window, False (0) for a healthy one.

        Returns
        -------
        SigmoidClassifier
            ``self``, fitted.
        """
        from scipy import optimize

        self._check_params()
        e = as_features(energies)
        lab = check_labels(labels, len(e), "SigmoidClassifier")
        lx = _log_features(e)
        mean = lx.mean(axis=0)
        scale = lx.std(axis=0)
        scale[scale == 0] = 1.0
        x = (lx - mean) / scale
        t = lab.astype(np.float64)
        d = x.shape[1]
        h = self.n_hidden
        size = d + 1 if h == 0 else d * h + 2 * h + 1
        g = as_generator(self.rng)
        best: Any = None
        for _ in range(self.n_init):
            theta0 = g.normal(0.0, 1.0 / np.sqrt(d), size=size)
            res = optimize.minimize(
                self._loss_grad,
                theta0,
                args=(x, t),
                jac=True,
                method="L-BFGS-B",
                options={"maxiter": self.max_iter},
            )
            if best is None or res.fun < best.fun:
                best = res
        assert best is not None
        self.mean_, self.scale_ = mean, scale
        self.weights_ = {
            k: np.array(v, dtype=np.float64) for k, v in self._unpack(best.x, d).items()
        }
        self.loss_ = float(best.fun)
        self.training_accuracy_ = float(np.mean(self.predict(e) == lab))
        logger.debug(
            "sigmoid classifier: loss %.3g, training accuracy %.4f",
            self.loss_,
            self.training_accuracy_,
        )
        return self

    @property
    def threshold_(self) -> float:
        return 0.5

    def score(self, energies: WindowEnergies | ArrayLike) -> NDArray[np.float64]:
        """Probability that each window is faulty."""
        self._require_fitted("weights_")
        assert self.weights_ is not None and self.mean_ is not None and self.scale_ is not None
        x = (_log_features(as_features(energies)) - self.mean_) / self.scale_
        from scipy import special

        z, _ = self._forward(x, self.weights_)
        return np.asarray(special.expit(z), dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        self._require_fitted("weights_")
        assert self.weights_ is not None and self.mean_ is not None and self.scale_ is not None
        return {
            "rule": self.kind,
            "n_hidden": self.n_hidden,
            "alpha": self.alpha,
            "features": "log10 of E_u, E_y, E_r, standardised",
            "mean": self.mean_.tolist(),
            "scale": self.scale_.tolist(),
            "weights": {k: np.asarray(v).tolist() for k, v in self.weights_.items()},
            "training_accuracy": self.training_accuracy_,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SigmoidClassifier:
        """Rebuild a fitted classifier from :meth:`to_dict`."""
        try:
            clf = cls(int(d["n_hidden"]), alpha=float(d["alpha"]))
            clf.mean_ = np.asarray(d["mean"], dtype=np.float64)
            clf.scale_ = np.asarray(d["scale"], dtype=np.float64)
            clf.weights_ = {k: np.asarray(v, dtype=np.float64) for k, v in d["weights"].items()}
            clf.training_accuracy_ = d.get("training_accuracy")
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(
                f"the classifier description is incomplete or malformed ({exc})"
            ) from exc
        h = clf.n_hidden
        w = clf.weights_
        ok = clf.mean_.shape == (3,) and clf.scale_.shape == (3,) and w["w2"].shape == ((h or 3),)
        if h:
            ok = ok and w.get("W1", np.zeros(0)).shape == (3, h) and w["b1"].shape == (h,)
        if not ok:
            raise ModelFileError("the classifier description has weights of the wrong shapes")
        return clf
