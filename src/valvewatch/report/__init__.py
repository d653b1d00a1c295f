"""Reports: PNG figures (matplotlib, Agg renderer, no display) and JSON.

The figure functions load matplotlib on first use, so commands that only print JSON or
text do not pay for it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ._json import dumps, to_jsonable, write_json

if TYPE_CHECKING:
    from ._damadics_figure import plot_damadics_scenario
    from ._figures import (
        plot_fig3,
        plot_fig5,
        plot_residual_trace,
        plot_roc,
        residual_trace_figure,
    )

__all__ = [
    "dumps",
    "plot_damadics_scenario",
    "plot_fig3",
    "plot_fig5",
    "plot_residual_trace",
    "plot_roc",
    "residual_trace_figure",
    "to_jsonable",
    "write_json",
]

_FIGURES = ("plot_fig3", "plot_fig5", "plot_residual_trace", "plot_roc", "residual_trace_figure")


def __getattr__(name: str) -> Any:
    if name in _FIGURES:
        from . import _figures

        return getattr(_figures, name)
    if name == "plot_damadics_scenario":
        from ._damadics_figure import plot_damadics_scenario

        return plot_damadics_scenario
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
