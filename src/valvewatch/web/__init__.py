"""The web dashboard over a monitor's store (the ``valvewatch[web]`` extra: Starlette, uvicorn).

It also serves a fleet results directory (``fleet detect --out``), read-only and without
alarms, and pushes changes of either to the open pages as server-sent events
(``/api/events``).

``valvewatch serve STORE`` runs it, answering only the hosts it is told it is reached by,
with named viewers and operators (a users file) or one operator token, optionally over
TLS; :func:`create_app` gives the ASGI application to run
under any ASGI server. Pages: the fleet (a tile per valve in its NE 107 colour and
symbol), one valve (trends of score and residual, alarm history) and the ISA-18.2 alarm
list with acknowledge and shelve, which go through :func:`valvewatch.live.apply_action`
like ``valvewatch alarms ack``. The chart code is shipped in the package's ``static``
folder: nothing is fetched from elsewhere at run time.

Only :func:`create_app` and :func:`serve` need Starlette (and Jinja2, for the pages),
and :func:`write_shift_report` Jinja2; the store reading, the decimation, the health
figures and the words import without them.
"""

from typing import TYPE_CHECKING

from ._data import MAX_POINTS, SERIES, StoreReader, status_info
from ._decimate import Decimated, minmax_decimate
from ._monitor_web import WebSettings, run_dashboard, web_settings
from ._server import check_binding, is_loopback, models_from_config, read_users, serve
from ._tags import TAG_KEYS, check_tags, position_ranges, read_tags
from ._words import plural, residual_limit_pct, time_zone

if TYPE_CHECKING:
    from ._app import create_app
    from ._report_file import write_shift_report

_LAZY = {"create_app": "._app", "write_shift_report": "._report_file"}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "MAX_POINTS",
    "SERIES",
    "TAG_KEYS",
    "Decimated",
    "StoreReader",
    "WebSettings",
    "check_binding",
    "check_tags",
    "create_app",
    "is_loopback",
    "minmax_decimate",
    "models_from_config",
    "plural",
    "position_ranges",
    "read_tags",
    "read_users",
    "residual_limit_pct",
    "run_dashboard",
    "serve",
    "status_info",
    "time_zone",
    "web_settings",
    "write_shift_report",
]
