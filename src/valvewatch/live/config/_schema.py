"""The monitor configuration file as a declarative model (pydantic v2).

Each TOML table is a frozen pydantic model that forbids unknown keys and coerces
nothing (a number is a TOML number, never a string or a boolean); what a key accepts is
declared once, beside it. :func:`problems_of` turns pydantic's errors into the
project's one-line form, each naming its table and key: ``[[valve]] 2 (FV-101):
'max_gap_s' must be positive, got -1``. The checks that need more than one table (the
same node twice, a valve's ``dt`` against its model's, ...) are the loader's
(:mod:`._config`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    model_validator,
)

__all__ = [
    "MAX_TAG_CHARS",
    "MODES",
    "POLICIES",
    "TAG_KEYS",
    "MonitorFile",
    "ServerTable",
    "SourceTable",
    "StoreTable",
    "ValveTable",
    "endpoint_parts",
    "problems_of",
    "security_text",
]

#: Security policies the monitor's client and server offer (asyncua's own security).
POLICIES = ("Basic256Sha256", "Aes128_Sha256_RsaOaep")
#: Message security modes with them.
MODES = ("Sign", "SignAndEncrypt")

#: Largest magnitude of a range's ends: engineering values, not 1e308 (whose span
#: overflows, so that every value maps to 0).
MAX_RANGE = 1e9

#: A valve's tag metadata keys (shown by the dashboard) and the longest text of one.
TAG_KEYS = ("description", "service", "area", "unit")
MAX_TAG_CHARS = 200

_HOST = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9]([A-Za-z0-9.\-]*[A-Za-z0-9])?)$")
_NODE_ID = re.compile(
    r"^(ns=(?P<ns>\d{1,5});)?(?:i=(?P<i>\d{1,10})|s=(?P<s>.+)|"
    r"g=(?P<g>[0-9A-Fa-f]{8}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{4}-[0-9A-Fa-f]{12})|"
    r"b=(?P<b>[A-Za-z0-9+/]+={0,2}))$"
)
_LOOKS_LIKE_ID = re.compile(r"^(ns=[^;]*;)?[isgb]=")


def _show(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _text(v: str) -> str:
    """A non-blank string without control characters (a NUL, a line break)."""
    if not v.strip():
        raise ValueError(f"must be a non-empty string, got {_show(v)}")
    if any(ord(c) < 32 or ord(c) == 127 for c in v):
        raise ValueError(f"must not hold control characters (a NUL, a line break), got {_show(v)}")
    return v.strip()


def endpoint_parts(url: str) -> tuple[str, int]:
    """``(host, port)`` of ``opc.tcp://HOST:PORT[/path]``; ValueError when it is not one."""
    if not url.startswith("opc.tcp://"):
        raise ValueError(f"must be opc.tcp://HOST:PORT, got {_show(url)}")
    rest = url[len("opc.tcp://") :].split("/", 1)[0]
    host, sep, port = rest.rpartition(":")
    if not (sep and _HOST.match(host) and port.isdigit() and 0 <= int(port) <= 65535):
        raise ValueError(f"must be opc.tcp://HOST:PORT, got {_show(url)}")
    return host, int(port)


def _tag(v: str) -> str:
    """A line of text of at most :data:`MAX_TAG_CHARS` characters (a valve's description)."""
    v = _text(v)
    if len(v) > MAX_TAG_CHARS:
        raise ValueError(f"must be at most {MAX_TAG_CHARS} characters, got {len(v)}")
    return v


def _endpoint(v: str) -> str:
    v = _text(v)
    endpoint_parts(v)
    return v


def _signal(v: str) -> str:
    """A node id (``ns=2;s=Plant/V001/Input``, ``i=85``) or a browse path under Objects."""
    v = _text(v)
    if _LOOKS_LIKE_ID.match(v):
        m = _NODE_ID.match(v)
        if m is None or (m["s"] is not None and not m["s"].strip()):
            raise ValueError(
                f"is not a node id (ns=IDX;s=NAME, ns=IDX;i=NUMBER, g=GUID, b=BASE64), "
                f"got {_show(v)}"
            )
        if m["ns"] is not None and int(m["ns"]) > 65535:
            raise ValueError(f"has a namespace index above 65535, got {_show(v)}")
        return v
    parts = [s for s in v.strip("/").split("/") if s]
    if parts and parts[0] == "Objects":
        parts = parts[1:]
    if not parts or any(not p.split(":", 1)[-1].strip() for p in parts):
        raise ValueError(f"is neither a node id nor a browse path, got {_show(v)}")
    return "/".join(parts)


def _security(v: str) -> str:
    """``"POLICY,MODE"`` (or ``"None"``)."""
    v = _text(v)
    if v == "None":
        return v
    policy, _, mode = (x.strip() for x in v.partition(","))
    if policy not in POLICIES or mode not in MODES:
        raise ValueError(
            f"must be 'POLICY,MODE' with POLICY one of {', '.join(POLICIES)} and MODE Sign or "
            f"SignAndEncrypt (or 'None'), got {_show(v)}"
        )
    return f"{policy},{mode}"


def _range(v: Any) -> tuple[float, float]:
    """Two different finite numbers [LO, HI] of at most :data:`MAX_RANGE` in magnitude."""
    ok = (
        isinstance(v, list)
        and len(v) == 2
        and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
        and all(math.isfinite(x) for x in v)
        and v[0] != v[1]
    )
    if not ok:
        raise ValueError(f"must be two different numbers [LO, HI], got {_show(v)}")
    if max(abs(v[0]), abs(v[1])) > MAX_RANGE or abs(v[1] - v[0]) < 1e-9 * max(abs(v[0]), abs(v[1])):
        raise ValueError(
            f"must be engineering values within +-{MAX_RANGE:g} whose span is not lost to "
            f"rounding, got {_show(v)}"
        )
    return float(v[0]), float(v[1])


def _not_nan(v: float) -> float:
    if math.isnan(v):
        raise ValueError("must be a number, got nan")
    return v


def _files(v: Any) -> tuple[str, ...]:
    """One file name or an array of them."""
    items = [v] if isinstance(v, str) else v
    if (
        not isinstance(items, list | tuple)
        or not items
        or not all(isinstance(x, str) for x in items)
    ):
        raise ValueError(f"must be a file name or an array of them, got {_show(v)}")
    return tuple(_text(x) for x in items)


def _securities(v: Any) -> tuple[str, ...]:
    items = [v] if isinstance(v, str) else v
    if (
        not isinstance(items, list | tuple)
        or not items
        or not all(isinstance(x, str) for x in items)
    ):
        raise ValueError(f"must be 'POLICY,MODE' or an array of them, got {_show(v)}")
    return tuple(dict.fromkeys(_security(x) for x in items))


Text = Annotated[str, AfterValidator(_text)]
Tag = Annotated[str, AfterValidator(_tag)]
Endpoint = Annotated[str, AfterValidator(_endpoint)]
Signal = Annotated[str, AfterValidator(_signal)]
Security = Annotated[str, AfterValidator(_security)]
Range = Annotated[tuple[float, float], BeforeValidator(_range)]
Files = Annotated[tuple[str, ...], BeforeValidator(_files)]
Securities = Annotated[tuple[str, ...], BeforeValidator(_securities)]


#: Positive seconds, at most a minute, an hour or a day.
Minute = Annotated[float, Field(gt=0, le=60.0, allow_inf_nan=False)]
Hour = Annotated[float, Field(gt=0, le=3600.0, allow_inf_nan=False)]
Day = Annotated[float, Field(gt=0, le=86400.0, allow_inf_nan=False)]


#: Positive seconds where ``inf`` means "never".
Never = Annotated[float, Field(gt=0), AfterValidator(_not_nan)]


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class SourceTable(_Table):
    """``[source]``: the plant's OPC UA server, and how the monitor's client meets it."""

    endpoint: Endpoint
    namespace: Text | None = None
    reconnect_min_s: Hour = 1.0
    reconnect_max_s: Day = 5.0
    timeout_s: Hour = 10.0
    publishing_interval_s: Minute | None = None
    max_ahead_s: Never = 5.0
    security: Security = "None"
    certificate: Text | None = None
    private_key: Text | None = None
    server_certificate: Files | None = None
    user: Text | None = None
    password: str | None = None
    user_certificate: Text | None = None
    user_private_key: Text | None = None

    @model_validator(mode="after")
    def _together(self) -> SourceTable:
        if endpoint_parts(self.endpoint)[1] == 0:
            raise ValueError("'endpoint' needs a port 1..65535 (0 is for a server to pick one)")
        if self.reconnect_min_s > self.reconnect_max_s:
            raise ValueError(
                f"'reconnect_min_s' ({self.reconnect_min_s:g}) is greater than "
                f"'reconnect_max_s' ({self.reconnect_max_s:g})"
            )
        secure = self.security != "None"
        own = ("certificate", "private_key", "server_certificate")
        missing = [k for k in own if secure and getattr(self, k) is None]
        if missing:
            raise ValueError(
                f"security {self.security!r} needs {', '.join(repr(k) for k in missing)} (make "
                "a certificate with valvewatch certificate create; server_certificate is the "
                "plant server's, which the monitor trusts)"
            )
        if not secure and any(getattr(self, k) is not None for k in own):
            raise ValueError(
                "'certificate', 'private_key' and 'server_certificate' need 'security'"
            )
        if (self.password is not None or self.user_certificate is not None) and self.user is None:
            raise ValueError("'password' and 'user_certificate' need 'user'")
        if self.user is not None and (self.password is None) == (self.user_certificate is None):
            raise ValueError(
                "'user' needs exactly one of 'password' and 'user_certificate' (with "
                "'user_private_key')"
            )
        if (self.user_certificate is None) != (self.user_private_key is None):
            raise ValueError("'user_certificate' and 'user_private_key' go together")
        if self.user_certificate is not None and not secure:
            raise ValueError("an X.509 user identity ('user_certificate') needs 'security'")
        return self


class StoreTable(_Table):
    """``[store]``: where the monitor keeps its journal, state and windows."""

    path: Text
    flush_s: Hour = 5.0


class ServerTable(_Table):
    """``[server]``: the monitor's own OPC UA server, its security and users."""

    endpoint: Endpoint
    security: Securities = ("None",)
    certificate: Text | None = None
    private_key: Text | None = None
    trusted_clients: Files = ()
    anonymous: bool = True
    user: list[dict[str, Any]] = Field(default_factory=list)

    @model_validator(mode="after")
    def _together(self) -> ServerTable:
        secure = any(s != "None" for s in self.security)
        if secure and (self.certificate is None or self.private_key is None):
            raise ValueError(
                "a security policy needs 'certificate' and 'private_key' (make them with "
                "valvewatch certificate create)"
            )
        if "None" in self.security and len(self.security) > 1:
            raise ValueError(
                "'security' offers 'None' beside secure policies: a client could choose no "
                "security; offer one or the other"
            )
        if self.trusted_clients and not secure:
            raise ValueError("'trusted_clients' needs a security policy")
        return self


class ValveTable(_Table):
    """One ``[[valve]]`` table."""

    name: Text
    model: Text
    input: Signal
    position: Signal
    input_range: Range | None = None
    position_range: Range | None = None
    dt: Hour | None = None
    max_gap_s: Day | None = None
    resample: Literal["linear", "previous"] = "linear"
    stale_after_s: Day | None = None
    frozen_after_s: Never | None = None
    input_frozen_after_s: Never = math.inf
    trained_input: Range = (0.0, 1.0)
    max_stop_s: Annotated[float, Field(ge=0), AfterValidator(_not_nan)] = math.inf
    friction: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)] = 0.05
    alarm: dict[str, Any] | None = None
    priority: Any = None  # checked by AlarmConfig, whose words say what it accepts
    description: Tag | None = None
    service: Tag | None = None
    area: Tag | None = None
    unit: Tag | None = None

    def tags(self) -> dict[str, str]:
        """The tag metadata given (:data:`TAG_KEYS`), by key."""
        return {k: v for k in TAG_KEYS if (v := getattr(self, k)) is not None}


class MonitorFile(_Table):
    """The whole file (``[web]`` is the dashboard's, checked by it)."""

    source: SourceTable
    store: StoreTable
    server: ServerTable | None = None
    alarm: dict[str, Any] | None = None
    valve: list[ValveTable] = Field(min_length=1)
    web: dict[str, Any] | None = None


_TABLES: dict[str, type[_Table]] = {
    "source": SourceTable,
    "store": StoreTable,
    "server": ServerTable,
    "valve": ValveTable,
}
_WHAT = {
    "float_type": "a number",
    "int_type": "an integer",
    "string_type": "a string",
    "bool_type": "true or false",
    "list_type": "an array",
    "dict_type": "a table",
    "model_type": "a table",
    "model_attributes_type": "a table",
}


def _where(loc: Sequence[Any], doc: Mapping[str, Any]) -> tuple[str, str | None]:
    """The table a pydantic location names (``[[valve]] 2 (FV-101)``) and its key."""
    if not loc:
        return "top level", None
    head = str(loc[0])
    if head == "valve" and len(loc) >= 2 and isinstance(loc[1], int):
        i = loc[1]
        tables = doc.get("valve")
        name = None
        if isinstance(tables, list) and i < len(tables) and isinstance(tables[i], dict):
            name = tables[i].get("name")
        where = f"[[valve]] {i + 1}" + (f" ({name})" if isinstance(name, str) else "")
        return where, (str(loc[2]) if len(loc) > 2 else None)
    if head in _TABLES or head in ("alarm", "web"):
        return (f"[{head}]", str(loc[1]) if len(loc) > 1 else None)
    return "top level", head


def _fields_of(loc: Sequence[Any]) -> list[str]:
    head = str(loc[0]) if loc else ""
    model = _TABLES.get(head, MonitorFile) if len(loc) > 1 else MonitorFile
    return sorted(model.model_fields)


def _message(err: Mapping[str, Any], key: str | None, loc: Sequence[Any]) -> str:
    kind, ctx, given = err["type"], err.get("ctx") or {}, err.get("input")
    k = f"'{key}'" if key else "the table"
    if kind == "missing":
        if key == "valve":
            return "no valve is configured"
        return f"{k} is missing" if key else "the table is missing"
    if kind == "extra_forbidden":
        allowed = ", ".join(_fields_of(loc))
        return f"unknown key '{key}' (expected one of {allowed})"
    if kind == "too_short" and key == "valve":
        return "no valve is configured"
    if kind in _WHAT:
        return f"{k} must be {_WHAT[kind]}, got {_show(given)}"
    if kind == "finite_number":
        return f"{k} must be a finite number, got {_show(given)}"
    if kind == "greater_than":
        gt = ctx.get("gt")
        return (
            f"{k} must be positive, got {_show(given)}"
            if gt == 0
            else (f"{k} must be greater than {gt}, got {_show(given)}")
        )
    bound = {"greater_than_equal": ">=", "less_than_equal": "at most", "less_than": "below"}
    if kind in bound:
        limit = ctx.get("ge", ctx.get("le", ctx.get("lt")))
        return f"{k} must be {bound[kind]} {limit:g}, got {_show(given)}"
    if kind == "literal_error":
        return f"{k} must be {ctx.get('expected')}, got {_show(given)}"
    if kind == "value_error":
        text = str(ctx.get("error", err.get("msg", "")))
        return f"{k} {text}" if key else text
    return f"{k}: {err.get('msg', kind)}"


def problems_of(
    exc: ValidationError, doc: Mapping[str, Any], prefix: tuple[Any, ...] = ()
) -> list[tuple[str, str]]:
    """Each of pydantic's errors as ``(table, text)``, in the project's words; ``prefix``
    is where in the file the model validated lies (``("valve", 1)``)."""
    out = []
    for err in exc.errors(include_url=False):
        loc = (*prefix, *err["loc"])
        where, key = _where(loc, doc)
        out.append((where, _message(err, key, loc)))
    return out


def security_text(value: str, parameter: str = "security") -> str:
    """``value`` as a checked ``"POLICY,MODE"`` (or ``"None"``), else a
    :class:`~valvewatch.ParameterError` naming ``parameter``."""
    from ..._errors import ParameterError

    try:
        return _security(value)
    except (ValueError, AttributeError):
        raise ParameterError(
            parameter=parameter,
            expected=f"POLICY,MODE with POLICY one of {', '.join(POLICIES)} and MODE Sign or "
            "SignAndEncrypt, or None",
            given=value,
        ) from None
