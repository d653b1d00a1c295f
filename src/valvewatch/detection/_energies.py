"""Signal energies over windows: the paper's features ``E_u``, ``E_y``, ``E_r``.

The paper integrates the squared input, output and residual over 160 samples. Here the
"energy" of a signal ``x`` over a window ``[start, end)`` is the plain sum of squares
``sum(x[k]**2)`` of the normalised signal (u and y in 0..1, so the unit is
"(fraction of range)^2 x samples"), exactly as the paper.

For a signal that lives in 0..1 the raw sum of squares mostly measures the operating
point, not how much the valve was excited: a valve parked at 80 % has a large ``E_u``.
Two mean-removed variants are therefore also computed,
``sum((x - mean_window(x))**2)`` for the input and the output (``input_centred``,
``output_centred``): these measure the excitation inside the window and are what a
statistic normalised "by the input excitation" should use. The residual energy is not
centred: a constant residual (a pressure offset, a sensor bias) is exactly what must be
detected.

Windows
-------
``window_bounds(n, window, step)`` gives the windows of a record of ``n`` samples:
consecutive (``step = window``, the default) or sliding (``step < window``). Windows are
whole: trailing samples that do not fill a window are not scored.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError

__all__ = [
    "DEFAULT_WINDOW",
    "FEATURES",
    "WindowEnergies",
    "record_energies",
    "window_bounds",
    "window_energies",
]

DEFAULT_WINDOW = 160
FEATURES: tuple[str, ...] = ("input", "output", "residual")


def _check_int(name: str, v: object, low: int) -> int:
    if not (isinstance(v, int | np.integer) and not isinstance(v, bool) and v >= low):
        raise ParameterError(parameter=name, expected=f"an integer >= {low}", given=v)
    return int(v)


def window_bounds(
    n: int, window: int = DEFAULT_WINDOW, step: int | None = None
) -> NDArray[np.int64]:
    """Start and end (half-open) of every whole window in a record of ``n`` samples.

    Parameters
    ----------
    n : int
        Number of samples of the record.
    window : int
        Samples per window (default 160, the paper's).
    step : int, optional
        Samples between the starts of consecutive windows; default ``window``
        (consecutive, non-overlapping windows). ``step < window`` gives sliding windows.

    Returns
    -------
    ndarray of shape (n_windows, 2)
        ``[start, end)`` of each window; empty when ``n < window``.

    Examples
    --------
    >>> window_bounds(10, 4).tolist()
    [[0, 4], [4, 8]]
    >>> window_bounds(10, 4, step=3).tolist()
    [[0, 4], [3, 7], [6, 10]]
    """
    n = _check_int("n", n, 0)
    window = _check_int("window", window, 2)
    step = window if step is None else _check_int("step", step, 1)
    if n < window:
        return np.zeros((0, 2), dtype=np.int64)
    starts = np.arange(0, n - window + 1, step, dtype=np.int64)
    return np.stack([starts, starts + window], axis=1)


@dataclass(frozen=True, eq=False)
class WindowEnergies:
    """Energies of input, output and residual over a set of windows.

    Attributes
    ----------
    start, end : ndarray of int, shape (n_windows,)
        Half-open sample range of each window in its record.
    input, output, residual : ndarray of shape (n_windows,)
        Sums of squares of the normalised input ``u``, output ``y`` and residual
        ``r = y - yhat`` over each window (the paper's ``E_u``, ``E_y``, ``E_r``).
    input_centred, output_centred : ndarray of shape (n_windows,)
        Sums of squares of ``u`` and ``y`` minus their window means: the excitation.
    """

    start: NDArray[np.int64]
    end: NDArray[np.int64]
    input: NDArray[np.float64]
    output: NDArray[np.float64]
    residual: NDArray[np.float64]
    input_centred: NDArray[np.float64]
    output_centred: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.start.size)

    def features(self) -> NDArray[np.float64]:
        """The paper's classifier input: columns ``E_u, E_y, E_r``, shape (n_windows, 3)."""
        return np.stack([self.input, self.output, self.residual], axis=1)

    def take(self, index: ArrayLike) -> WindowEnergies:
        """The windows selected by ``index`` (integers or a boolean mask)."""
        idx = np.asarray(index)
        return WindowEnergies(*(getattr(self, f)[idx] for f in self.__dataclass_fields__))

    @staticmethod
    def concatenate(parts: list[WindowEnergies]) -> WindowEnergies:
        """Join several sets of windows (for example of several segments) in order."""
        if not parts:
            e = np.zeros(0)
            i = np.zeros(0, dtype=np.int64)
            return WindowEnergies(i, i, e, e, e, e, e)
        return WindowEnergies(
            *(
                np.concatenate([getattr(p, f) for p in parts])
                for f in WindowEnergies.__dataclass_fields__
            )
        )

    def shifted(self, offset: int) -> WindowEnergies:
        """The same windows with ``start`` and ``end`` moved by ``offset`` samples."""
        return WindowEnergies(
            self.start + offset,
            self.end + offset,
            self.input,
            self.output,
            self.residual,
            self.input_centred,
            self.output_centred,
        )


def _sums(
    x: NDArray[np.float64], bounds: NDArray[np.int64], window: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sum of squares and centred sum of squares of ``x`` over equal-length windows."""
    starts = bounds[:, 0]
    view = sliding_window_view(x, window)
    sq = np.empty(starts.size)
    cen = np.empty(starts.size)
    chunk = 4096  # bounds the memory of the gathered windows
    for a in range(0, starts.size, chunk):
        w = view[starts[a : a + chunk]]
        sq[a : a + chunk] = np.einsum("ij,ij->i", w, w)
        d = w - w.mean(axis=1, keepdims=True)
        cen[a : a + chunk] = np.einsum("ij,ij->i", d, d)
    return sq, cen


def window_energies(
    u: ArrayLike,
    y: ArrayLike,
    r: ArrayLike,
    window: int = DEFAULT_WINDOW,
    step: int | None = None,
) -> WindowEnergies:
    """Energies of input, output and residual over the windows of one record.

    Parameters
    ----------
    u, y, r : array_like of shape (n_samples,)
        Normalised input, measured output and residual ``y - yhat``.
    window, step : int
        See :func:`window_bounds`.

    Returns
    -------
    WindowEnergies
        One entry per whole window, in order of ``start``.

    Examples
    --------
    >>> import numpy as np
    >>> e = window_energies(np.full(8, 0.5), np.ones(8), np.zeros(8), window=4)
    >>> e.input.tolist(), e.output.tolist(), e.residual.tolist()
    ([1.0, 1.0], [4.0, 4.0], [0.0, 0.0])
    """
    arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (u, y, r)]
    for name, a in zip("uyr", arrays, strict=True):
        if a.ndim != 1:
            raise ParameterError(f"The '{name}' argument must be 1-D. Got shape {a.shape}.")
    if not (arrays[0].shape == arrays[1].shape == arrays[2].shape):
        raise ParameterError(
            f"The 'u', 'y' and 'r' arguments must have equal lengths. Got "
            f"{arrays[0].size}, {arrays[1].size} and {arrays[2].size}."
        )
    bounds = window_bounds(arrays[0].size, window, step)
    if bounds.shape[0] == 0:
        return WindowEnergies.concatenate([])
    eu, euc = _sums(arrays[0], bounds, int(window))
    ey, eyc = _sums(arrays[1], bounds, int(window))
    er, _ = _sums(arrays[2], bounds, int(window))
    return WindowEnergies(bounds[:, 0].copy(), bounds[:, 1].copy(), eu, ey, er, euc, eyc)


def one_window_energies(
    u: NDArray[np.float64], y: NDArray[np.float64], r: NDArray[np.float64]
) -> WindowEnergies:
    """:func:`record_energies` of one record of 1-D float64 arrays of one length, unchecked
    (the same numbers: the same row-wise sums; for the streaming detector's windows)."""
    n = u.size
    x = np.empty((3, n))
    x[0], x[1], x[2] = u, y, r
    sq = np.einsum("ij,ij->i", x, x)
    d = x[:2] - np.add.reduce(x[:2], axis=1, keepdims=True) / n  # the mean, as mean() has it
    cen = np.einsum("ij,ij->i", d, d)
    i = np.array([0, n], dtype=np.int64)
    return WindowEnergies(i[:1], i[1:], sq[0:1], sq[1:2], sq[2:3], cen[0:1], cen[1:2])


def record_energies(u: ArrayLike, y: ArrayLike, r: ArrayLike) -> WindowEnergies:
    """Energies of a batch of records, each record one window (the paper's trials).

    Parameters
    ----------
    u, y, r : array_like of shape (n_records, n_samples)
        Input, output and residual of each record.

    Returns
    -------
    WindowEnergies
        One entry per record, ``start = 0`` and ``end = n_samples``.
    """
    ua, ya, ra = (np.atleast_2d(np.asarray(a, dtype=np.float64)) for a in (u, y, r))
    if not (ua.ndim == 2 and ua.shape == ya.shape == ra.shape):
        raise ParameterError(
            "The 'u', 'y' and 'r' arguments must have one shape (n_records, n_samples). Got "
            f"{ua.shape}, {ya.shape} and {ra.shape}."
        )
    n_rec, n = ua.shape

    def sq(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.einsum("ij,ij->i", a, a)

    def cen(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return sq(a - a.mean(axis=1, keepdims=True))

    return WindowEnergies(
        np.zeros(n_rec, dtype=np.int64),
        np.full(n_rec, n, dtype=np.int64),
        sq(ua),
        sq(ya),
        sq(ra),
        cen(ua),
        cen(ya),
    )
