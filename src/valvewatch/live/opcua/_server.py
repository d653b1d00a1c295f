"""The monitor's own OPC UA server: each valve's NE 107 status and its alarm (needs asyncua).

Address space (namespace ``urn:valvewatch:monitor``)::

    Objects/
      valvewatch/                 object
        V001/                     object, one per configured valve
          DeviceHealth            Int32: OPC UA DI DeviceHealthEnumeration (NE 107)
                                  0 NORMAL, 1 FAILURE, 2 CHECK_FUNCTION, 3 OFF_SPEC,
                                  4 MAINTENANCE_REQUIRED
          StatusReasons           String: why, the deciding reason first
          Score                   Double: the last window's score
          Threshold               Double: the rule's threshold on the score
          ResidualRmsPct          Double: rms residual of the last window, % of stroke
          AlarmState              String: the ISA-18.2 state (normal, unacknowledged, ...)
          LastWindowEnd           DateTime: end of the last judged window (source time)
          Diagnosis               String: the diagnosis of the last faulty window while the
                                  alarm is not normal (the top hypothesis in words), or ""
          Acknowledge()           method -> AlarmState
          Shelve(DurationS)       method, Double seconds -> AlarmState
          Unshelve()              method -> AlarmState

Node ids are strings, ``ns=<idx>;s=valvewatch/V001/DeviceHealth`` (``idx`` is the
index of ``urn:valvewatch:monitor``, 2 on a fresh server). The variables are read-only
for clients; the methods call the same code as ``valvewatch alarms ack|shelve|unshelve``
(:func:`valvewatch.live.apply_action` on the monitor's store), so an action given
over OPC UA is journaled like one given on the command line, by the operator's name. A
method on a valve that the monitor has not judged yet (nothing in the store) fails with
``BadInvalidState``, a shelve whose duration is not a positive number of seconds with
``BadInvalidArgument``.

Who may do what (:mod:`._security`): the server offers the ``[server]`` security
policies with its certificate, trusts the client certificates given, and activates
sessions of its ``[[server.user]]`` users (and anonymous ones, unless ``anonymous =
false``); every session may browse, read and subscribe, and only an operator's may call
the methods (``BadUserAccessDenied`` otherwise).
"""

from __future__ import annotations

import datetime as _dt
import logging
import math
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass
from typing import Any

from asyncua import Server, ua

from ..._errors import ValvewatchError
from ...ne107 import NE107
from ..config import ServerConfig
from ._security import operator_calling, secure_server
from ._simplant import parse_endpoint

__all__ = ["MONITOR_NAMESPACE", "MonitorServer", "PublishedStatus", "status_node_id"]

logger = logging.getLogger(__name__)

#: The namespace URI of the monitor's nodes.
MONITOR_NAMESPACE = "urn:valvewatch:monitor"

#: An operator action: ``(valve, action, duration_s, by) -> the alarm state after it``.
ActionHandler = Callable[[str, str, "float | None", str], Awaitable[str]]

_VARIABLES: tuple[tuple[str, ua.VariantType, str], ...] = (
    ("DeviceHealth", ua.VariantType.Int32, "NE 107 status as OPC UA DI DeviceHealthEnumeration"),
    ("StatusReasons", ua.VariantType.String, "why the status is what it is"),
    ("Score", ua.VariantType.Double, "score of the last window"),
    ("Threshold", ua.VariantType.Double, "threshold of the rule on the score"),
    ("ResidualRmsPct", ua.VariantType.Double, "rms residual of the last window, % of stroke"),
    ("AlarmState", ua.VariantType.String, "ISA-18.2 alarm state"),
    ("LastWindowEnd", ua.VariantType.DateTime, "end of the last judged window"),
    ("Diagnosis", ua.VariantType.String, "diagnosis of the last faulty window, in words"),
)


def status_node_id(ns: int, valve: str, name: str) -> str:
    """The string node id of a valve's variable or method: ``ns=2;s=valvewatch/V001/Score``."""
    return f"ns={ns};s=valvewatch/{valve}/{name}"


@dataclass(frozen=True)
class PublishedStatus:
    """What the server shows for one valve.

    ``score``, ``threshold``, ``residual_rms_pct`` and ``last_window_end`` (Unix s) are
    None before the first window; their variables then have the status
    ``UncertainInitialValue``. ``diagnosis`` is the diagnosis of the last faulty window
    in words while the alarm is not normal, else empty.
    """

    status: NE107
    reasons: tuple[str, ...]
    alarm_state: str
    score: float | None = None
    threshold: float | None = None
    residual_rms_pct: float | None = None
    last_window_end: float | None = None
    diagnosis: str = ""


class MonitorServer:
    """An OPC UA server publishing each valve's :class:`PublishedStatus`, with alarm methods.

    Parameters
    ----------
    endpoint : str
        ``opc.tcp://HOST:PORT``; port 0 picks a free port (see :attr:`endpoint`).
    valves : sequence of str
        The valves, in the order they are shown.
    on_action : callable
        ``await on_action(valve, action, duration_s, by)`` with ``action`` one of
        ``'ack'``, ``'shelve'``, ``'unshelve'`` and ``by`` who acts; returns the alarm
        state after it. It may raise :class:`ValvewatchError` (the call then fails with
        ``BadInvalidState``).
    config : ServerConfig, optional
        The ``[server]`` table's security, certificate, trusted clients and users
        (default: no security, anonymous sessions that may only read).
    """

    def __init__(
        self,
        endpoint: str,
        valves: Sequence[str],
        *,
        on_action: ActionHandler,
        config: ServerConfig | None = None,
    ) -> None:
        self.host, self.port = parse_endpoint(endpoint)
        self.valves = list(valves)
        self.on_action = on_action
        self.config = config or ServerConfig(endpoint)
        self.ns = -1
        self.updates = 0
        self._server: Server | None = None
        self._nodes: dict[str, dict[str, ua.NodeId]] = {}
        self._shown: dict[str, dict[str, Any]] = {}  # per valve, each variable's value written

    @property
    def endpoint(self) -> str:
        """The endpoint URL clients connect to (with the actual port once started)."""
        return f"opc.tcp://{self.host}:{self.port}"

    async def start(self) -> None:
        """Build the address space and start listening."""
        srv = Server()
        await srv.init()
        srv.set_endpoint(self.endpoint)
        srv.set_server_name("valvewatch monitor")
        c = self.config
        await secure_server(
            srv,
            security=c.security,
            certificate=c.certificate,
            private_key=c.private_key,
            users=c.users,
            anonymous=c.anonymous,
            trusted_clients=c.trusted_clients,
        )
        ns = self.ns = await srv.register_namespace(MONITOR_NAMESPACE)
        root = await srv.nodes.objects.add_object(
            ua.NodeId.from_string(f"ns={ns};s=valvewatch"), ua.QualifiedName("valvewatch", ns)
        )
        for valve in self.valves:
            await self._add_valve(root, valve)
        try:
            await srv.start()
        except OSError as exc:
            raise ValvewatchError(
                f"[server] cannot listen on {self.endpoint}: {exc.strerror or exc}"
            ) from None
        assert srv.bserver is not None
        self.port = int(srv.bserver.port)
        self._server = srv
        logger.info("monitor: serving %d valves' status at %s", len(self.valves), self.endpoint)

    async def _add_valve(self, root: Any, valve: str) -> None:
        ns = self.ns
        obj = await root.add_object(
            ua.NodeId.from_string(f"ns={ns};s=valvewatch/{valve}"), ua.QualifiedName(valve, ns)
        )
        nodes: dict[str, ua.NodeId] = {}
        for name, vt, text in _VARIABLES:
            var = await obj.add_variable(
                ua.NodeId.from_string(status_node_id(ns, valve, name)),
                ua.QualifiedName(name, ns),
                _initial(name, vt),
                varianttype=vt,
            )
            await var.write_attribute(
                ua.AttributeIds.Description, ua.DataValue(ua.Variant(ua.LocalizedText(text)))
            )
            nodes[name] = var.nodeid
        out = [_argument("AlarmState", ua.VariantType.String, "the alarm state after the call")]
        dur = [_argument("DurationS", ua.VariantType.Double, "how long to shelve, s")]
        for name, action, inputs in (
            ("Acknowledge", "ack", []),
            ("Shelve", "shelve", dur),
            ("Unshelve", "unshelve", []),
        ):
            await obj.add_method(
                ua.NodeId.from_string(status_node_id(ns, valve, name)),
                ua.QualifiedName(name, ns),
                self._method(valve, action),
                inputs,
                out,
            )
        self._nodes[valve] = nodes

    def _method(self, valve: str, action: str) -> Callable[..., Awaitable[Any]]:
        async def call(parent: ua.NodeId, *args: ua.Variant) -> Any:
            by = operator_calling()
            if by is None:  # the ruleset did not let an operator's session call
                return _code(ua.StatusCodes.BadUserAccessDenied)
            duration = None
            if action == "shelve":
                v = args[0].Value if len(args) == 1 else None
                if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                    return _code(ua.StatusCodes.BadInvalidArgument)
                duration = float(v)
            elif args:
                return _code(ua.StatusCodes.BadTooManyArguments)
            try:
                state = await self.on_action(valve, action, duration, f"{by} (OPC UA)")
            except ValvewatchError as exc:
                logger.warning("monitor: OPC UA %s on %s refused: %s", action, valve, exc)
                return _code(ua.StatusCodes.BadInvalidState)
            return [ua.Variant(state, ua.VariantType.String)]

        return call

    async def stop(self) -> None:
        """Stop the server."""
        if self._server is not None:
            srv, self._server = self._server, None
            await srv.stop()

    async def publish(self, valve: str, st: PublishedStatus, *, force: bool = False) -> None:
        """Show ``st`` as ``valve``'s variables: those whose value changed (all with
        ``force``), written with one time stamp, the monitor's clock now."""
        srv = self._server
        if srv is None:
            return
        nodes = self._nodes[valve]
        shown = self._shown.setdefault(valve, {})
        now = ua.DateTime.now(_dt.UTC)
        end = None
        if st.last_window_end is not None:
            end = _dt.datetime.fromtimestamp(st.last_window_end, tz=_dt.UTC)
        values: tuple[tuple[str, Any], ...] = (
            ("DeviceHealth", int(st.status)),
            ("StatusReasons", "; ".join(st.reasons)),
            ("Score", st.score),
            ("Threshold", st.threshold),
            ("ResidualRmsPct", st.residual_rms_pct),
            ("AlarmState", st.alarm_state),
            ("LastWindowEnd", end),
            ("Diagnosis", st.diagnosis),
        )
        for (name, value), (_, vt, _text) in zip(values, _VARIABLES, strict=True):
            if not force and name in shown and shown[name] == value:
                continue
            if value is None:
                dv = _initial(name, vt)
            else:
                dv = ua.DataValue(ua.Variant(value, vt), SourceTimestamp=now, ServerTimestamp=now)
            await srv.write_attribute_value(nodes[name], dv)
            shown[name] = value
        self.updates += 1


def _initial(name: str, vt: ua.VariantType) -> ua.DataValue:
    """A variable's value before the first window: empty, ``UncertainInitialValue``."""
    empty: dict[ua.VariantType, Any] = {
        ua.VariantType.Int32: int(NE107.CHECK_FUNCTION),
        ua.VariantType.String: "normal" if name == "AlarmState" else "",
        ua.VariantType.Double: math.nan,
        ua.VariantType.DateTime: _dt.datetime(1601, 1, 1, tzinfo=_dt.UTC),
    }
    return ua.DataValue(
        ua.Variant(empty[vt], vt), StatusCode=_code(ua.StatusCodes.UncertainInitialValue)
    )


def _code(code: int) -> ua.StatusCode:
    return ua.StatusCode(ua.UInt32(code))


def _argument(name: str, vt: ua.VariantType, text: str) -> ua.Argument:
    arg = ua.Argument()
    arg.Name = name
    arg.DataType = ua.NodeId(ua.Int32(vt.value))
    arg.ValueRank = -1
    arg.Description = ua.LocalizedText(text)
    return arg
