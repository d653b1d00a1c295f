"""Prediction with a fitted network (or the mean of an ensemble's): inputs, initial state, runs."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from ._network import Orders, Scaling, extra_lags, free_run_python, n_params, no_extra

__all__ = ["Network", "as_batch", "extra_batch", "initial_state", "record_runner"]

Batch = NDArray[np.float64]

#: Free runs of at most this many sample-parameters (samples x parameters x members), in
#: all, run in Python while numba's compiled kernel is not loaded yet: loading it costs
#: 0.3 to 0.6 s in a fresh process, the Python run about 0.15 us per sample-parameter.
#: A process that runs more (many records, or long ones) loads the kernel, once.
PYTHON_RUN_LIMIT = 1_500_000
_python_work = 0  # sample-parameters run in Python so far in this process


_loaded = False  # the compiled kernel, once loaded, stays loaded


def _kernel_loaded() -> bool:
    """Whether this process has loaded the compiled free-run kernel already."""
    global _loaded
    if not _loaded:
        kernels = sys.modules.get(f"{__package__}._kernels")
        _loaded = kernels is not None and bool(kernels.free_run_batch.signatures)
    return _loaded


def _in_python(work: int) -> bool:
    """Whether a free run of ``work`` sample-parameters is to run in Python (and count it)."""
    global _python_work
    if _python_work + work > PYTHON_RUN_LIMIT or _kernel_loaded():
        return False
    _python_work += work
    return True


def _require_finite(name: str, a: NDArray[np.float64]) -> None:
    """The one check that an array argument holds no NaN or infinite value."""
    bad = int(a.size - np.count_nonzero(np.isfinite(a)))
    if bad:
        raise ParameterError(
            parameter=name,
            expected="finite numbers",
            given=a,
            shown=f"{bad} NaN or infinite value{'s' if bad > 1 else ''}",
        )


def as_batch(u: ArrayLike, y: ArrayLike | None) -> tuple[Batch, Batch | None, bool]:
    """Check ``u`` (and ``y``) and give them as contiguous (batch, n) arrays.

    Returns ``(u2, y2, single)``; ``single`` is true for a 1-D ``u``.
    """
    ua = np.asarray(u, dtype=np.float64)
    if ua.ndim not in (1, 2) or ua.shape[-1] == 0:
        raise ParameterError(
            parameter="u",
            expected="an array of shape (n,) or (batch, n), n >= 1",
            given=u,
            shown=f"shape {ua.shape}",
        )
    _require_finite("u", ua)
    u2 = np.ascontiguousarray(np.atleast_2d(ua))
    if y is None:
        return u2, None, ua.ndim == 1
    ya = np.asarray(y, dtype=np.float64)
    if ya.shape != ua.shape:
        raise ParameterError(
            parameter="y",
            expected=f"an array of the shape of 'u' {ua.shape}",
            given=y,
            shown=f"shape {ya.shape}",
        )
    _require_finite("y", ya)
    return u2, np.ascontiguousarray(np.atleast_2d(ya)), ua.ndim == 1


def extra_batch(extra: ArrayLike | None, u2: Batch, single: bool, n_extra: int) -> Batch:
    """The extra inputs as a contiguous (batch, n, n_extra) array, checked against ``u``.

    ``extra`` has shape (n, n_extra) for a single record (``single``), (batch, n,
    n_extra) for a batch; ``None`` for a model without extra inputs. A model with
    extra inputs needs them, and one without refuses them.
    """
    nb_, n = u2.shape
    if extra is None:
        if n_extra:
            raise ParameterError(
                parameter="extra",
                expected=f"the {n_extra} extra measured input(s) this model takes, of shape "
                f"({n}, {n_extra})",
                given=None,
            )
        return no_extra(n, nb_)
    ea = np.asarray(extra, dtype=np.float64)
    if not n_extra:
        raise ParameterError(
            parameter="extra",
            expected="None: it is for a model trained with extra measured inputs, and this "
            "model has none",
            given=extra,
            shown=f"an array of shape {ea.shape}",
        )
    want = (n, n_extra) if single else (nb_, n, n_extra)
    if single and ea.shape == (n,) and n_extra == 1:
        ea = ea[:, None]
    if ea.shape != want:
        raise ParameterError(
            parameter="extra",
            expected=f"an array of shape {want} for this input and model ({n_extra} extra "
            "input(s))",
            given=extra,
            shown=f"shape {ea.shape}",
        )
    _require_finite("extra", ea)
    return np.ascontiguousarray(ea.reshape(nb_, n, n_extra))


def initial_state(
    u2: Batch, y2: Batch | None, y_init: ArrayLike | None, lag: int, scaling: Scaling
) -> Batch:
    """The ``lag`` outputs (batch, lag) that start each free-run recurrence.

    ``y_init`` when given (scalar, (lag,), (batch, lag), or (batch,) when
    ``lag == 1``); else the first ``lag`` samples of ``y2``, or of ``u2``
    clipped to the output range (a valve at rest at its first demand).
    """
    nb_, n = u2.shape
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
                parameter="y_init",
                expected=f"a scalar, shape ({lag},) or ({nb_}, {lag}) for this model (max lag "
                f"{lag})",
                given=y_init,
                shown=f"shape {yi.shape}",
            )
        _require_finite("y_init", out)
        return np.ascontiguousarray(out)
    m = min(lag, n)
    src = y2 if y2 is not None else u2
    out = np.empty((nb_, lag))
    out[:, :m] = src[:, :m]
    if m < lag:
        out[:, m:] = src[:, m - 1 : m]
    if y2 is None:
        out = np.clip(out, scaling.y_low, scaling.y_high)
    return np.ascontiguousarray(out)


#: Batches of at most this many samples are predicted in the calling thread.
_SERIAL_SAMPLES = 20_000


@dataclass(frozen=True, eq=False)
class Network:
    """A fitted network: orders, scaling, units and the parameter rows of its members."""

    orders: Orders
    scaling: Scaling
    n_sigmoids: int
    members: NDArray[np.float64]

    @cached_property
    def _extra_lags(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        return extra_lags(self.orders)

    def one_step(self, u2: Batch, y2: Batch, v3: Batch | None = None) -> Batch:
        """Mean one-step-ahead prediction of the members (lagged outputs measured);
        ``v3`` (batch, n, n_extra) holds the extra inputs."""
        from ._kernels import forward

        o, s = self.orders, self.scaling
        nb_, n = u2.shape
        uf, yf = u2.ravel(), y2.ravel()
        vf = (
            no_extra(uf.size)
            if v3 is None
            else np.ascontiguousarray(v3.reshape(uf.size, v3.shape[-1]))
        )
        e_nb, e_nk = self._extra_lags
        starts = np.arange(nb_, dtype=np.int64) * n
        stops = starts + n
        out = np.empty(uf.size)
        acc = np.zeros(uf.size)
        for th in self.members:
            forward(
                th, uf, vf, yf, starts, stops, o.na, o.nb, o.nk, o.n_du, e_nb, e_nk,
                s.x_offset, s.x_scale, s.y_low, s.y_high, self.n_sigmoids,
                False, False, out, np.empty((0, 0)),
            )  # fmt: skip
            acc += out
        res: Batch = (acc / len(self.members)).reshape(u2.shape)
        return res

    def _runner(self, u2: Batch) -> Callable[..., None]:
        """The free-run kernel for the batch ``u2``: Python for a little work before the
        compiled one is loaded, the serial kernel for a few samples, else the parallel one."""
        work = u2.size * len(self.members) * n_params(self.orders.n_regressors, self.n_sigmoids)
        if _in_python(work):
            return free_run_python
        if u2.size <= _SERIAL_SAMPLES:
            # a few short records (the streaming detector's): no thread start for each call
            from ._kernels import free_run_serial

            return free_run_serial
        from ._kernels import free_run_batch

        return free_run_batch

    def free_run_blocks(
        self, u2: Batch, y0: Batch, v3: Batch | None, stops: Sequence[int]
    ) -> Iterator[Batch]:
        """:meth:`free_run` of a batch of one record in pieces that end at ``stops``
        (increasing, the last the record's length): yields each piece's mean prediction,
        shape (1, piece), with the numbers of the whole run. Each member's recurrence
        carries its own last ``lag`` outputs to the next piece, which is run with the
        ``lag`` inputs before it (its first regressors read them) on the kernel the whole
        record would have used; a piece's members are summed in the whole run's order."""
        o, s = self.orders, self.scaling
        n, lag = u2.shape[1], y0.shape[1]
        if u2.shape[0] != 1 or n <= lag or len(stops) <= 1:
            yield self.free_run(u2, y0, v3)
            return
        v = no_extra(n, 1) if v3 is None else v3
        e_nb, e_nk = self._extra_lags
        run = self._runner(u2)
        states = [y0] * len(self.members)
        a = 0
        for b in stops:
            lo = 0 if a == 0 else a - lag
            if not (max(a, lag) < b <= n):
                raise ValueError(f"no piece {a}:{b} of a {n}-sample record (lag {lag})")
            ub, vb = np.ascontiguousarray(u2[:, lo:b]), np.ascontiguousarray(v[:, lo:b])
            out2, res = np.empty_like(ub), np.zeros_like(ub)
            for m, th in enumerate(self.members):
                run(
                    th, ub, vb, states[m], o.na, o.nb, o.nk, o.n_du, e_nb, e_nk,
                    s.x_offset, s.x_scale, s.y_low, s.y_high, self.n_sigmoids, out2,
                )  # fmt: skip
                res += out2
                states[m] = out2[:, -lag:].copy()
            res /= len(self.members)
            yield res[:, a - lo :]
            a = b

    def free_run(self, u2: Batch, y0: Batch, v3: Batch | None = None) -> Batch:
        """Mean free-run prediction of the members from the initial state ``y0`` (batch, lag);
        ``v3`` (batch, n, n_extra) holds the extra inputs."""
        o, s = self.orders, self.scaling
        out2 = np.empty_like(u2)
        res = np.zeros_like(u2)
        v = no_extra(u2.shape[1], u2.shape[0]) if v3 is None else v3
        e_nb, e_nk = self._extra_lags
        run = self._runner(u2)
        for th in self.members:
            run(
                th, u2, v, y0, o.na, o.nb, o.nk, o.n_du, e_nb, e_nk,
                s.x_offset, s.x_scale, s.y_low, s.y_high, self.n_sigmoids, out2,
            )  # fmt: skip
            res += out2
        res /= len(self.members)
        if u2.shape[1] < y0.shape[1]:
            res[:] = y0[:, : u2.shape[1]]
        return res


def record_runner(net: Network) -> Callable[[Batch, Batch], Batch]:
    """``run(u2, y0)``: ``net.free_run(u2, y0)`` of one record (shape (1, n)) without extra
    inputs, the compiled kernel's other arguments prepared once: the same numbers, for the
    streaming detector's many short runs. Until the kernel is loaded, and for a record
    that ``free_run`` would run otherwise, it is ``free_run`` itself."""
    o, s = net.orders, net.scaling
    e_nb, e_nk = net._extra_lags
    members = list(net.members)
    lag = o.max_lag

    def run(u2: Batch, y0: Batch) -> Batch:
        n = u2.shape[1]
        if not _kernel_loaded() or n < lag or n > _SERIAL_SAMPLES:
            return net.free_run(u2, y0)
        from ._kernels import free_run_serial

        v = no_extra(n, 1)
        out = np.empty_like(u2)
        res = np.zeros_like(u2)
        for th in members:
            free_run_serial(
                th, u2, v, y0, o.na, o.nb, o.nk, o.n_du, e_nb, e_nk,
                s.x_offset, s.x_scale, s.y_low, s.y_high, net.n_sigmoids, out,
            )  # fmt: skip
            res += out
        res /= len(members)
        return res

    return run
