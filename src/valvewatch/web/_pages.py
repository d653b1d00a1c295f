"""The dashboard's HTML pages: Jinja2 templates with autoescaping, and the table of pages.

Every page is a template in the package's ``templates`` folder, rendered by one
environment whose autoescaping is on for everything: a stored or requested text reaches
the page escaped unless a template says otherwise, and none does. The pages carry no
inline script or style (the server's Content-Security-Policy forbids both): data reach
the scripts in ``data-`` attributes and from the JSON endpoints, and the scripts put text
into the page with ``textContent`` only.

:data:`PAGES` lists the pages: route, template, title, the header's navigation and the
scripts. The application serves each row with one generic route, so a page is a template,
a row here and (if it needs one) a script. What a page shows that depends on its data
(alarms, actions, the position trace) comes from the data source's
:class:`~._source.Capabilities`, handed to every template as ``caps``.

The constants the pages and their scripts share (status symbols and order, trend spans,
the most points a trend asks for, the alarm history's columns) are defined here once and
reach the scripts as the page's ``data-constants`` JSON (:func:`page_constants`).
"""

from __future__ import annotations

import datetime as _dt
import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import PurePath
from typing import Any

import jinja2

from .._errors import ParameterError
from ..live import ACTIONS, PRECEDENCE, parse_time
from ..ne107 import NE107
from ..report import dumps
from ._data import EARLIEST, LATEST, MAX_POINTS, NO_STATUS
from ._fleet_source import SUMMARY_FACTS
from ._model_view import healthy_facts
from ._source import DataSource, NotFound
from ._tags import TAG_KEYS
from ._words import VERDICTS, plural, score_words, time_words

__all__ = [
    "JOURNAL_COLUMNS",
    "PAGES",
    "SPANS",
    "SYMBOLS",
    "Page",
    "error_page",
    "page_constants",
    "render_page",
    "render_report",
]

#: NE 107 status key -> the symbol shown beside its colour and label.
SYMBOLS = {
    NE107.FAILURE.key: "\u2716",  # heavy multiplication x
    NE107.CHECK_FUNCTION.key: "\u25bc",  # down-pointing triangle
    NE107.OFF_SPEC.key: "?",
    NE107.MAINTENANCE_REQUIRED.key: "\u2692",  # hammer and pick
    NE107.NORMAL.key: "\u2714",  # heavy check mark
}
#: Shown for a missing value, and as the symbol of :data:`NO_STATUS`.
DASH = "\u2013"
#: The trend spans a valve page offers, label -> seconds (and "all": the whole record).
SPANS = {"1h": 3600, "6h": 21600, "1d": 86400, "7d": 604800, "30d": 2592000, "1y": 31536000}
#: Columns of the alarm history table (journal keys).
JOURNAL_COLUMNS = ("time", "event", "from_state", "to_state", "cause", "by", "diagnosis")
#: Alarm states an operator may acknowledge (ISA-18.2: an unacknowledged alarm).
ACKABLE = ("unacknowledged", "rtn_unacknowledged", "latched")


def page_constants() -> dict[str, Any]:
    """What the scripts need of the constants above, as the pages hand it to them.

    ``symbols`` and ``severity`` (0: the worst, :data:`~valvewatch.live.PRECEDENCE`'s
    order) by status key, ``spans`` in s, ``max_points`` (the most a trend request may
    ask for), ``journal`` (the alarm history's columns), ``ackable`` (the alarm states
    that may be acknowledged), ``verdicts`` (the window verdicts' words) and
    ``tag_keys`` (a valve's tag metadata, in order).
    """
    return {
        "symbols": {**SYMBOLS, NO_STATUS: DASH},
        "severity": {
            **{s.key: i for i, s in enumerate(PRECEDENCE)},
            NO_STATUS: len(PRECEDENCE),
        },
        "spans": SPANS,
        "max_points": MAX_POINTS,
        "journal": list(JOURNAL_COLUMNS),
        "ackable": list(ACKABLE),
        "verdicts": list(VERDICTS),
        "tag_keys": list(TAG_KEYS),
    }


_CONSTANTS = json.dumps(page_constants(), separators=(",", ":"))


def _cell(x: object, key: str = "") -> str:
    """A fleet summary's cell as a page shows it."""
    if x is None:
        return DASH
    if key == "faulty_fraction" and isinstance(x, float):
        return f"{100 * x:.1f} %"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x).replace("T", " ").removesuffix("+00:00")


def _file_name(path: str | None) -> str:
    """A file's name without its folders (a page shows the path in full on hover)."""
    return DASH if not path else PurePath(path).name


def _diagnosis(v: Mapping[str, Any]) -> str:
    """A fleet result's diagnosis in words."""
    d = v.get("diagnosis")
    if d is None:
        return "none: no faulty window" if not v.get("faulty") else "none"
    size = "" if d["size"] is None else f" {d['size']:.3g} {d['unit'] or ''}".rstrip()
    fault = str(d["fault"])
    return "unknown fault" if fault == "unknown" else f"{fault.replace('_', ' ')}{size}"


def last_fault_text(f: Mapping[str, Any] | None) -> str:
    """The newest faulty window's diagnosis in words (plain text, to be escaped)."""
    if f is None:
        return "No faulty window in the store."
    return f["diagnosis"] or "not diagnosed (a window judged before diagnosis existed)"


def _unix(iso: str | None) -> float | None:
    """An ISO 8601 time of the store as Unix s (None stays None)."""
    if not iso:
        return None
    return _dt.datetime.fromisoformat(iso).timestamp()


def _facts(d: Mapping[str, Any], prefix: str = "") -> list[tuple[str, str]]:
    """A nested mapping (a model's facts) as (dotted key, text) rows."""
    out: list[tuple[str, str]] = []
    for k, val in d.items():
        if isinstance(val, Mapping):
            out += _facts(val, f"{prefix}{k}.")
        elif isinstance(val, list) and val and all(isinstance(x, Mapping) for x in val):
            for i, x in enumerate(val):
                out += _facts(x, f"{prefix}{k}[{i}].")
        else:
            text = ", ".join(map(str, val)) if isinstance(val, list) else str(val)
            out.append((prefix + k, text))
    return out


_ENV = jinja2.Environment(
    loader=jinja2.PackageLoader("valvewatch.web", "templates"),
    autoescape=True,  # every template, whatever its name
    undefined=jinja2.StrictUndefined,  # a misspelt name fails the test, not the page
    trim_blocks=True,
    lstrip_blocks=True,
)
_ENV.globals |= {
    "SYMBOLS": SYMBOLS,
    "DASH": DASH,
    "SPANS": SPANS,
    "PRECEDENCE": PRECEDENCE,
    "ACTIONS": ACTIONS,
    "JOURNAL_COLUMNS": JOURNAL_COLUMNS,
    "SUMMARY_FACTS": SUMMARY_FACTS,
    "last_fault_text": last_fault_text,
    "diagnosis_text": _diagnosis,
    "ACKABLE": ACKABLE,
    "TAG_KEYS": TAG_KEYS,
    "plural": plural,
    "score_words": score_words,
    "healthy_facts": healthy_facts,
}
_ENV.filters |= {"cell": _cell, "facts": _facts, "unix": _unix, "file_name": _file_name}

#: A page's own context: from the data source, the route's path and query parameters
#: and the application's settings.
Context = Callable[[DataSource, Mapping[str, str], Mapping[str, Any]], dict[str, Any]]


def _no_context(
    source: DataSource, params: Mapping[str, str], settings: Mapping[str, Any]
) -> dict[str, Any]:
    return {}


def _fleet_context(
    source: DataSource, params: Mapping[str, str], settings: Mapping[str, Any]
) -> dict[str, Any]:
    """The fleet as ``/api/valves`` gives it, so the page draws before any request, and
    the loops (none unless the source may hold them)."""
    loops = source.loops() if source.capabilities.loops else []
    body = settings["fleet_json"].body(time.time()).decode()
    return {"initial": body, "loops": loops, "loops_only": bool(loops) and not source.fleet_rows()}


def _alarms_context(
    source: DataSource, params: Mapping[str, str], settings: Mapping[str, Any]
) -> dict[str, Any]:
    """The alarm list as ``/api/alarms`` gives it, so the page draws before any request."""
    rows = source.alarms() if source.capabilities.alarms else []
    return {"initial": dumps({"alarms": rows}, indent=None)}


def _valve_context(
    source: DataSource, params: Mapping[str, str], settings: Mapping[str, Any]
) -> dict[str, Any]:
    from ..live import check_valve_name

    name = check_valve_name(params["name"])
    if not source.has_valve(name):
        raise NotFound(f"{source.capabilities.has} no valve {name!r}")
    with source.open() as store:
        v = source.valve(store, name)
    return {"v": v, "valve": name}


def _loop_context(
    source: DataSource, params: Mapping[str, str], settings: Mapping[str, Any]
) -> dict[str, Any]:
    from ..live import check_valve_name

    name = check_valve_name(params["name"])
    if not source.capabilities.loops:
        raise NotFound(f"there is no loop {name!r}: loops are kept in fleet results")
    return {"r": source.loop(name), "loop": name}


def _span(params: Mapping[str, str], now: float) -> tuple[float, float]:
    """A report's ``since`` and ``until`` (default: the 8 hours up to now), Unix s."""
    from ._shift import DEFAULT_SHIFT_S

    def one(key: str, default: float) -> float:
        if key not in params:
            return default
        try:
            t = parse_time(params[key], now)
        except (ParameterError, OverflowError, ValueError):
            t = None
        if t is None or not EARLIEST <= t <= LATEST:
            raise ParameterError(
                parameter=key,
                expected="a date-time (ISO 8601, UTC unless it has an offset) or a duration "
                "ago such as 8h",
                given=params[key][:40],
            )
        return t

    until = one("until", now)
    since = one("since", until - DEFAULT_SHIFT_S)
    if not since < until:
        raise ParameterError(parameter="since", expected="before until", given=params.get("since"))
    return since, until


def _report_context(
    source: DataSource, params: Mapping[str, str], settings: Mapping[str, Any]
) -> dict[str, Any]:
    from ._shift import shift_report

    if not source.capabilities.alarms:
        return {"report": None}
    since, until = _span(params, time.time())
    report = shift_report(source, since, until, now=time.time())  # type: ignore[arg-type]
    return {"report": report}


@dataclass(frozen=True)
class Page:
    """One page of the dashboard.

    Attributes
    ----------
    key : str
        Its name: the template ``KEY.html`` and the body's ``data-page``.
    path : str
        Its route (Starlette's syntax: ``/valves/{name}``).
    title : str
        The window title; ``{valve}`` and ``{loop}`` are replaced by the context's.
    nav : str or None
        Its label in the header's navigation (None: not listed there).
    scripts : tuple of str
        Scripts of ``static/`` it loads after ``common.js``, in order.
    context : callable
        ``(source, path and query parameters, settings) -> dict`` of what its template
        needs beyond the common context; raises a :class:`ParameterError` or
        :class:`NotFound`.
    query : tuple of str
        The query parameters it takes (any other is a 400).
    """

    key: str
    path: str
    title: str
    nav: str | None = None
    scripts: tuple[str, ...] = ()
    context: Context = field(default=_no_context, repr=False)
    query: tuple[str, ...] = ()


#: The pages, in the order of the header's navigation.
PAGES = (
    Page("fleet", "/", "Fleet", nav="Fleet", scripts=("fleet.js",), context=_fleet_context),
    Page(
        "alarms", "/alarms", "Alarms", nav="Alarms", scripts=("alarms.js",), context=_alarms_context
    ),
    Page(
        "report",
        "/report",
        "Shift report",
        nav="Shift report",
        context=_report_context,
        query=("since", "until"),
    ),
    Page(
        "valve",
        "/valves/{name}",
        "Valve {valve}",
        scripts=("chart.js", "trend.js", "valve.js"),
        context=_valve_context,
    ),
    Page(
        "loop",
        "/loops/{name}",
        "Loop {loop}",
        scripts=("chart.js", "loop.js"),
        context=_loop_context,
    ),
)
_NAV = [(p.key, p.path, p.nav) for p in PAGES if p.nav is not None]


def _render(
    page: str, title: str, scripts: tuple[str, ...], data: Mapping[str, object], **ctx: Any
) -> str:
    tz = ctx.pop("tz", None)
    return _ENV.get_template(f"{page}.html").render(
        page=page,
        title=title,
        scripts=("common.js", *scripts),
        data={**data, "constants": _CONSTANTS},
        nav=_NAV,
        when=lambda t: time_words(t, tz),
        standalone_css=ctx.pop("standalone_css", None),
        standalone=ctx.pop("standalone", False),
        **ctx,
    )


def render_page(
    page: Page,
    source: DataSource,
    params: Mapping[str, str],
    settings: Mapping[str, Any],
    user: Mapping[str, str] | None = None,
) -> str:
    """The HTML of ``page`` over ``source``.

    ``settings`` are the application's (``store``, ``read_only``, ``token_required``,
    ``poll_s``, ``tz``, ``fleet_json``); ``params`` the route's path and query
    parameters; ``user`` the signed-in user's ``name`` and ``role`` (None: nobody).
    """
    caps = source.capabilities
    ctx = page.context(source, params, settings)
    may_act = caps.actions and not settings["read_only"]
    if user is not None and user["role"] != "operator":
        may_act = False
    data: dict[str, object] = {
        "store": settings["store"],
        "read-only": "0" if may_act else "1",
        "token-required": "1" if settings["token_required"] else "0",
        "poll-ms": int(settings["poll_s"] * 1000),
        "tz": settings.get("tz_name") or "",
        **caps.page_data(),
        **({"user": user["name"], "role": user["role"]} if user else {}),
        **{k: ctx[k] for k in ("valve", "loop") if k in ctx},
    }
    title = page.title.format(valve=ctx.get("valve", ""), loop=ctx.get("loop", ""))
    return _render(
        page.key,
        title,
        page.scripts,
        data,
        caps=caps,
        settings=settings,
        may_act=may_act,
        user=user,
        tz=settings.get("tz"),
        **ctx,
    )


def render_report(report: Mapping[str, Any], store: str, tz: _dt.tzinfo | None, css: str) -> str:
    """The shift report as one standalone HTML file: its styles inside it, no script.

    ``report`` is :func:`~._shift.shift_report`'s; times are shown in ``tz`` beside UTC.
    ``css`` is the package's own style sheet (``static/dashboard.css``), put in the
    page's ``<style>`` as it is.
    """
    from markupsafe import Markup

    return _render(
        "report",
        "Shift report",
        (),
        {},
        report=report,
        settings={"store": store},
        caps=None,
        may_act=False,
        user=None,
        tz=tz,
        standalone_css=Markup(css),  # the package's own file, not data
        standalone=True,
    )


def error_page(status: int, title: str, message: str) -> str:
    """A plain page for a bad request or a missing page; ``message`` is escaped."""
    return _render("error", title, (), {}, status=status, message=message)
