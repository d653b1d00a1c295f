"""Output-error residuals and their Jacobian through the recurrence (forward sensitivities).

:class:`OutputError` is the residual/Jacobian callback ``fun(theta, jac) -> (r, J)``
that :func:`valvewatch.training.levenberg_marquardt` minimises; the optimiser
knows nothing of the network behind it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._network import Orders, Scaling, extra_lags, n_params
from ._records import Records

__all__ = ["OutputError"]


class OutputError:
    """Residuals ``yhat - y`` of the predictor over records, with ``d r / d theta``.

    In free-run mode (the default) the predictions run through the recurrence
    from each segment's measured initial state, and the Jacobian is the forward
    sensitivity propagated through time; in one-step mode the lagged outputs
    are the measured ones (series-parallel / equation-error training).

    Parameters
    ----------
    records : Records
        Training data.
    orders : Orders
        Regressor orders.
    scaling : Scaling
        Regressor standardisation and output clip.
    n_sigmoids : int
        Number of sigmoid units.
    free_run : bool
        Output error through the recurrence (True) or one-step error (False).
    alpha : float
        Weight decay on the sigmoid-unit parameters: the residual vector is
        extended by ``sqrt(alpha * m) * theta_sigmoid`` so that the cost is
        ``sum(e**2) + alpha * m * ||theta_sigmoid||**2`` (``m`` scored samples).
    """

    def __init__(
        self,
        records: Records,
        orders: Orders,
        scaling: Scaling,
        n_sigmoids: int,
        *,
        free_run: bool = True,
        alpha: float = 0.0,
    ) -> None:
        self.records = records
        self.orders = orders
        self.scaling = scaling
        self.n_sigmoids = int(n_sigmoids)
        self.free_run = bool(free_run)
        self.alpha = float(alpha)
        d = orders.n_regressors
        self.n_params = n_params(d, self.n_sigmoids)
        self.mask = records.scored(orders.max_lag)
        self.m = int(self.mask.sum())
        self._yhat = np.empty(records.n_samples)
        # the sensitivities (n_samples x n_params) only once a Jacobian is asked for: a
        # callback that only predicts (validation errors, scores) never holds them
        self._sens = np.empty((0, self.n_params))
        self._first_sig = 1 + d
        self._extra = extra_lags(orders)
        lag = orders.max_lag
        # one segment: the scored samples are one slice (a view, no copy)
        self._slice = slice(lag, records.n_samples) if records.starts.size == 1 else None

    def predict(self, theta: NDArray[np.float64], with_jac: bool = False) -> NDArray[np.float64]:
        """Predictions over all samples (the initial states are copies of ``y``)."""
        from ._kernels import forward

        o, s, rec = self.orders, self.scaling, self.records
        e_nb, e_nk = self._extra
        if with_jac and self._sens.shape[0] != rec.n_samples:
            self._sens = np.empty((rec.n_samples, self.n_params))
        forward(
            theta,
            rec.u,
            rec.v,
            rec.y,
            rec.starts,
            rec.stops,
            o.na,
            o.nb,
            o.nk,
            o.n_du,
            e_nb,
            e_nk,
            s.x_offset,
            s.x_scale,
            s.y_low,
            s.y_high,
            self.n_sigmoids,
            self.free_run,
            with_jac,
            self._yhat,
            self._sens,
        )
        return self._yhat

    def __call__(
        self, theta: NDArray[np.float64], jac: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        theta = np.ascontiguousarray(theta, dtype=np.float64)
        yhat = self.predict(theta, with_jac=jac)
        sel = self._slice if self._slice is not None else self.mask
        r = yhat[sel] - self.records.y[sel]
        J = self._sens[sel] if jac else np.empty((0, 0))
        if self.alpha > 0 and self.n_sigmoids > 0:
            w = np.sqrt(self.alpha * self.m)
            r = np.concatenate([r, w * theta[self._first_sig :]])
            if jac:
                extra = np.zeros((self.n_params - self._first_sig, self.n_params))
                extra[:, self._first_sig :] = w * np.eye(self.n_params - self._first_sig)
                J = np.vstack([J, extra])
        return r, J
