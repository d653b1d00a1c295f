"""The checks of a monitor configuration across its tables and against the valves' models.

Each function takes the tables the schema (:mod:`._schema`) validated and adds what it
finds to the file's :class:`Problems` (or its warnings), naming the table and the key:
file names resolved (``~`` expanded, relative to the file's folder) and checked to be
files, ``[server]`` against ``[source]`` and the rules of a server others can reach, the
valves' names and nodes (one node feeds one valve), and each valve against its model
(ranges, ``dt``).
"""

from __future__ import annotations

import math
import os
import re
import stat
from dataclasses import fields
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..._errors import ParameterError, ValvewatchError
from ..._users import Users, check_secret_strength, users_from_tables
from ..._validation import is_finite_real
from .._status import TrainingEnvelope
from ..alarms import AlarmConfig
from ..store import check_valve_name
from ._model import load_valve_model, stored_range
from ._problems import Problems
from ._schema import ServerTable, SourceTable, ValveTable, endpoint_parts, problems_of
from ._types import ServerConfig, ValveConfig, WebhookConfig

__all__ = [
    "alarm_config",
    "is_loopback",
    "regular_file",
    "resolve_file",
    "server_config",
    "source_files",
    "source_warnings",
    "valve_configs",
    "webhook_config",
]


def resolve_file(p: Problems, name: str, base: Path, where: str, key: str) -> Path | None:
    """A file or folder name of the configuration: ``~`` expanded, relative to ``base``."""
    try:
        path = Path(os.path.expanduser(name))
    except (RuntimeError, ValueError) as exc:  # ~nobody, a NUL
        p.add(where, f"'{key}' cannot be used ({exc}): {name!r}")
        return None
    return path if path.is_absolute() else (base / path).resolve()


def regular_file(p: Problems, path: Path | None, where: str, key: str) -> Path | None:
    """``path`` if it is an existing regular file, else a problem naming ``key``."""
    if path is None:
        return None
    try:
        st = os.stat(path)
    except OSError as exc:
        p.add(where, f"'{key}' {path}: {exc.strerror or exc}")
        return None
    if not stat.S_ISREG(st.st_mode):
        p.add(where, f"'{key}' {path}: not a regular file")
        return None
    return path


def source_files(p: Problems, src: SourceTable, base: Path) -> SourceTable:
    """``[source]`` with its file names resolved and checked to be files."""
    upd: dict[str, Any] = {}
    for key in ("certificate", "private_key", "user_certificate", "user_private_key"):
        name = getattr(src, key)
        if name is not None:
            f = regular_file(p, resolve_file(p, name, base, "[source]", key), "[source]", key)
            upd[key] = None if f is None else str(f)
    if src.server_certificate is not None:
        files = [
            resolve_file(p, n, base, "[source]", "server_certificate")
            for n in src.server_certificate
        ]
        upd["server_certificate"] = tuple(
            str(f)
            for f in files
            if regular_file(p, f, "[source]", "server_certificate") is not None
        )
    return src.model_copy(update=upd)


def source_warnings(src: SourceTable, cpath: Path, warnings: list[str]) -> None:
    if not math.isinf(src.max_ahead_s) and src.max_ahead_s > 86400.0:
        warnings.append(
            f"[source]: 'max_ahead_s' is {src.max_ahead_s:g} s: a sample stamped up to that far "
            "ahead of the monitor's clock is taken (fit for sim-plant faster than real time)"
        )
    if math.isinf(src.max_ahead_s):
        warnings.append(
            "[source]: 'max_ahead_s' is inf: source times are not checked against the "
            "monitor's clock (a sample stamped a year ahead is taken as it is)"
        )
    if src.password is not None:
        try:
            mode = os.stat(cpath).st_mode
        except OSError:
            mode = 0
        if mode & (stat.S_IRGRP | stat.S_IROTH):
            warnings.append("[source]: 'password' stands in a file others may read (chmod 600 it)")


_LOOPBACK = ("localhost", "::1", "[::1]")


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine's loopback interface only."""
    return host in _LOOPBACK or host.startswith("127.")


def server_config(
    p: Problems,
    t: ServerTable,
    source: SourceTable | None,
    base: Path,
    warnings: list[str],
) -> ServerConfig | None:
    """``[server]``: its files, users and the rules of a server others can reach."""
    w = "[server]"
    host, port = endpoint_parts(t.endpoint)
    if source is not None:
        s_host, s_port = endpoint_parts(source.endpoint)
        same_host = (
            host == s_host
            or host in ("0.0.0.0", "::")
            or (is_loopback(host) and is_loopback(s_host))
        )
        if port == s_port and same_host:
            p.add(
                w,
                f"'endpoint' {t.endpoint} is [source]'s endpoint: the monitor would "
                "subscribe to itself and judge nothing; give its server another port",
            )
    try:
        users = users_from_tables(t.user, source=f"{w}", key="user")
    except ParameterError as exc:
        p.add(w, str(exc).removeprefix(f"{w} ").removeprefix(f"{w}: "))
        users = Users()
    files = {k: getattr(t, k) for k in ("certificate", "private_key")}
    paths = {
        k: regular_file(p, resolve_file(p, v, base, w, k), w, k) if v else None
        for k, v in files.items()
    }
    trusted = tuple(
        f
        for n in t.trusted_clients
        if (
            f := regular_file(
                p, resolve_file(p, n, base, w, "trusted_clients"), w, "trusted_clients"
            )
        )
    )
    secure = t.security != ("None",)
    if not is_loopback(host):
        if not secure or not len(users):
            p.add(
                w,
                f"'endpoint' {t.endpoint} is reachable from other machines: it needs "
                "'security' (e.g. \"Basic256Sha256,SignAndEncrypt\") and [[server.user]] "
                "tables, or bind it to 127.0.0.1",
            )
        for i, table in enumerate(t.user, start=1):
            if isinstance(table, dict) and isinstance(table.get("password"), str):
                try:
                    check_secret_strength(table["password"], f"[[server.user]] {i} password")
                except ParameterError as exc:
                    p.add(w, str(exc))
        if secure and not trusted:
            warnings.append(
                f"{w}: no 'trusted_clients': any client's certificate is "
                "accepted (users still need their passwords)"
            )
    if not any(u.role.may_act for u in users):
        warnings.append(
            f'{w}: no [[server.user]] with role "operator": Acknowledge, Shelve '
            "and Unshelve are refused to every session"
        )
    return ServerConfig(
        endpoint=t.endpoint,
        security=t.security,
        certificate=paths["certificate"],
        private_key=paths["private_key"],
        trusted_clients=trusted,
        anonymous=t.anonymous,
        users=users,
    )


#: The ``[alarm]`` keys of the webhook (not of :class:`AlarmConfig`).
WEBHOOK_KEYS = ("webhook", "webhook_timeout_s", "webhook_retries")


def webhook_config(p: Problems, t: Any) -> WebhookConfig | None:
    """``[alarm] webhook`` (with its timeout and retries), or None without one."""
    if not isinstance(t, dict) or t.get("webhook") is None:
        for k in WEBHOOK_KEYS[1:]:
            if isinstance(t, dict) and k in t:
                p.add("[alarm]", f"'{k}' needs 'webhook'")
        return None
    url, timeout, retries = (
        t["webhook"],
        t.get("webhook_timeout_s", 5.0),
        t.get("webhook_retries", 2),
    )
    ok_url = isinstance(url, str) and bool(re.match(r"^https?://[^/\s:]+(:\d+)?(/\S*)?$", url))
    if not ok_url:
        p.add("[alarm]", f"'webhook' must be an http:// or https:// URL, got {url!r}")
    if not (is_finite_real(timeout) and 0 < timeout <= 60):
        p.add(
            "[alarm]",
            f"'webhook_timeout_s' must be a number of seconds in (0, 60], got {timeout!r}",
        )
    if not (isinstance(retries, int) and not isinstance(retries, bool) and 0 <= retries <= 10):
        p.add("[alarm]", f"'webhook_retries' must be an integer 0..10, got {retries!r}")
    if not ok_url:
        return None
    return WebhookConfig(str(url), float(timeout), int(retries))


def alarm_config(p: Problems, t: Any, where: str, base: AlarmConfig | None = None) -> AlarmConfig:
    base = base or AlarmConfig()
    if t is None:
        return base
    if not isinstance(t, dict):
        p.add(where, "must be a table")
        return base
    names = {f.name for f in fields(AlarmConfig)}
    if where == "[alarm]":
        t = {k: v for k, v in t.items() if k not in WEBHOOK_KEYS}
    for k in t:
        if k not in names:
            p.add(where, f"unknown key '{k}' (expected one of {', '.join(sorted(names))})")
    kw = {k: v for k, v in t.items() if k in names}
    try:
        return AlarmConfig(**{**base.__dict__, **kw})
    except ValvewatchError as exc:
        p.add(where, str(exc))
        return base


def valve_configs(
    p: Problems,
    doc: dict[str, Any],
    base: Path,
    source: SourceTable | None,
    alarm: AlarmConfig,
    warnings: list[str],
) -> list[ValveConfig]:
    """The ``[[valve]]`` tables that have no problem, with their models loaded."""
    vt = doc.get("valve")
    if not isinstance(vt, list) or not vt:
        p.add("[[valve]]", "no valve is configured")
        return []
    names: set[str] = set()
    nodes: dict[str, str] = {}  # node text -> the valve and signal that has it
    # without a valid [source], no browse path is said to need its namespace too
    has_ns = source is None or source.namespace is not None
    valves = []
    for i, t in enumerate(vt):
        if not isinstance(t, dict):
            p.add(f"[[valve]] {i + 1}", "must be a table")
            continue
        try:
            table = ValveTable.model_validate(t)
        except ValidationError as exc:
            for where, text in problems_of(exc, {"valve": vt}, prefix=("valve", i)):
                p.add(where, text)
            continue
        where = f"[[valve]] {i + 1} ({table.name})"
        if not _valve_name(p, table.name, i + 1, names):
            continue
        if not _valve_nodes(p, table, where, has_ns, nodes):
            continue
        max_ahead = 5.0 if source is None else source.max_ahead_s
        v = _valve(p, table, where, base, alarm, max_ahead, warnings)
        if v is not None:
            valves.append(v)
    return valves


def _valve_name(p: Problems, name: str, i: int, names: set[str]) -> bool:
    """Whether the ``i``-th valve's name is valid and not used before (added to ``names``)."""
    try:
        check_valve_name(name)
    except ParameterError as exc:
        p.add(f"[[valve]] {i}", f"'name': {exc}")
        return False
    if name in names:
        p.add(f"[[valve]] {i} ({name})", f"the name {name!r} is used twice")
        return False
    names.add(name)
    return True


def _valve_nodes(
    p: Problems, t: ValveTable, where: str, has_ns: bool, nodes: dict[str, str]
) -> bool:
    """A valve's two signals: browse paths resolvable, two nodes no other valve has."""
    ok = True
    for key in ("input", "position"):
        text = getattr(t, key)
        is_path = not any(text.startswith(x) for x in ("ns=", "i=", "s=", "g=", "b="))
        if is_path and not has_ns and not all(":" in s for s in text.split("/")):
            p.add(
                where,
                f"'{key}' browse path {text!r} needs [source] namespace (the "
                "namespace URI) or 'IDX:Name' segments",
            )
            ok = False
    if t.input == t.position:
        p.add(where, f"'input' and 'position' are the same node {t.input!r}")
        return False
    for key in ("input", "position"):
        text = getattr(t, key)
        if text in nodes:
            p.add(where, f"'{key}' {text!r} is {nodes[text]} too: a node feeds one valve")
            ok = False
        nodes[text] = f"{where.split(' (')[0]} ({t.name})'s {key}"
    return ok


def _valve(
    p: Problems,
    t: ValveTable,
    where: str,
    base: Path,
    alarm: AlarmConfig,
    max_ahead_s: float,
    warnings: list[str],
) -> ValveConfig | None:
    """One validated ``[[valve]]`` table with its model, or None if it has a problem."""
    mpath = resolve_file(p, t.model, base, where, "model")
    loaded = None if mpath is None else load_valve_model(p, mpath, where)
    if loaded is None:
        return None
    model, rule, window, model_dt = loaded
    irange = t.input_range or stored_range(model, "input_range")
    prange = t.position_range or stored_range(model, "output_range")
    for key, r in (("input_range", irange), ("position_range", prange)):
        if r is None:
            p.add(
                where, f"'{key}' is missing and the model records none (e.g. {key} = [20.0, 100.0])"
            )
    dt = t.dt if t.dt is not None else model_dt
    if dt is None:
        p.add(where, "'dt' is missing and the model does not record its sample time")
    elif model_dt is not None and not math.isclose(dt, model_dt, rel_tol=1e-9):
        p.add(
            where,
            f"'dt' {dt:g} s is not the model's sample time {model_dt:g} s: the model "
            "would run at another time scale; leave 'dt' out",
        )
        dt = None
    gap = t.max_gap_s
    if dt is not None and gap is not None and gap < dt:
        p.add(
            where,
            f"'max_gap_s' {gap:g} s is shorter than dt {dt:g} s: every step between "
            "samples would be a gap",
        )
        dt = None
    al = alarm_config(p, t.alarm, f"{where} alarm", alarm)
    if t.priority is not None:  # the valve's own priority, a shorthand of [valve.alarm] priority
        al = alarm_config(p, {"priority": t.priority}, where, al)
    env = _envelope(p, t, where)
    if irange is None or prange is None or dt is None or env is None:
        return None
    if t.stale_after_s is not None and t.stale_after_s < dt:
        warnings.append(
            f"{where}: 'stale_after_s' {t.stale_after_s:g} s is shorter than one "
            f"sample ({dt:g} s): the signals will often be stale"
        )
    return ValveConfig(
        name=t.name,
        model_path=t.model,
        input=t.input,
        position=t.position,
        input_range=irange,
        position_range=prange,
        dt=dt,
        window=window,
        max_gap_s=gap if gap is not None else 3.0 * dt,
        resample=t.resample,
        stale_after_s=t.stale_after_s or max(10.0, 20 * dt),
        envelope=env,
        alarm=al,
        predictor=model.network,
        rule=rule,
        model=model,
        frozen_after_s=t.frozen_after_s or max(60.0, window * float(dt)),
        input_frozen_after_s=t.input_frozen_after_s,
        max_ahead_s=max_ahead_s,
        tags=t.tags(),
    )


def _envelope(p: Problems, t: ValveTable, where: str) -> TrainingEnvelope | None:
    """The valve's training envelope (``trained_input``, ``max_stop_s``, ``friction``)."""
    try:
        return TrainingEnvelope(
            input_low=t.trained_input[0],
            input_high=t.trained_input[1],
            max_stop_s=t.max_stop_s,
            friction=t.friction,
        )
    except ValvewatchError as exc:
        p.add(where, f"'trained_input'/'max_stop_s'/'friction': {exc}")
        return None
