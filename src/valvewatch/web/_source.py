"""What the application asks of its data, and what each kind of data can do.

The dashboard serves a monitor's store (:class:`~valvewatch.web._data.StoreReader`) or a
fleet results directory (:class:`~valvewatch.web._fleet_source.FleetResultsReader`).
Both answer :class:`DataSource`, and each says what it can do in its
:class:`Capabilities`: the routes, the templates and the scripts ask those, never which
kind of data they have.
"""

from __future__ import annotations

from collections.abc import Hashable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any, Protocol

from .._errors import ValvewatchError

__all__ = ["Capabilities", "DataSource", "NoLoops", "NotFound"]


class NotFound(ValvewatchError):
    """A valve, page or file that does not exist (404)."""


@dataclass(frozen=True)
class Capabilities:
    """What a data source can do, as the pages and routes ask it.

    Attributes
    ----------
    live : bool
        The data grow while they are served (a monitor writes them): a tile shows the
        time since the last window, a valve page opens on the last day and refreshes.
        Otherwise a batch result: shown whole, with the last window's time.
    alarms : bool
        It has ISA-18.2 alarms: the alarm list, each valve's alarm state and history.
    actions : bool
        Operators may act on its alarms (acknowledge, shelve, ...).
    trace : bool
        It may keep each window's samples (the position trace).
    loops : bool
        It may hold control loops judged from OP and PV (``fleet loop-check``): the
        fleet page lists them, each with its page (verdict, evidence, trend, OP-PV plot).
    what : str
        How the fleet page names it (``"store"``).
    has : str
        The start of a "no such valve" message (``"the store has"``).
    no_actions : str
        Why an action is refused when ``actions`` is false.
    no_alarms : str
        What the alarm list says when ``alarms`` is false.
    spans : tuple of str
        The trend spans its valve page offers (keys of :data:`~._pages.SPANS`), before
        ``"all"``.
    """

    live: bool
    alarms: bool
    actions: bool
    trace: bool
    what: str
    has: str
    no_actions: str = ""
    no_alarms: str = ""
    spans: tuple[str, ...] = ("1h", "6h", "1d", "7d", "30d", "1y")
    loops: bool = False

    def page_data(self) -> dict[str, str]:
        """The ``data-`` attributes through which the page's scripts learn them."""
        flag = {True: "1", False: "0"}
        return {
            "grows": flag[self.live],  # (data-live is the event stream's state)
            "alarms": flag[self.alarms],
            "actions": flag[self.actions],
            "trace": flag[self.trace],
            "loops": flag[self.loops],
        }


class DataSource(Protocol):
    """What the application asks of its data: a store's reader or fleet results'."""

    capabilities: Capabilities

    def open(self) -> AbstractContextManager[Any]: ...  # what valve() reads from
    def close(self) -> None: ...
    def version(self) -> Hashable: ...  # changes when the data change
    def has_valve(self, name: str) -> bool: ...
    def fleet(self, now: float) -> list[dict[str, Any]]: ...
    def fleet_rows(self) -> list[dict[str, Any]]: ...  # without age_s; same list if unchanged
    def valve(self, store: Any, name: str) -> dict[str, Any]: ...
    def windows(
        self, name: str, since: float | None, until: float | None, points: int
    ) -> dict[str, Any]: ...
    def trace(
        self, name: str, since: float | None, until: float | None, points: int
    ) -> dict[str, Any]: ...
    def health(
        self, name: str, since: float | None, until: float | None
    ) -> dict[str, Any]: ...  # travel, reversals, stops, histogram, signature, projection
    def alarms(self, include_normal: bool = False) -> list[dict[str, Any]]: ...
    def max_shelve_s(self, name: str) -> float: ...  # the longest shelve of a valve's alarm
    def loops(self) -> list[dict[str, Any]]: ...  # the most probably sticking first
    def loop(self, name: str) -> dict[str, Any]: ...  # NotFound if it has no such loop
    def loop_trace(self, name: str, points: int) -> dict[str, Any]: ...  # trend, OP-PV plot


class NoLoops:
    """What a data source without loops answers (a monitor's store)."""

    def loops(self) -> list[dict[str, Any]]:
        """None."""
        return []

    def loop(self, name: str) -> dict[str, Any]:
        """Refused: there are no loops (404)."""
        raise NotFound(f"there is no loop {name!r}: loops are kept in fleet results")

    def loop_trace(self, name: str, points: int) -> dict[str, Any]:
        """Refused, as :meth:`loop`."""
        return self.loop(name)
