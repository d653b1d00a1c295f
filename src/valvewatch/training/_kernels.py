"""The normal equations of a Levenberg-Marquardt step, compiled with numba.

Imported by the step that needs them, not with the package: numba takes longer to
load than a command that trains nothing takes to run.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["normal_equations"]

_Vec = NDArray[np.float64]
_Mat = NDArray[np.float64]


@numba.njit(cache=True, inline="always")
def _dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """``a . b`` summed in eight interleaved lanes, then pairwise, then the tail.

    The order of every addition is fixed by the code, not by the compiler (no fastmath), so
    the sum is the same on every CPU: with fastmath the compiler reassociated the sum to
    the width of the machine's vectors, and one seed trained another network on a machine
    with other vector units. The eight lanes are independent, so they still vectorise.
    """
    m = a.shape[0]
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    k = 0
    while k + 8 <= m:
        s0 += a[k] * b[k]
        s1 += a[k + 1] * b[k + 1]
        s2 += a[k + 2] * b[k + 2]
        s3 += a[k + 3] * b[k + 3]
        s4 += a[k + 4] * b[k + 4]
        s5 += a[k + 5] * b[k + 5]
        s6 += a[k + 6] * b[k + 6]
        s7 += a[k + 7] * b[k + 7]
        k += 8
    tail = 0.0
    while k < m:
        tail += a[k] * b[k]
        k += 1
    return (((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))) + tail


@numba.njit(cache=True, inline="always")
def _lanes4(a: _Vec, b0: _Vec, b1: _Vec, b2: _Vec, b3: _Vec, k0: int, k1: int, acc: _Mat) -> None:
    """Samples ``k0:k1`` (multiples of 8) of ``a . b0`` .. ``a . b3`` added to their
    eight lanes ``acc[0..3]``, each lane summed in :func:`_dot`'s order: ``a`` is read
    once for four products."""
    s00, s01, s02, s03 = acc[0, 0], acc[0, 1], acc[0, 2], acc[0, 3]
    s04, s05, s06, s07 = acc[0, 4], acc[0, 5], acc[0, 6], acc[0, 7]
    s10, s11, s12, s13 = acc[1, 0], acc[1, 1], acc[1, 2], acc[1, 3]
    s14, s15, s16, s17 = acc[1, 4], acc[1, 5], acc[1, 6], acc[1, 7]
    s20, s21, s22, s23 = acc[2, 0], acc[2, 1], acc[2, 2], acc[2, 3]
    s24, s25, s26, s27 = acc[2, 4], acc[2, 5], acc[2, 6], acc[2, 7]
    s30, s31, s32, s33 = acc[3, 0], acc[3, 1], acc[3, 2], acc[3, 3]
    s34, s35, s36, s37 = acc[3, 4], acc[3, 5], acc[3, 6], acc[3, 7]
    k = k0
    while k < k1:
        x = a[k + 0]
        s00 += x * b0[k + 0]
        s10 += x * b1[k + 0]
        s20 += x * b2[k + 0]
        s30 += x * b3[k + 0]
        x = a[k + 1]
        s01 += x * b0[k + 1]
        s11 += x * b1[k + 1]
        s21 += x * b2[k + 1]
        s31 += x * b3[k + 1]
        x = a[k + 2]
        s02 += x * b0[k + 2]
        s12 += x * b1[k + 2]
        s22 += x * b2[k + 2]
        s32 += x * b3[k + 2]
        x = a[k + 3]
        s03 += x * b0[k + 3]
        s13 += x * b1[k + 3]
        s23 += x * b2[k + 3]
        s33 += x * b3[k + 3]
        x = a[k + 4]
        s04 += x * b0[k + 4]
        s14 += x * b1[k + 4]
        s24 += x * b2[k + 4]
        s34 += x * b3[k + 4]
        x = a[k + 5]
        s05 += x * b0[k + 5]
        s15 += x * b1[k + 5]
        s25 += x * b2[k + 5]
        s35 += x * b3[k + 5]
        x = a[k + 6]
        s06 += x * b0[k + 6]
        s16 += x * b1[k + 6]
        s26 += x * b2[k + 6]
        s36 += x * b3[k + 6]
        x = a[k + 7]
        s07 += x * b0[k + 7]
        s17 += x * b1[k + 7]
        s27 += x * b2[k + 7]
        s37 += x * b3[k + 7]
        k += 8
    acc[0, 0], acc[0, 1], acc[0, 2], acc[0, 3] = s00, s01, s02, s03
    acc[0, 4], acc[0, 5], acc[0, 6], acc[0, 7] = s04, s05, s06, s07
    acc[1, 0], acc[1, 1], acc[1, 2], acc[1, 3] = s10, s11, s12, s13
    acc[1, 4], acc[1, 5], acc[1, 6], acc[1, 7] = s14, s15, s16, s17
    acc[2, 0], acc[2, 1], acc[2, 2], acc[2, 3] = s20, s21, s22, s23
    acc[2, 4], acc[2, 5], acc[2, 6], acc[2, 7] = s24, s25, s26, s27
    acc[3, 0], acc[3, 1], acc[3, 2], acc[3, 3] = s30, s31, s32, s33
    acc[3, 4], acc[3, 5], acc[3, 6], acc[3, 7] = s34, s35, s36, s37


@numba.njit(cache=True, inline="always")
def _lanes1(a: _Vec, b: _Vec, k0: int, k1: int, acc: _Vec) -> None:
    """Samples ``k0:k1`` (multiples of 8) of ``a . b`` added to its eight lanes ``acc``."""
    s0, s1, s2, s3, s4, s5, s6, s7 = acc[0], acc[1], acc[2], acc[3], acc[4], acc[5], acc[6], acc[7]
    k = k0
    while k < k1:
        s0 += a[k] * b[k]
        s1 += a[k + 1] * b[k + 1]
        s2 += a[k + 2] * b[k + 2]
        s3 += a[k + 3] * b[k + 3]
        s4 += a[k + 4] * b[k + 4]
        s5 += a[k + 5] * b[k + 5]
        s6 += a[k + 6] * b[k + 6]
        s7 += a[k + 7] * b[k + 7]
        k += 8
    acc[0], acc[1], acc[2], acc[3], acc[4], acc[5], acc[6], acc[7] = s0, s1, s2, s3, s4, s5, s6, s7


#: Samples of the Jacobian taken at a time (a multiple of 8): their ``n`` columns, copied
#: into rows, stay in the cache while every product adds them, instead of each product
#: reading its two rows from memory (a 30 000 x 309 Jacobian is 74 MB).
_CHUNK = 256


@numba.njit(cache=True)
def _add_chunk(buf: _Mat, rb: _Vec, k1: int, lanes: NDArray[np.float64], glanes: _Mat) -> None:
    """The chunk's samples ``0:k1`` of every product added to its lanes."""
    n = buf.shape[0]
    for i in range(n):
        a = buf[i]
        _lanes1(a, rb, 0, k1, glanes[i])
        j = i
        while j + 4 <= n:
            _lanes4(a, buf[j], buf[j + 1], buf[j + 2], buf[j + 3], 0, k1, lanes[i, j : j + 4])
            j += 4
        while j < n:
            _lanes1(a, buf[j], 0, k1, lanes[i, j])
            j += 1


@numba.njit(cache=True, inline="always")
def _sum(s: _Vec, tail: float) -> float:
    """:func:`_dot`'s total of eight lanes and the tail."""
    return (((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]))) + tail


@numba.njit(cache=True)
def normal_equations(
    jac: NDArray[np.float64],
    r: NDArray[np.float64],
    h: NDArray[np.float64],
    g: NDArray[np.float64],
) -> None:
    """``h = J'J`` and ``g = J'r`` from the Jacobian ``jac = J`` (m, n), single-threaded.

    Every product is summed in a fixed order (``_dot``'s on the columns: eight lanes, then
    pairwise, then the tail), so that it vectorises and gives the same sums on every
    machine; single-threaded so that BLAS threads do not fight over the cores of a busy
    machine. The Jacobian is taken ``_CHUNK`` samples at a time, its columns copied into
    rows, the lanes carried from one chunk to the next, and ``_lanes4`` adds four products
    a row read: the same sums, bit for bit, as ``_dot`` of whole columns one product at a
    time, without a transposed copy of the Jacobian and with less memory traffic.
    """
    m, n = jac.shape
    m8 = m - m % 8
    lanes = np.zeros((n, n, 8))
    glanes = np.zeros((n, 8))
    buf = np.empty((n, _CHUNK + 8))  # rows not 2 KiB apart: no cache-set conflicts
    rb = np.empty(_CHUNK)
    for k0 in range(0, m8, _CHUNK):
        k1 = min(k0 + _CHUNK, m8)
        for k in range(k0, k1):
            rb[k - k0] = r[k]
            for p in range(n):
                buf[p, k - k0] = jac[k, p]
        _add_chunk(buf, rb, k1 - k0, lanes, glanes)
    for i in range(n):
        tail = 0.0
        for k in range(m8, m):
            tail += jac[k, i] * r[k]
        g[i] = _sum(glanes[i], tail)
        for j in range(i, n):
            tail = 0.0
            for k in range(m8, m):
                tail += jac[k, i] * jac[k, j]
            h[i, j] = h[j, i] = _sum(lanes[i, j], tail)
