"""Small helpers over asyncua shared by the live path's clients (needs asyncua)."""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from asyncua import Client, Node, ua
from asyncua.common.subscription import Subscription

from ..._errors import ValvewatchError

if TYPE_CHECKING:
    from ..config import SourceConfig, ValveConfig

__all__ = ["SampleHandler", "resolve_node", "resolve_signals", "subscribe_every_sample"]

logger = logging.getLogger(__name__)

# client handles of our own monitored items: far from asyncua's own counter
_handles = itertools.count(1_000_000)


async def subscribe_every_sample(
    sub: Subscription,
    nodes: Sequence[Node],
    *,
    sampling_interval_ms: float,
    queue_size: int,
) -> list[int | ua.StatusCode]:
    """Monitor ``nodes`` in one request, reporting every new sample.

    The trigger is StatusValueTimestamp, so a sample that repeats the previous value
    (a held input, a stem stuck by friction) is still reported with its new source
    time stamp; ``queue_size`` samples are kept per node between publishes.
    """
    reqs = []
    for node in nodes:
        rv = ua.ReadValueId()
        rv.NodeId = node.nodeid
        rv.AttributeId = ua.AttributeIds.Value
        params = ua.MonitoringParameters()
        params.ClientHandle = next(_handles)
        params.SamplingInterval = float(sampling_interval_ms)
        params.QueueSize = int(queue_size)
        params.DiscardOldest = True
        params.Filter = ua.DataChangeFilter(Trigger=ua.DataChangeTrigger.StatusValueTimestamp)
        mir = ua.MonitoredItemCreateRequest()
        mir.ItemToMonitor = rv
        mir.MonitoringMode = ua.MonitoringMode.Reporting
        mir.RequestedParameters = params
        reqs.append(mir)
    return await sub.create_monitored_items(reqs)


async def resolve_node(client: Client, text: str, namespace: str | None) -> Node:
    """The node ``text`` names: a node id (``ns=2;s=...``, ``i=85``), or a browse path under
    Objects whose segments without a namespace index take ``namespace``'s.

    Raises ``ua.UaError`` (or ``ValueError``, ``KeyError``) when there is no such node.
    """
    if ("=" in text and ";" in text) or text[:2] in ("i=", "s=", "g=", "b="):
        node = client.get_node(text)
        await node.read_browse_name()  # fails if the node does not exist
        return node
    ns = None
    if namespace is not None:
        ns = await client.get_namespace_index(namespace)
    path = [s if ":" in s else f"{ns}:{s}" for s in text.split("/")]
    return await client.nodes.objects.get_child(path)


async def resolve_signals(
    client: Client,
    valves: Sequence[ValveConfig],
    source: SourceConfig,
    by_node: dict[str, tuple[str, str]],
) -> list[Node]:
    """Every valve's input and position node, in order; ``by_node`` gets each node id's
    ``(valve, signal)``. A signal not found is a :class:`ValvewatchError` naming it."""
    nodes = []
    for v in valves:
        for sig, text in (("input", v.input), ("position", v.position)):
            try:
                node = await resolve_node(client, text, source.namespace)
            except (ua.UaError, ValueError, KeyError) as exc:
                raise ValvewatchError(
                    f"valve {v.name}: cannot find its {sig} {text!r} on {source.endpoint} ({exc})"
                ) from None
            key = node.nodeid.to_string()
            if key in by_node:  # two names for one node (a browse path and a node id)
                other, osig = by_node[key]
                raise ValvewatchError(
                    f"valve {v.name}: its {sig} {text!r} is node {key} on {source.endpoint}, "
                    f"which valve {other}'s {osig} is too: a node feeds one valve"
                )
            by_node[key] = (v.name, sig)
            nodes.append(node)
    return nodes


class SampleHandler:
    """A subscription's handler: each data change to ``on_sample(node, value, data_value)``."""

    def __init__(self, on_sample: Callable[[Node, Any, ua.DataValue], None]) -> None:
        self.on_sample = on_sample

    def datachange_notification(self, node: Node, val: Any, data: Any) -> None:
        self.on_sample(node, val, data.monitored_item.Value)

    def status_change_notification(self, status: Any) -> None:  # pragma: no cover - rare
        logger.warning("subscription status changed: %s", status)
