"""Free runs of many valves' networks in one compiled call (the live monitor's bursts).

When a plant's valves are in step, their windows end together and the monitor runs a
few new samples through each valve's network at once. :func:`free_run_many` groups
those runs by the networks' shape (orders, sigmoids, ensemble members) and runs each
group in one call of the compiled kernel (:func:`._kernels.free_run_rows`), every row
with its own parameters and scaling, instead of a call per valve. Each run gives the
numbers its own :class:`FreeRun` gives, to the bit: the same compiled row loop, and the
ensemble's members summed in the same order.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ._prediction import _SERIAL_SAMPLES, Network, _kernel_loaded, record_runner

__all__ = ["FreeRun", "free_run_many"]

Array = NDArray[np.float64]


class FreeRun:
    """``run(u, y_init)``: the free run ``model.predict(u, y_init=y_init)`` of one 1-D
    float64 ``u`` that the caller has checked (finite, not empty), from ``y_init`` of shape
    ``(max_lag,)``, with the same numbers; the checks and set-up are done once, at
    construction, for callers that make many short runs (the streaming detector).

    Parameters
    ----------
    net : Network
        A single-input network (checked by the caller).
    """

    def __init__(self, net: Network) -> None:
        self.net = net
        self.lag = net.orders.max_lag
        self._record = record_runner(net)

    def __call__(self, u: Array, y_init: Array) -> Array:
        u2 = np.ascontiguousarray(u, dtype=np.float64).reshape(1, -1)
        y0 = np.array(y_init, dtype=np.float64).reshape(1, self.lag)
        out: Array = self._record(u2, y0)[0]
        return out


def free_run_many(
    runs: Sequence[FreeRun], u: Sequence[Array], y_init: Sequence[Array]
) -> list[Array]:
    """``[runs[i](u[i], y_init[i]) for i ...]``, the same numbers, in few compiled calls.

    Runs whose network has the same shape are one call of the kernel; a run that its
    own :class:`FreeRun` would not give to the serial kernel (the kernel not loaded
    yet in this process, a record shorter than the lag or very long) is run by it.

    Parameters
    ----------
    runs : sequence of FreeRun
    u : sequence of ndarray of shape (n_i,)
        Each run's normalised input (checked by the caller: finite, not empty).
    y_init : sequence of ndarray of shape (max_lag_i,)
        Each run's initial state.
    """
    out: list[Array | None] = [None] * len(runs)
    groups: dict[tuple[int, ...], list[int]] = {}
    loaded = _kernel_loaded()
    for i, run in enumerate(runs):
        net, n = run.net, u[i].size
        if not loaded or n < run.lag or n > _SERIAL_SAMPLES:
            out[i] = run(u[i], y_init[i])
            continue
        o = net.orders
        key = (o.na, o.nb, o.nk, o.n_du, net.n_sigmoids, *net.members.shape)
        groups.setdefault(key, []).append(i)
    for key, idx in groups.items():
        rows = _run_group(key, [runs[i].net for i in idx], u, y_init, idx)
        for i, row in zip(idx, rows, strict=True):
            out[i] = row
    return [x for x in out if x is not None]


def _run_group(
    key: tuple[int, ...],
    nets: list[Network],
    u: Sequence[Array],
    y_init: Sequence[Array],
    idx: list[int],
) -> list[Array]:
    """One kernel call per ensemble member over the rows ``idx`` of networks of one shape."""
    from ._kernels import free_run_rows

    first = nets[0]
    o, n_members = first.orders, first.members.shape[0]
    thetas, x_off, x_scale, y_low, y_high = _stacked(key, nets)
    sizes = np.array([u[i].size for i in idx], dtype=np.int64)
    u2 = np.zeros((len(idx), int(sizes.max())))
    for r, i in enumerate(idx):
        u2[r, : sizes[r]] = u[i]
    y0 = np.stack([y_init[i] for i in idx]).astype(np.float64, copy=False)
    out = np.zeros_like(u2)
    res = np.zeros_like(u2)
    for j in range(n_members):
        free_run_rows(
            thetas[j], u2, sizes, y0, o.na, o.nb, o.nk, o.n_du,
            x_off, x_scale, y_low, y_high, first.n_sigmoids, out,
        )  # fmt: skip
        res += out
    res /= n_members
    return [res[r, : sizes[r]] for r in range(len(idx))]


#: The last group's stacked parameters, by shape: a burst's groups are the same valves
#: from one window end to the next. Kept with the networks themselves (compared by
#: identity), so a network freed and another made at its address is never mistaken.
_STACKED: dict[tuple[int, ...], tuple[list[Network], tuple[Array, ...]]] = {}


def _stacked(key: tuple[int, ...], nets: list[Network]) -> tuple[Array, ...]:
    """Per member, the rows' parameters (b, n_params), and the rows' scaling."""
    first = nets[0]
    kept = _STACKED.get(key)
    if (
        kept is not None
        and len(kept[0]) == len(nets)
        and all(a is b for a, b in zip(kept[0], nets, strict=True))
    ):
        return kept[1]
    arrays = (
        np.stack([np.stack([net.members[j] for net in nets]) for j in range(len(first.members))]),
        np.stack([net.scaling.x_offset for net in nets]),
        np.stack([net.scaling.x_scale for net in nets]),
        np.array([net.scaling.y_low for net in nets], dtype=np.float64),
        np.array([net.scaling.y_high for net in nets], dtype=np.float64),
    )
    _STACKED[key] = (list(nets), arrays)
    return arrays
