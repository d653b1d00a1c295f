"""The monitor's diagnosis step: pending faulty windows diagnosed off the event loop.

A raise is diagnosed first; at most ``limit`` windows per flush, within ``timeout_s``;
the ones left over are committed with the reason they were not diagnosed.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
from collections.abc import Sequence

from ._diagnosis import not_diagnosed
from ._monitor import ValveMonitor

__all__ = ["diagnose_pending"]


async def diagnose_pending(
    monitors: Sequence[ValveMonitor],
    pool: concurrent.futures.Executor,
    *,
    limit: int,
    timeout_s: float,
) -> int:
    """Diagnose the monitors' undiagnosed faulty windows in ``pool``; return how many."""
    todo = [(m, pw) for m in monitors for pw in m.undiagnosed()]
    if not todo:
        return 0
    todo.sort(key=lambda x: x[0].alarm.active)  # a raise first
    loop = asyncio.get_running_loop()
    take = todo[:limit]
    futs = [loop.run_in_executor(pool, m.diagnose, pw) for m, pw in take]
    done, _ = await asyncio.wait(futs, timeout=timeout_s)
    n = 0
    for (m, pw), f in zip(take, futs, strict=True):
        if f in done and f.exception() is None:
            m.set_diagnosis(pw, f.result())
            n += 1
        else:
            f.cancel()
            m.set_diagnosis(pw, not_diagnosed("not diagnosed: the diagnosis took too long"))
    for m, pw in todo[limit:]:
        m.set_diagnosis(
            pw, not_diagnosed(f"not diagnosed: more than {limit} faulty windows in one flush")
        )
    return n
