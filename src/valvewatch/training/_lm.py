"""Levenberg-Marquardt for nonlinear least squares with an analytic Jacobian."""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._errors import check_param

__all__ = ["LMResult", "levenberg_marquardt"]

logger = logging.getLogger(__name__)

ResidualFn = Callable[[NDArray[np.float64], bool], tuple[NDArray[np.float64], NDArray[np.float64]]]


_MESSAGES = {
    "ftol": "the cost stopped decreasing (relative change below ftol)",
    "gtol": "the gradient vanished",
    "xtol": "the step became negligible",
    "max_iter": "the iteration limit was reached",
    "stall": "the cost decreased by less than stall_tol over the last stall_window steps",
    "mu_max": "no step lowers the cost any more (damping at its limit): a local minimum",
}


def _normal_system(
    jac: NDArray[np.float64], r: NDArray[np.float64], n: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``J'J`` and ``J'r`` for ``n`` parameters."""
    from ._kernels import normal_equations

    h = np.empty((n, n))
    g = np.empty(n)
    normal_equations(
        np.asarray(jac, dtype=np.float64), np.ascontiguousarray(r, dtype=np.float64), h, g
    )
    return h, g


@dataclass(frozen=True)
class _Damping:
    """Growth of ``mu`` on a refused step, shrink on a taken one, give-up level; ``xtol``."""

    mu_up: float
    mu_down: float
    mu_max: float
    xtol: float


@dataclass(frozen=True)
class _Step:
    """Outcome of :func:`_damped_steps`: the (possibly unchanged) point and damping."""

    x: NDArray[np.float64]
    cost: float
    mu: float
    it: int
    accepted: bool
    rel: float = 0.0
    small: bool = False


def _damped_steps(
    fun: ResidualFn,
    x: NDArray[np.float64],
    cost: float,
    h: NDArray[np.float64],
    g: NDArray[np.float64],
    mu: float,
    it: int,
    max_iter: int,
    damping: _Damping,
) -> _Step:
    """Try ``(J'J + mu D) dx = -J'r`` with growing ``mu`` until a step lowers the cost.

    Stops at the first step that lowers the cost (accepted; ``mu`` shrinks),
    when ``mu`` passes ``mu_max``, or at the iteration limit. Every try counts
    as an iteration.
    """
    diag = np.diag(h).copy()
    diag = np.maximum(diag, 1e-12 * max(float(diag.max(initial=0.0)), 1e-300))
    while it < max_iter:
        it += 1
        a = h + mu * np.diag(diag)
        try:
            step = -np.linalg.solve(a, g)
        except np.linalg.LinAlgError:
            mu *= damping.mu_up
            if mu > damping.mu_max:
                break
            continue
        x_new = x + step
        r_new, _ = fun(x_new, False)
        cost_new = 0.5 * float(r_new @ r_new)
        if np.isfinite(cost_new) and cost_new < cost:
            rel = (cost - cost_new) / max(cost, 1e-300)
            xtol = damping.xtol
            small = float(np.linalg.norm(step)) <= xtol * (xtol + float(np.linalg.norm(x)))
            mu = max(mu * damping.mu_down, 1e-15)
            return _Step(x_new, cost_new, mu, it, True, rel, small)
        mu *= damping.mu_up
        if mu > damping.mu_max:
            break
    return _Step(x, cost, mu, it, False)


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
    with _single_blas_thread():
        return _levenberg_marquardt(
            fun, x0, max_iter, ftol, gtol, xtol, mu0,
            _Damping(mu_up=mu_up, mu_down=mu_down, mu_max=mu_max, xtol=xtol),
            stall_tol, stall_window,
        )  # fmt: skip


def _single_blas_thread() -> contextlib.AbstractContextManager[object]:
    """Limit BLAS/LAPACK to one thread for the solves of one fit.

    The damped systems are small (tens to a few hundred parameters). From about 100
    unknowns OpenBLAS solves them with several threads, which busy-wait for one another:
    on a loaded machine a 103 x 103 solve took 75 ms instead of 2.7 ms single-threaded
    (150 x 150: 730 ms against 4.9 ms), and a fit of a 103-parameter network 90 s of CPU
    time. One thread also makes the result independent of the machine's core count.
    """
    global _CONTROLLER
    try:
        if _CONTROLLER is None:
            from threadpoolctl import ThreadpoolController

            _CONTROLLER = ThreadpoolController()
        return _CONTROLLER.limit(limits=1, user_api="blas")
    except Exception:  # threadpoolctl missing or unable to act: solve as before
        logger.debug("cannot limit the BLAS threads; solving with the library's default")
        return contextlib.nullcontext()


_CONTROLLER: Any = None


def _levenberg_marquardt(
    fun: ResidualFn,
    x0: NDArray[np.float64],
    max_iter: int,
    ftol: float,
    gtol: float,
    xtol: float,
    mu0: float,
    damping: _Damping,
    stall_tol: float,
    stall_window: int,
) -> LMResult:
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
        h, g = _normal_system(jac, r, x.size)
        if float(np.max(np.abs(g), initial=0.0)) <= gtol * (1.0 + cost):
            status = "gtol"
            break
        step = _damped_steps(fun, x, cost, h, g, mu, it, max_iter, damping)
        x, cost, mu, it, need_new = step.x, step.cost, step.mu, step.it, step.accepted
        reason = _stop_reason(step, damping.mu_max, ftol, history, stall_tol, stall_window)
        if reason is not None:
            status = reason
            break
    logger.debug("LM: %s after %d steps, cost %.6g", status, it, cost)
    # reaching mu_max is a local minimum: a success, like the tolerances
    success = status != "max_iter"
    return LMResult(x, cost, it, n_jac, success, status, _MESSAGES[status])


def _stop_reason(
    step: _Step,
    mu_max: float,
    ftol: float,
    history: list[float],
    stall_tol: float,
    stall_window: int,
) -> str | None:
    """Status that ends the run after ``step``, or None; appends the cost to ``history``."""
    if step.mu > mu_max:
        return "mu_max"
    if step.accepted and step.rel < ftol:
        return "ftol"
    if step.accepted and step.small:
        return "xtol"
    history.append(step.cost)
    if stall_tol > 0 and len(history) > stall_window:
        old_cost = history[-1 - stall_window]
        if old_cost - step.cost < stall_tol * old_cost:
            return "stall"
    return None
