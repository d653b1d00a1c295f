"""Reading a model file's fields: access that names the file and the field's JSON
path on failure, the header and the network's fields (orders, scaling, weights)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._errors import ModelFileError, ParameterError
from .._validation import is_finite_real as _is_number
from ._layout import _READS, FORMAT, LIMITS
from ._network import MAX_EXTRA_INPUTS, Orders, Scaling, n_params


def _path(where: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{where}[{key}]"
    return f"{where}.{key}" if where else key


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


class _Reader:
    """Field access that fails with the model file's name and the field's JSON path."""

    def __init__(self, doc: dict[str, Any], name: str) -> None:
        self.doc = doc
        self.name = name

    def fail(self, what: str) -> ModelFileError:
        return ModelFileError(f"{self.name}: {what}")

    def bad(self, path: str, wants: str, got: Any) -> ModelFileError:
        return self.fail(f"field '{path}' must be {wants}, got {_short(got)}")

    def obj(self, v: Any, path: str) -> dict[str, Any]:
        if not isinstance(v, dict):
            raise self.bad(path, "an object", v)
        return v

    def get(self, obj: Any, key: str, where: str = "") -> Any:
        if not isinstance(obj, dict):
            raise self.bad(where or "(top level)", "an object", obj)
        if key not in obj:
            raise self.fail(f"missing field '{_path(where, key)}'")
        return obj[key]

    def integer(self, obj: Any, key: str, where: str = "", lo: int = 0, hi: int = 10**9) -> int:
        v = self.get(obj, key, where)
        if not (_is_int(v) and lo <= v <= hi):
            raise self.bad(_path(where, key), f"an integer {lo}..{hi}", v)
        return int(v)

    def number(self, obj: Any, key: str, where: str = "", bound: float = math.inf) -> float:
        v = self.get(obj, key, where)
        if not (_is_number(v) and abs(float(v)) <= bound):
            wants = "a finite number" + ("" if bound == math.inf else f" of magnitude <= {bound:g}")
            raise self.bad(_path(where, key), wants, v)
        return float(v)

    def array(
        self,
        obj: Any,
        key: str,
        shape: tuple[int, ...],
        where: str = "",
        bound: float = math.inf,
    ) -> np.ndarray:
        path = _path(where, key)
        v = self.get(obj, key, where)
        a = self._numbers(v, shape, path)
        big = np.flatnonzero(~(np.abs(a) <= bound))
        if big.size:
            i = np.unravel_index(int(big[0]), a.shape)
            at = path + "".join(f"[{j}]" for j in i)
            raise self.bad(at, f"a finite number of magnitude <= {bound:g}", a[i].item())
        return a

    def _numbers(self, v: Any, shape: tuple[int, ...], path: str) -> np.ndarray:
        """``v`` as a float array of ``shape``: nested lists of finite numbers only."""
        if len(shape) == 0:
            if not _is_number(v):
                raise self.bad(path, "a finite number", v)
            return np.array(float(v))
        if not isinstance(v, list):
            raise self.bad(path, f"a list of {shape[0]}", v)
        if len(v) != shape[0]:
            raise self.fail(
                f"field '{path}' has the wrong shape: {len(v)} entries, expected {shape[0]} "
                "for this model's orders and number of sigmoids"
            )
        rows = [self._numbers(x, shape[1:], f"{path}[{i}]") for i, x in enumerate(v)]
        return np.array(rows, dtype=np.float64).reshape(shape)


def _read_weights(r: _Reader, wd: Any, d: int, n: int, where: str) -> np.ndarray:
    r.obj(wd, where)
    w = LIMITS["weight"]
    bias = r.number(wd, "bias", where, bound=w)
    linear = r.array(wd, "linear", (d,), where, bound=w)
    v = r.array(wd, "sigmoid_out", (n,), where, bound=w)
    c = r.array(wd, "sigmoid_bias", (n,), where, bound=w)
    a = r.array(wd, "sigmoid_in", (n, d), where, bound=w) if n else np.zeros((0, d))
    units = np.column_stack([v, c, a]) if n else np.zeros((0, 2 + d))
    theta = np.concatenate([[bias], linear, units.ravel()])
    assert theta.size == n_params(d, n)
    return theta


def _check_header(r: _Reader, doc: dict[str, Any]) -> int:
    """The format version, after checking the format name."""
    if doc.get("format") != FORMAT:
        raise r.fail(
            f"not a valvewatch model file (format {_short(doc.get('format'))}, expected {FORMAT!r})"
        )
    ver = doc.get("format_version")
    if ver not in _READS or isinstance(ver, bool) or not _is_int(ver):
        from .. import __version__

        raise r.fail(
            f"model format version {_short(ver)} is not supported by valvewatch {__version__} "
            f"(it reads versions {', '.join(map(str, _READS))}); retrain the model or use a "
            "matching release"
        )
    pv = doc.get("package_version")
    if pv is not None and not (isinstance(pv, str) and len(pv) <= 100):
        raise r.bad("package_version", "a version text", pv)
    return int(ver)


def _read_extra(r: _Reader, od: dict[str, Any], ver: int) -> tuple[tuple[int, int], ...]:
    """``orders.extra_inputs`` (version 4: a list of ``{"nb", "nk"}``; before: none)."""
    if ver < 4:
        return ()
    ed = r.get(od, "extra_inputs", "orders")
    if not isinstance(ed, list) or not 1 <= len(ed) <= MAX_EXTRA_INPUTS:
        raise r.bad("orders.extra_inputs", f"a list of 1..{MAX_EXTRA_INPUTS} objects", ed)
    out = []
    for i, e in enumerate(ed):
        where = f"orders.extra_inputs[{i}]"
        r.obj(e, where)
        out.append((r.integer(e, "nb", where, 1, 50), r.integer(e, "nk", where, 0, 50)))
    return tuple(out)


def _read_orders(r: _Reader, doc: dict[str, Any], ver: int = 1) -> Orders:
    od = r.obj(r.get(doc, "orders"), "orders")
    try:
        orders = Orders(
            na=r.integer(od, "na", "orders", 1, 50),
            nb=r.integer(od, "nb", "orders", 1, 50),
            nk=r.integer(od, "nk", "orders", 0, 50),
            n_du=r.integer(od, "n_du", "orders", 0, 50),
            extra=_read_extra(r, od, ver),
        )
    except ParameterError as exc:
        raise r.fail(f"bad regressor orders: {exc}") from None
    if "max_lag" in od and od["max_lag"] != orders.max_lag:
        raise r.bad("orders.max_lag", f"{orders.max_lag} for these orders", od["max_lag"])
    return orders


def _read_scaling(r: _Reader, doc: dict[str, Any], d: int) -> Scaling:
    sd = r.obj(r.get(doc, "scaling"), "scaling")
    x_off = r.array(sd, "x_offset", (d,), "scaling", bound=LIMITS["x_offset"])
    x_scale = r.array(sd, "x_scale", (d,), "scaling")
    lo, hi = LIMITS["x_scale_low"], LIMITS["x_scale_high"]
    for i, v in enumerate(x_scale):
        if not lo <= v <= hi:
            raise r.bad(f"scaling.x_scale[{i}]", f"a positive number {lo:g}..{hi:g}", float(v))
    yb = LIMITS["y_bound"]
    y_low = r.number(sd, "y_low", "scaling", bound=yb)
    y_high = r.number(sd, "y_high", "scaling", bound=yb)
    if not y_low < y_high:
        raise r.fail("field 'scaling.y_low' must be below 'scaling.y_high'")
    return Scaling(
        x_offset=np.ascontiguousarray(x_off),
        x_scale=np.ascontiguousarray(x_scale),
        y_low=y_low,
        y_high=y_high,
    )


def _read_members(r: _Reader, doc: dict[str, Any], ver: int, d: int, n: int) -> NDArray[np.float64]:
    """Parameter rows: ``weights`` first, then (versions 2, 3) every entry of ``members``."""
    rows = [_read_weights(r, r.get(doc, "weights"), d, n, "weights")]
    if ver >= 2:
        md = r.get(doc, "members")
        most = int(LIMITS["members"])
        if not isinstance(md, list) or (ver == 2 and not md) or len(md) > most:
            wants = "a non-empty list" if ver == 2 else "a list"
            raise r.bad("members", f"{wants} of at most {most} weight objects", md)
        rows += [_read_weights(r, w, d, n, f"members[{i}]") for i, w in enumerate(md)]
    return np.ascontiguousarray(np.vstack(rows))
