"""Levenberg-Marquardt for nonlinear least squares with an analytic Jacobian."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from .._errors import check_param

__all__ = ["LMResult", "levenberg_marquardt"]

logger = logging.getLogger(__name__)

ResidualFn = Callable[[NDArray[np.float64], bool], tuple[NDArray[np.float64], NDArray[np.float64]]]


@numba.njit(cache=True, fastmath=True)
def _normal_equations(
    jac_t: NDArray[np.float64],
    r: NDArray[np.float64],
    h: NDArray[np.float64],
    g: NDArray[np.float64],
) -> None:
    """``h = J'J`` and ``g = J'r`` from ``jac_t = J'`` (n, m), single-threaded.

    Written as contiguous dot products so that they vectorise; single-threaded so
    that BLAS threads do not fight over the cores of a busy machine.
    """
    n, m = jac_t.shape
    for i in range(n):
        a = jac_t[i]
        s = 0.0
        for k in range(m):
            s += a[k] * r[k]
        g[i] = s
        for j in range(i, n):
            b = jac_t[j]
            s = 0.0
            for k in range(m):
                s += a[k] * b[k]
            h[i, j] = s
            h[j, i] = s


@dataclass(frozen=True)
class LMResult:
    """Outcome of :func:`levenberg_marquardt`.

    Attributes
    ----------
    x : ndarray
        The parameters found.
    cost : float
        ``0.5 * ||r(x)||**2``.
    n_iter : int
        Accepted plus rejected steps taken.
    n_jac : int
        Jacobian evaluations.
    success : bool
        True when a convergence test was met (not the iteration limit).
    status : str
        ``"ftol"``, ``"gtol"``, ``"xtol"``, ``"stall"``, ``"max_iter"`` or ``"mu_max"``.
    message : str
        A sentence for people.
    """

    x: NDArray[np.float64]
    cost: float
    n_iter: int
    n_jac: int
    success: bool
    status: str
    message: str


def levenberg_marquardt(
    fun: ResidualFn,
    x0: NDArray[np.float64],
    *,
    max_iter: int = 100,
    ftol: float = 1e-9,
    gtol: float = 1e-12,
    xtol: float = 1e-12,
    mu0: float = 1e-3,
    mu_up: float = 10.0,
    mu_down: float = 0.3,
    mu_max: float = 1e12,
    stall_tol: float = 0.0,
    stall_window: int = 10,
) -> LMResult:
    """Minimise ``0.5 * ||r(x)||**2`` by Levenberg-Marquardt.

    Each step solves ``(J'J + mu * D) dx = -J'r`` with ``D`` the diagonal of
    ``J'J`` (Marquardt's scaling, floored so that unused parameters stay
    put). A step that lowers the cost is taken and ``mu`` shrinks by
    ``mu_down``; otherwise ``mu`` grows by ``mu_up`` and the step is retried
    with the same Jacobian. The cost never increases.

    Parameters
    ----------
    fun : callable ``fun(x, jac) -> (r, J)``
        Residuals ``r`` of shape (m,) and, when ``jac`` is true, the Jacobian
        ``J = dr/dx`` of shape (m, n); with ``jac`` false ``J`` is ignored. A
        non-finite residual is treated as an infinite cost (the step is refused).
    x0 : ndarray of shape (n,)
        Starting parameters.
    max_iter : int
        Maximum number of steps (accepted or refused).
    ftol : float
        Stop when an accepted step lowers the cost by less than ``ftol`` relative.
    gtol : float
        Stop when ``max |J'r|`` falls below ``gtol`` times the cost (plus ``gtol``).
    xtol : float
        Stop when the step is smaller than ``xtol * (xtol + ||x||)``.
    mu0, mu_up, mu_down, mu_max : float
        Damping: start, growth on refusal, shrink on success, give-up level.
    stall_tol, stall_window : float, int
        Stop (status ``"stall"``) when the last ``stall_window`` steps together
        lowered the cost by less than ``stall_tol`` relative (0 disables).

    Returns
    -------
    LMResult
    """
    check_param("levenberg_marquardt", "max_iter", max_iter >= 1, "a positive integer", max_iter)
    x = np.array(x0, dtype=np.float64, copy=True)
    r, jac = fun(x, True)
    cost = 0.5 * float(r @ r)
    if not np.isfinite(cost):
        raise FloatingPointError("the residuals at the starting point are not finite")
    n_jac = 1
    mu = mu0
    status = "max_iter"
    it = 0
    need_new = False
    history = [cost]
    while it < max_iter:
        if need_new:
            r, jac = fun(x, True)
            n_jac += 1
            need_new = False
        h = np.empty((x.size, x.size))
        g = np.empty(x.size)
        _normal_equations(
            np.ascontiguousarray(np.asarray(jac, dtype=np.float64).T),
            np.ascontiguousarray(r, dtype=np.float64),
            h,
            g,
        )
        if float(np.max(np.abs(g), initial=0.0)) <= gtol * (1.0 + cost):
            status = "gtol"
            break
        diag = np.diag(h).copy()
        diag = np.maximum(diag, 1e-12 * max(float(diag.max(initial=0.0)), 1e-300))
        while it < max_iter:
            it += 1
            a = h + mu * np.diag(diag)
            try:
                step = -np.linalg.solve(a, g)
            except np.linalg.LinAlgError:
                mu *= mu_up
                if mu > mu_max:
                    break
                continue
            x_new = x + step
            r_new, _ = fun(x_new, False)
            cost_new = 0.5 * float(r_new @ r_new)
            if np.isfinite(cost_new) and cost_new < cost:
                rel = (cost - cost_new) / max(cost, 1e-300)
                small_step = float(np.linalg.norm(step)) <= xtol * (xtol + float(np.linalg.norm(x)))
                x, cost = x_new, cost_new
                mu = max(mu * mu_down, 1e-15)
                need_new = True
                if rel < ftol:
                    status = "ftol"
                elif small_step:
                    status = "xtol"
                break
            mu *= mu_up
            if mu > mu_max:
                break
        if mu > mu_max:
            status = "mu_max"
            break
        if status in ("ftol", "xtol"):
            break
        history.append(cost)
        if stall_tol > 0 and len(history) > stall_window:
            old_cost = history[-1 - stall_window]
            if old_cost - cost < stall_tol * old_cost:
                status = "stall"
                break
    success = status != "max_iter"
    messages = {
        "ftol": "the cost stopped decreasing (relative change below ftol)",
        "gtol": "the gradient vanished",
        "xtol": "the step became negligible",
        "max_iter": "the iteration limit was reached",
        "stall": "the cost decreased by less than stall_tol over the last stall_window steps",
        "mu_max": "no step lowers the cost any more (damping at its limit): a local minimum",
    }
    if status == "mu_max":
        success = True
    logger.debug("LM: %s after %d steps, cost %.6g", status, it, cost)
    return LMResult(
        x=x,
        cost=cost,
        n_iter=it,
        n_jac=n_jac,
        success=success,
        status=status,
        message=messages[status],
    )
