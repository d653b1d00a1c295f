"""The web dashboard over a monitor's store (the ``valvewatch[web]`` extra: Starlette, uvicorn).

It also serves a fleet results directory (``fleet detect --out``), read-only and without
alarms, and pushes changes of either to the open pages as server-sent events
(``/api/events``).

``valvewatch serve STORE`` runs it; :func:`create_app` gives the ASGI application to run
under any ASGI server. Pages: the fleet (a tile per valve in its NE 107 colour and
symbol), one valve (trends of score and residual, alarm history) and the ISA-18.2 alarm
list with acknowledge and shelve, which go through :func:`valvewatch.live.apply_action`
like ``valvewatch alarms ack``. The chart code is shipped in the package's ``static``
folder: nothing is fetched from elsewhere at run time.

Only :func:`create_app` and :func:`serve` need Starlette; the store reading and the
decimation import without it.
"""

from ._data import MAX_POINTS, SERIES, StoreReader, status_info
from ._decimate import Decimated, minmax_decimate
from ._monitor_web import WebSettings, run_dashboard, web_settings
from ._server import check_binding, is_loopback, models_from_config, serve

_LAZY = {"create_app": "._app"}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "MAX_POINTS",
    "SERIES",
    "Decimated",
    "StoreReader",
    "WebSettings",
    "check_binding",
    "create_app",
    "is_loopback",
    "minmax_decimate",
    "models_from_config",
    "run_dashboard",
    "serve",
    "status_info",
    "web_settings",
]
