"""Operators' actions on a stored alarm, by name: the one path of ``alarms ack`` and the dashboard.

``valvewatch alarms ack|shelve|...``, the dashboard's buttons and the monitor's OPC UA
methods all call :func:`apply_action`, so an acknowledgement means the same thing, with
the same checks and the same journal rows, wherever it is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..._errors import ParameterError, ValvewatchError
from ..._validation import Options, check
from ..alarms import Acknowledge, RemoveFromService, ReturnToService, Shelve, Transition, Unshelve
from ._records import check_valve_name
from ._store import Store, ValveState

__all__ = ["ACTIONS", "ActionResult", "apply_action", "apply_and_read"]

#: Actions on one valve's alarm: name -> what it does (for help texts and pages).
ACTIONS = {
    "ack": "acknowledge the alarm (a latched alarm that has cleared is reset)",
    "shelve": "shelve the alarm for --for DURATION (it comes back by itself)",
    "unshelve": "take the alarm off the shelf now",
    "suppress": "take the alarm out of service",
    "unsuppress": "return the alarm to service",
}

_EVENTS: dict[str, type[Acknowledge | Unshelve | RemoveFromService | ReturnToService]] = {
    "ack": Acknowledge,
    "unshelve": Unshelve,
    "suppress": RemoveFromService,
    "unsuppress": ReturnToService,
}


@dataclass(frozen=True)
class ActionResult:
    """What an action did.

    Attributes
    ----------
    valve, action : str
    state : str
        The alarm's state afterwards (ISA-18.2 name).
    journaled : tuple of Transition
        The state changes it made and journaled; empty if none.
    """

    valve: str
    action: str
    state: str
    journaled: tuple[Transition, ...]

    @property
    def transitions(self) -> tuple[tuple[str, str, str], ...]:
        """The state changes as (from state, to state, cause)."""
        return tuple((t.from_state.value, t.to_state.value, t.cause) for t in self.journaled)

    @property
    def changed(self) -> bool:
        """Whether the action changed the alarm's state."""
        return bool(self.transitions)

    def to_dict(self) -> dict[str, object]:
        """The JSON form (as ``alarms ACTION --json`` prints it)."""
        return {
            "valve": self.valve,
            "action": self.action,
            "changed": self.changed,
            "state": self.state,
            "transitions": [{"from": a, "to": b, "cause": c} for a, b, c in self.transitions],
        }


def apply_action(
    store: Store,
    valve: str,
    action: str,
    now: float,
    *,
    duration_s: float | None = None,
    by: str = "",
) -> ActionResult:
    """Apply the operator's ``action`` to ``valve``'s alarm in ``store`` and journal it.

    Parameters
    ----------
    store : Store
        The open store.
    valve : str
        The valve (a :class:`DataError` if the store does not know it).
    action : str
        One of :data:`ACTIONS`.
    now : float
        The action's time, Unix s.
    duration_s : float, optional
        How long to shelve, s (required with ``"shelve"``, refused otherwise).
    by : str
        Who acts (kept in the journal).

    Returns
    -------
    ActionResult
    """
    check_valve_name(valve)
    check("apply_action", "action", action, Options(tuple(ACTIONS)))
    if (action == "shelve") != (duration_s is not None):
        raise ParameterError(
            "a shelve needs a duration" if action == "shelve" else f"'{action}' takes no duration",
            parameter="duration_s",
            expected="a duration with 'shelve' only",
            given=duration_s,
        )
    event: Acknowledge | Shelve | Unshelve | RemoveFromService | ReturnToService
    if action == "shelve":
        assert duration_s is not None
        _check_shelve(store, valve, duration_s)
        event = Shelve(now, duration_s, by=by)
    else:
        event = _EVENTS[action](now, by=by)
    trans = store.operator_event(valve, event)
    st = store.state(valve)
    assert st is not None
    return ActionResult(valve, action, st.alarm.state.value, tuple(trans))


def _check_shelve(store: Store, valve: str, duration_s: float) -> None:
    """Refuse a shelve that is not a positive duration within the alarm's ``max_shelve_s``
    (the dashboard refuses the same; the alarm would cut it to the longest)."""
    st = store.state(valve)
    longest = None if st is None else float(st.alarm_config.max_shelve_s)
    ok = isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0
    if ok and (longest is None or duration_s <= longest):
        return
    limit = "" if longest is None else f" of at most {longest:g} s (the alarm's max_shelve_s)"
    raise ParameterError(
        f"a shelve needs a positive duration{limit}; got {duration_s!r}",
        parameter="duration_s",
        expected=f"a positive duration{limit}",
        given=duration_s,
    )


def apply_and_read(
    store: Store,
    *,
    valve: str,
    action: str,
    now: float,
    duration_s: float | None,
    by: str = "OPC UA",
) -> tuple[ActionResult, ValveState | None] | ValvewatchError:
    """:func:`apply_action` over OPC UA (``by``: the operator), and the valve's state after
    it; the caller's mistake (a :class:`ValvewatchError`) is returned, not raised, so that
    the store writer's thread, which runs it, takes only the store's own failures as
    failures."""
    try:
        res = apply_action(store, valve, action, now, duration_s=duration_s, by=by)
    except ValvewatchError as exc:
        return exc
    return res, store.state(valve)
