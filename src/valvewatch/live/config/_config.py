"""The monitor's configuration file (TOML), validated whole before anything starts.

::

    [source]
    endpoint = "opc.tcp://127.0.0.1:4840"     # the plant's OPC UA server
    namespace = "urn:valvewatch:sim-plant"    # namespace URI of browse-path names
    reconnect_min_s = 1.0                     # backoff after a lost connection ...
    reconnect_max_s = 30.0                    # ... doubling up to this
    timeout_s = 10.0
    publishing_interval_s = 0.1               # default: the smallest dt, at most 0.1 s

    [store]
    path = "plant-store"                      # relative to this file's folder
    flush_s = 5.0                             # commit windows and state this often

    [alarm]                                   # defaults for every valve (AlarmConfig)
    on_count = 2
    on_window = 3
    off_delay = 3
    priority = "low"                          # ISA-18.2 priority: high, medium or low

    [[valve]]
    name = "V001"
    model = "models/v001.json"                # a model file with a calibrated rule
    input = "Plant/V001/Input"                # browse path under Objects, or a node id
    position = "ns=2;s=Plant/V001/Position"
    input_range = [20.0, 100.0]               # input units that map to 0 and 1 (kPa)
    position_range = [0.0, 100.0]             # position units that map to 0 and 1 (%)
    # optional: dt, max_gap_s, resample, stale_after_s, frozen_after_s,
    # input_frozen_after_s, trained_input, max_stop_s, friction, priority
    # (the valve's alarm priority), and an [valve.alarm] table overriding [alarm]

``input_range`` and ``position_range`` may be left out when the model file records the
ranges its training data were read with (a model written by ``valvewatch train``); given,
they override the model's.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ..._errors import ParameterError, ValvewatchError
from ...data import RESAMPLE_POLICIES
from .._status import TrainingEnvelope
from ..alarms import AlarmConfig
from ..store import check_valve_name
from ._model import load_valve_model, stored_range
from ._problems import ConfigError, Problems

__all__ = ["MonitorConfig", "SourceConfig", "ValveConfig", "load_config"]

_NODE_ID = re.compile(r"^(ns=\d+;)?[isgb]=.+$")


@dataclass(frozen=True)
class SourceConfig:
    """``[source]``: the plant's OPC UA server."""

    endpoint: str
    namespace: str | None = None
    reconnect_min_s: float = 1.0
    reconnect_max_s: float = 30.0
    timeout_s: float = 10.0
    publishing_interval_s: float | None = None


@dataclass(frozen=True)
class ValveConfig:
    """One ``[[valve]]`` table, with its model loaded.

    Attributes
    ----------
    name, model_path, input, position : str
        The valve, its model file, and its signals' node ids or browse paths.
    input_range, position_range : (float, float)
        Engineering values that map to 0 and 1.
    dt : float
        The model's sample time, s: samples are resampled to it.
    window : int
        Samples per window (the calibrated rule's).
    max_gap_s : float
        Longest step between samples bridged by resampling; longer steps split the
        stream into segments, as ``detect`` does for a file.
    resample : {'linear', 'previous'}
    stale_after_s : float
        Wall-clock time without a sample with a new source time stamp after which the
        signals are stale.
    envelope : TrainingEnvelope
    alarm : AlarmConfig
    predictor, rule : object
        The loaded model and its calibrated rule.
    frozen_after_s, input_frozen_after_s : float
        Source time, s, after which a position (input) that repeats exactly the same
        value is frozen, hence stale; ``inf``: never (the defaults here; ``load_config``
        makes the position's the longer of 60 s and one window).
    """

    name: str
    model_path: str
    input: str
    position: str
    input_range: tuple[float, float]
    position_range: tuple[float, float]
    dt: float
    window: int
    max_gap_s: float
    resample: str
    stale_after_s: float
    envelope: TrainingEnvelope
    alarm: AlarmConfig
    predictor: Any = field(repr=False, compare=False)
    rule: Any = field(repr=False, compare=False)
    frozen_after_s: float = math.inf
    input_frozen_after_s: float = math.inf
    max_ahead_s: float = 5.0


@dataclass(frozen=True)
class MonitorConfig:
    """The whole configuration."""

    path: Path
    source: SourceConfig
    store_path: Path
    flush_s: float
    server_endpoint: str | None
    valves: tuple[ValveConfig, ...]


def _num(
    p: Problems,
    t: dict[str, Any],
    key: str,
    where: str,
    default: float | None,
    *,
    pos: bool,
    inf: bool = False,
) -> float | None:
    """A number (``inf`` allowed only with ``inf``), or ``default`` when it is missing."""
    if key not in t:
        if default is None:
            p.add(where, f"'{key}' is missing")
        return default
    v = t[key]
    finite = isinstance(v, int | float) and (math.isfinite(v) or (inf and v == math.inf))
    if isinstance(v, bool) or not finite:
        p.add(where, f"'{key}' must be a number, got {v!r}")
        return default
    if pos and v <= 0:
        p.add(where, f"'{key}' must be positive, got {v!r}")
        return default
    return float(v)


def _text(p: Problems, t: dict[str, Any], key: str, where: str, required: bool) -> str | None:
    if key not in t:
        if required:
            p.add(where, f"'{key}' is missing")
        return None
    v = t[key]
    if not isinstance(v, str) or not v.strip():
        p.add(where, f"'{key}' must be a non-empty string, got {v!r}")
        return None
    return v.strip()


def _pair(
    p: Problems,
    t: dict[str, Any],
    key: str,
    where: str,
    stored: tuple[float, float] | None = None,
) -> tuple[float, float] | None:
    """``t[key]`` as (LO, HI); absent, the range the model file records (``stored``)."""
    if key not in t:
        if stored is not None:
            return stored
        p.add(where, f"'{key}' is missing and the model records none (e.g. {key} = [20.0, 100.0])")
        return None
    v = t[key]
    if (
        not isinstance(v, list)
        or len(v) != 2
        or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
        or not all(math.isfinite(x) for x in v)
        or v[0] == v[1]
    ):
        p.add(where, f"'{key}' must be two different numbers [LO, HI], got {v!r}")
        return None
    return float(v[0]), float(v[1])


def _unknown(p: Problems, t: dict[str, Any], allowed: set[str], where: str) -> None:
    for k in t:
        if k not in allowed:
            p.add(where, f"unknown key '{k}' (expected one of {', '.join(sorted(allowed))})")


def _alarm_config(p: Problems, t: Any, where: str, base: AlarmConfig | None = None) -> AlarmConfig:
    base = base or AlarmConfig()
    if t is None:
        return base
    if not isinstance(t, dict):
        p.add(where, "must be a table")
        return base
    names = {f.name for f in fields(AlarmConfig)}
    _unknown(p, t, names, where)
    kw = {k: v for k, v in t.items() if k in names}
    try:
        return AlarmConfig(**{**base.__dict__, **kw})
    except ValvewatchError as exc:
        p.add(where, str(exc))
        return base


def _signal(p: Problems, t: dict[str, Any], key: str, where: str, has_ns: bool) -> str | None:
    v = _text(p, t, key, where, True)
    if v is None:
        return None
    if _NODE_ID.match(v):
        return v
    parts = [s for s in v.strip("/").split("/") if s]
    if parts and parts[0] == "Objects":
        parts = parts[1:]
    if not parts:
        p.add(where, f"'{key}' is neither a node id nor a browse path: {v!r}")
        return None
    if not has_ns and not all(re.match(r"^\d+:", s) for s in parts):
        p.add(
            where,
            f"'{key}' browse path {v!r} needs [source] namespace (the namespace URI) or "
            "'IDX:Name' segments",
        )
        return None
    return "/".join(parts)


def load_config(path: str | Path) -> MonitorConfig:
    """Read and validate a monitor configuration; load every valve's model.

    Raises
    ------
    ConfigError
        With every problem found, each naming its table and key, in one line.
    """
    cpath = Path(path)
    p = Problems(str(path))
    doc = _read_toml(cpath, path)
    base = cpath.parent
    _unknown(p, doc, {"source", "store", "server", "alarm", "valve", "web"}, "top level")
    source = _source_table(p, doc.get("source"))
    store_path, flush = _store_table(p, doc.get("store"), base)
    server_ep = _server_table(p, doc.get("server"))
    alarm = _alarm_config(p, doc.get("alarm"), "[alarm]")
    has_ns = source is not None and source.namespace is not None
    valves = _valve_tables(p, doc.get("valve"), base, has_ns, alarm)
    p.raise_if_any()
    assert source is not None and store_path is not None
    return MonitorConfig(
        path=cpath,
        source=source,
        store_path=store_path,
        flush_s=flush,
        server_endpoint=server_ep,
        valves=tuple(valves),
    )


def _read_toml(cpath: Path, path: str | Path) -> dict[str, Any]:
    """The parsed TOML document of the configuration file (``path`` names it in errors)."""
    try:
        return tomllib.loads(cpath.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such configuration file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read the configuration ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None


def _source_table(p: Problems, src: Any) -> SourceConfig | None:
    """The ``[source]`` table, or None when it is missing or has no usable endpoint."""
    if not isinstance(src, dict):
        p.add("[source]", "the table is missing")
        return None
    _unknown(p, src, _SOURCE_KEYS, "[source]")
    ep = _endpoint(p, src, "[source]")
    ns = _text(p, src, "namespace", "[source]", False)
    lo = _num(p, src, "reconnect_min_s", "[source]", 1.0, pos=True)
    hi = _num(p, src, "reconnect_max_s", "[source]", 30.0, pos=True)
    to = _num(p, src, "timeout_s", "[source]", 10.0, pos=True)
    pub = _num(p, src, "publishing_interval_s", "[source]", -1.0, pos=True)
    if ep is None:
        return None
    return SourceConfig(ep, ns, lo or 1.0, hi or 30.0, to or 10.0, pub if pub and pub > 0 else None)


def _store_table(p: Problems, st: Any, base: Path) -> tuple[Path | None, float]:
    """The ``[store]`` table: the store's path (relative to ``base``) and ``flush_s``."""
    if not isinstance(st, dict):
        p.add("[store]", "the table is missing")
        return None, 5.0
    _unknown(p, st, {"path", "flush_s"}, "[store]")
    store_path = None
    sp = _text(p, st, "path", "[store]", True)
    if sp is not None:
        store_path = (base / sp).resolve() if not Path(sp).is_absolute() else Path(sp)
    flush = _num(p, st, "flush_s", "[store]", 5.0, pos=True) or 5.0
    return store_path, flush


def _server_table(p: Problems, sv: Any) -> str | None:
    """The optional ``[server]`` table's endpoint."""
    if sv is None:
        return None
    if not isinstance(sv, dict):
        p.add("[server]", "must be a table")
        return None
    _unknown(p, sv, {"endpoint"}, "[server]")
    return _endpoint(p, sv, "[server]")


def _endpoint(p: Problems, t: dict[str, Any], where: str) -> str | None:
    """The table's ``endpoint``: ``opc.tcp://HOST:PORT`` (a path after it is allowed)."""
    ep = _text(p, t, "endpoint", where, True)
    if ep is None:
        return None
    host, sep, port = ep.removeprefix("opc.tcp://").split("/", 1)[0].rpartition(":")
    if not (ep.startswith("opc.tcp://") and sep and host and port.isdigit() and int(port) < 65536):
        p.add(where, f"'endpoint' must be opc.tcp://HOST:PORT, got {ep!r}")
        return None
    return ep


_SOURCE_KEYS = {
    "endpoint", "namespace", "reconnect_min_s", "reconnect_max_s", "timeout_s",
    "publishing_interval_s",
}  # fmt: skip
_VALVE_KEYS = {
    "name", "model", "input", "position", "input_range", "position_range", "dt",
    "max_gap_s", "resample", "stale_after_s", "frozen_after_s", "input_frozen_after_s",
    "trained_input", "max_stop_s", "friction", "alarm", "priority",
}  # fmt: skip


def _valve_tables(
    p: Problems, vt: Any, base: Path, has_ns: bool, alarm: AlarmConfig
) -> list[ValveConfig]:
    """The ``[[valve]]`` tables that have no problem, with their models loaded."""
    if not isinstance(vt, list) or not vt:
        p.add("[[valve]]", "no valve is configured")
        vt = []
    names: set[str] = set()
    valves = []
    for i, t in enumerate(vt, start=1):
        if not isinstance(t, dict):
            p.add(f"[[valve]] {i}", "must be a table")
            continue
        v = _valve_table(p, t, i, names, base, has_ns, alarm)
        if v is not None:
            valves.append(v)
    return valves


def _valve_name(p: Problems, t: dict[str, Any], i: int, names: set[str]) -> str | None:
    """The ``i``-th valve's name, checked and not used before (added to ``names``)."""
    where = f"[[valve]] {i}"
    name = _text(p, t, "name", where, True)
    if name is not None:
        try:
            check_valve_name(name)
        except ParameterError as exc:
            p.add(where, f"'name': {exc}")
            name = None
    if name is not None:
        if name in names:
            p.add(f"[[valve]] {i} ({name})", f"the name {name!r} is used twice")
        names.add(name)
    return name


def _valve_table(
    p: Problems,
    t: dict[str, Any],
    i: int,
    names: set[str],
    base: Path,
    has_ns: bool,
    alarm: AlarmConfig,
) -> ValveConfig | None:
    """One ``[[valve]]`` table (the ``i``-th), or None if it has a problem."""
    name = _valve_name(p, t, i, names)
    where = f"[[valve]] {i}" if name is None else f"[[valve]] {i} ({name})"
    _unknown(p, t, _VALVE_KEYS, where)
    mp = _text(p, t, "model", where, True)
    inp = _signal(p, t, "input", where, has_ns)
    pos = _signal(p, t, "position", where, has_ns)
    resample = t.get("resample", "linear")
    if resample not in RESAMPLE_POLICIES:
        p.add(where, f"'resample' must be one of {RESAMPLE_POLICIES}, got {resample!r}")
    loaded = None
    if mp is not None:
        mpath = base / mp if not Path(mp).is_absolute() else Path(mp)
        loaded = load_valve_model(p, mpath, where)
    model0 = None if loaded is None else loaded[0]
    irange = _pair(p, t, "input_range", where, stored_range(model0, "input_range"))
    prange = _pair(p, t, "position_range", where, stored_range(model0, "output_range"))
    dt = _num(p, t, "dt", where, -1.0, pos=True)
    if loaded is not None and dt is not None and dt < 0:
        dt = loaded[3]
        if dt is None:
            p.add(where, "'dt' is missing and the model does not record its sample time")
    gap = _num(p, t, "max_gap_s", where, -1.0, pos=True)
    stale = _num(p, t, "stale_after_s", where, -1.0, pos=True)
    frozen = _num(p, t, "frozen_after_s", where, -1.0, pos=True, inf=True) or -1.0
    frozen_in = _num(p, t, "input_frozen_after_s", where, math.inf, pos=True, inf=True)
    env = _envelope(p, t, where)
    al = _alarm_config(p, t.get("alarm"), f"{where} alarm", alarm)
    if "priority" in t:  # the valve's own priority, a shorthand of [valve.alarm] priority
        al = _alarm_config(p, {"priority": t["priority"]}, where, al)
    if (
        name is None
        or mp is None
        or inp is None
        or pos is None
        or irange is None
        or prange is None
        or loaded is None
        or dt is None
        or dt < 0
        or env is None
        or resample not in RESAMPLE_POLICIES
    ):
        return None
    model, rule, window, _ = loaded
    return ValveConfig(
        name=name,
        model_path=str(mp),
        input=inp,
        position=pos,
        input_range=irange,
        position_range=prange,
        dt=dt,
        window=window,
        max_gap_s=gap if gap is not None and gap > 0 else 3.0 * dt,
        resample=str(resample),
        stale_after_s=stale if stale is not None and stale > 0 else max(10.0, 20 * dt),
        envelope=env,
        alarm=al,
        predictor=model,
        rule=rule,
        frozen_after_s=frozen if frozen > 0 else max(60.0, window * float(dt)),
        input_frozen_after_s=frozen_in or math.inf,
    )


def _envelope(p: Problems, t: dict[str, Any], where: str) -> TrainingEnvelope | None:
    """The valve's training envelope (``trained_input``, ``max_stop_s``, ``friction``)."""
    trained = t.get("trained_input", [0.0, 1.0])
    try:
        return TrainingEnvelope(
            input_low=float(trained[0]),
            input_high=float(trained[1]),
            max_stop_s=_num(p, t, "max_stop_s", where, math.inf, pos=False) or 0.0,
            friction=_num(p, t, "friction", where, 0.05, pos=False) or 0.0,
        )
    except (ValvewatchError, TypeError, IndexError, ValueError) as exc:
        p.add(where, f"'trained_input'/'max_stop_s'/'friction': {exc}")
        return None
