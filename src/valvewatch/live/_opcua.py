"""Small helpers over asyncua shared by the live path's clients (needs asyncua)."""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable, Sequence
from typing import Any

from asyncua import Node, ua
from asyncua.common.subscription import Subscription

__all__ = ["SampleHandler", "subscribe_every_sample"]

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


class SampleHandler:
    """A subscription's handler: each data change to ``on_sample(node, value, data_value)``."""

    def __init__(self, on_sample: Callable[[Node, Any, ua.DataValue], None]) -> None:
        self.on_sample = on_sample

    def datachange_notification(self, node: Node, val: Any, data: Any) -> None:
        self.on_sample(node, val, data.monitored_item.Value)

    def status_change_notification(self, status: Any) -> None:  # pragma: no cover - rare
        logger.warning("subscription status changed: %s", status)
