"""Helpers of the live tests: a free port on 127.0.0.1 (``tests/helpers.py``), and waiting
on a condition.

Servers under test bind port 0 where they can (asyncua's servers read the port back);
:func:`free_port` is for a port that must be known before anything listens on it (a
source that nothing serves). :func:`wait_until` polls a condition with a deadline,
instead of sleeping for a time that a loaded machine may not keep.
"""

from __future__ import annotations

import asyncio
import inspect
from collections.abc import Awaitable, Callable

from ..helpers import free_port

__all__ = ["all_arrived", "free_port", "wait_until"]


async def wait_until(
    condition: Callable[[], bool | Awaitable[bool]], what: str, *, timeout: float = 60.0
) -> None:
    """Wait until ``condition()`` (a function or a coroutine function) is true; fail the
    test naming ``what`` after ``timeout`` seconds."""
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout
    while True:
        ok = condition()
        if inspect.isawaitable(ok):
            ok = await ok
        if ok:
            return
        assert loop.time() < end, f"timed out after {timeout:g} s waiting for {what}"
        await asyncio.sleep(0.05)


def all_arrived(service, last_t: float, slack: float = 1e-3) -> Callable[[], bool]:
    """A condition: every signal of every valve of ``service`` (a MonitorService) has
    reached source time ``last_t`` (the plant's last sample), within ``slack``."""

    def arrived() -> bool:
        return all(
            (x.last_t or 0.0) >= last_t - slack
            for m in service.monitors.values()
            for x in m._tracks
        )

    return arrived
