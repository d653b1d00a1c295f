"""An operator's action on one valve's alarm, applied to the store (no I/O beyond it).

The one path for acknowledge, shelve, unshelve, suppress and unsuppress: the command
line (``valvewatch alarms ack|shelve ...``) and the monitor's OPC UA methods both call
:func:`operator_action`, so an action is stepped, journaled and turned into a status the
same way whoever gives it.
"""

from __future__ import annotations

import time as _time

from .._errors import ParameterError
from ._alarms import (
    Acknowledge,
    RemoveFromService,
    ReturnToService,
    Shelve,
    Transition,
    Unshelve,
)
from ._store import Store

__all__ = ["OPERATOR_ACTIONS", "operator_action"]

#: The actions on one valve's alarm: name -> what it does.
OPERATOR_ACTIONS: dict[str, str] = {
    "ack": "acknowledge the alarm (a latched alarm that has cleared is reset)",
    "shelve": "shelve the alarm for --for DURATION (it comes back by itself)",
    "unshelve": "take the alarm off the shelf now",
    "suppress": "take the alarm out of service",
    "unsuppress": "return the alarm to service",
}


def operator_action(
    store: Store,
    valve: str,
    action: str,
    *,
    duration_s: float | None = None,
    by: str = "",
    now: float | None = None,
) -> tuple[Transition, ...]:
    """Apply ``action`` to ``valve``'s stored alarm; return the transitions journaled.

    Parameters
    ----------
    store : Store
        The monitor's store (the alarm is stepped in one of its transactions).
    valve : str
        The valve.
    action : {'ack', 'shelve', 'unshelve', 'suppress', 'unsuppress'}
        What to do (see :data:`OPERATOR_ACTIONS`).
    duration_s : float, optional
        How long to shelve, s (``'shelve'`` only, required there).
    by : str
        Who acts (kept in the journal).
    now : float, optional
        Time of the action, Unix s (default: the wall clock).

    Returns
    -------
    tuple of Transition
        Empty when the action changes nothing (acknowledging a normal alarm).

    Raises
    ------
    ParameterError
        An unknown action, or a shelve without a positive ``duration_s``.
    DataError
        The store has no such valve.
    """
    if action not in OPERATOR_ACTIONS:
        raise ParameterError(
            f"The 'action' parameter of operator_action must be one of "
            f"{', '.join(OPERATOR_ACTIONS)}. Got {action!r} instead."
        )
    if (action == "shelve") != (duration_s is not None):
        raise ParameterError(
            "The 'duration_s' parameter of operator_action goes with 'shelve' and only with it."
        )
    t = _time.time() if now is None else float(now)
    event: Acknowledge | Shelve | Unshelve | RemoveFromService | ReturnToService
    if action == "ack":
        event = Acknowledge(t, by=by)
    elif action == "shelve":
        assert duration_s is not None
        event = Shelve(t, duration_s, by=by)
    elif action == "unshelve":
        event = Unshelve(t, by=by)
    elif action == "suppress":
        event = RemoveFromService(t, by=by)
    else:
        event = ReturnToService(t, by=by)
    return store.operator_event(valve, event)
