"""The monitor's configuration file (TOML), validated whole before anything starts.

::

    [source]
    endpoint = "opc.tcp://127.0.0.1:4840"     # the plant's OPC UA server
    namespace = "urn:valvewatch:sim-plant"    # namespace URI of browse-path names
    reconnect_min_s = 1.0                     # backoff after a lost connection ...
    reconnect_max_s = 5.0                     # ... doubling up to this
    timeout_s = 10.0
    publishing_interval_s = 0.1               # default: the smallest dt, at most 0.1 s
    max_ahead_s = 5.0                         # a sample stamped further ahead is refused
    # security = "Basic256Sha256,SignAndEncrypt", certificate, private_key,
    # server_certificate (the plant server's, trusted), user, password or
    # user_certificate and user_private_key

    [store]
    path = "plant-store"                      # relative to this file's folder
    flush_s = 5.0                             # commit windows and state this often

    [server]                                  # optional: the monitor's own OPC UA server
    endpoint = "opc.tcp://127.0.0.1:4841"
    # security (one or an array), certificate, private_key, trusted_clients,
    # anonymous = true (anonymous sessions may browse and read), [[server.user]] tables

    [alarm]                                   # defaults for every valve (AlarmConfig)
    on_count = 2
    on_window = 3
    off_delay = 3
    priority = "low"                          # ISA-18.2 priority: high, medium or low
    # webhook = "http://127.0.0.1:8000/alarms"  # optional: POST each raise and diagnosis
    # webhook_timeout_s = 5, webhook_retries = 2 (JSON fields: docs/monitoring.md)

    [[valve]]
    name = "V001"
    model = "models/v001.json"                # a model file with a calibrated rule
    input = "Plant/V001/Input"                # browse path under Objects, or a node id
    position = "ns=2;s=Plant/V001/Position"
    input_range = [20.0, 100.0]               # input units that map to 0 and 1 (kPa)
    position_range = [0.0, 100.0]             # position units that map to 0 and 1 (%)
    # optional: dt, max_gap_s, resample, stale_after_s, frozen_after_s,
    # input_frozen_after_s, trained_input, max_stop_s, friction, priority
    # (the valve's alarm priority), and an [valve.alarm] table overriding [alarm];
    # description, service, area, unit: tag metadata the dashboard shows

    [web]                                     # optional: the dashboard (valvewatch.web)

``input_range`` and ``position_range`` may be left out when the model file records the
ranges its training data were read with (a model written by ``valvewatch train``); given,
they override the model's.

The file is read by the model files' bounded reader (a regular file of at most
:data:`MAX_CONFIG_BYTES`, its nesting at most :data:`MAX_DEPTH` deep), validated as a
declarative model (:mod:`._schema`), then checked across tables and against the valves'
models: the same node twice, ``[server]`` on ``[source]``'s endpoint, a ``dt`` other
than the model's, a non-loopback ``[server]`` without security and users. Every problem
is one :class:`ConfigError` line naming the file, the table and the key; what may be
legitimate but is likely a mistake is a warning (:attr:`MonitorConfig.warnings`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..._errors import ModelFileError
from ._checks import (
    alarm_config,
    is_loopback,
    resolve_file,
    server_config,
    source_files,
    source_warnings,
    valve_configs,
    webhook_config,
)
from ._problems import ConfigError, Problems
from ._schema import MonitorFile, ServerTable, SourceTable, StoreTable, problems_of
from ._types import MonitorConfig, ServerConfig, SourceConfig, ValveConfig

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_DEPTH",
    "MonitorConfig",
    "ServerConfig",
    "SourceConfig",
    "ValveConfig",
    "is_loopback",
    "load_config",
]

#: Largest configuration file read, bytes (a thousand valves take about 300 KB).
MAX_CONFIG_BYTES = 4 * 2**20
#: Deepest nesting of tables and arrays a configuration may have.
MAX_DEPTH = 8


def load_config(path: str | Path) -> MonitorConfig:
    """Read and validate a monitor configuration; load every valve's model.

    Raises
    ------
    ConfigError
        With every problem found, each naming its table and key, in one line.
    """
    cpath = Path(path)
    p = Problems(str(path))
    doc = _read_toml(cpath, str(path))
    base = cpath.parent
    warnings: list[str] = []
    for k in doc:
        if k not in MonitorFile.model_fields:
            allowed = ", ".join(sorted(MonitorFile.model_fields))
            p.add("top level", f"unknown key '{k}' (expected one of {allowed})")
    source = _table(p, SourceTable, doc, "source")
    store = _table(p, StoreTable, doc, "store")
    server_t = _table(p, ServerTable, doc, "server", required=False)
    alarm = alarm_config(p, doc.get("alarm"), "[alarm]")
    webhook = webhook_config(p, doc.get("alarm"))
    valves = valve_configs(p, doc, base, source, alarm, warnings)
    server = None if server_t is None else server_config(p, server_t, source, base, warnings)
    if source is not None:
        source = source_files(p, source, base)
        source_warnings(source, cpath, warnings)
    store_path = None if store is None else resolve_file(p, store.path, base, "[store]", "path")
    web = doc.get("web")
    if web is not None and not isinstance(web, dict):
        p.add("[web]", "must be a table")
    p.raise_if_any()
    assert source is not None and store is not None and store_path is not None
    return MonitorConfig(
        path=cpath,
        source=source,
        store_path=store_path,
        flush_s=store.flush_s,
        server=server,
        valves=tuple(valves),
        warnings=tuple(f"{path}: {w}" for w in warnings),
        web=web,
        webhook=webhook,
    )


def _read_toml(cpath: Path, name: str) -> dict[str, Any]:
    """The parsed TOML document of the configuration file (``name`` names it in errors):
    a regular file of at most :data:`MAX_CONFIG_BYTES`, nested at most :data:`MAX_DEPTH`."""
    from ...model import read_file_text

    try:
        text = read_file_text(cpath, name, kind="configuration file", limit=MAX_CONFIG_BYTES)
    except ModelFileError as exc:
        raise ConfigError(str(exc)) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{name}: not valid TOML ({exc})") from None
    except RecursionError:
        raise ConfigError(f"{name}: not valid here: nested more than {MAX_DEPTH} deep") from None
    if _depth(doc) > MAX_DEPTH:
        raise ConfigError(f"{name}: not valid here: nested more than {MAX_DEPTH} deep")
    return doc


def _depth(doc: Any) -> int:
    """How deep tables and arrays nest in ``doc`` (without recursion)."""
    deepest, todo = 0, [(doc, 0)]
    while todo:
        x, d = todo.pop()
        deepest = max(deepest, d)
        if d > MAX_DEPTH:
            break
        if isinstance(x, dict):
            todo += [(v, d + 1) for v in x.values()]
        elif isinstance(x, list):
            todo += [(v, d + 1) for v in x]
    return deepest


def _table(p: Problems, model: Any, doc: dict[str, Any], key: str, *, required: bool = True) -> Any:
    """``doc[key]`` validated by ``model``, or None (its problems added to ``p``)."""
    t = doc.get(key)
    if t is None:
        if required:
            p.add(f"[{key}]", "the table is missing")
        return None
    if not isinstance(t, dict):
        p.add(f"[{key}]", "must be a table")
        return None
    try:
        return model.model_validate(t)
    except ValidationError as exc:
        for where, text in problems_of(exc, {key: t}, prefix=(key,)):
            p.add(where, text)
        return None
