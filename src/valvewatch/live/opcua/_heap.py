"""Keeping the long-lived objects of a running monitor out of the cyclic collector's passes.

A monitor of many valves holds hundreds of thousands of long-lived objects: the address
space of its own OPC UA server, the subscription's nodes, the models. Python's cyclic
garbage collector walks all of them at each full pass, which at 1000 valves stopped the
event loop for up to a second (measured by ``benchmarks/bench_live.py``, ``gc_passes``).
:func:`settle` freezes what is alive once the monitor has started (after a full pass),
so later passes walk only what was made since, and makes the passes over the youngest
objects rarer (each judged window allocates hundreds of short-lived objects, most freed
at once by reference counting); :func:`release` undoes both when the monitor stops.
"""

from __future__ import annotations

import gc

__all__ = ["release", "settle"]


#: Allocations between two passes over the youngest objects while a monitor runs
#: (Python's default is 700: at 1000 valves a pass every two or three valves judged).
YOUNG_THRESHOLD = 20_000

_saved: tuple[int, int, int] | None = None  # the thresholds before settle()


def settle() -> None:
    """Collect garbage now, then leave every object alive out of later passes, and pass
    over the youngest objects less often.

    Called again after a reconnection, it first gives the objects frozen before back,
    so an earlier connection's objects, garbage by then, are collected.
    """
    global _saved
    gc.unfreeze()
    gc.collect()
    gc.freeze()
    if _saved is None:
        _saved = gc.get_threshold()
        gc.set_threshold(max(YOUNG_THRESHOLD, _saved[0]), *_saved[1:])


def release() -> None:
    """Give the frozen objects back to the collector and its thresholds as they were."""
    global _saved
    gc.unfreeze()
    if _saved is not None:
        gc.set_threshold(*_saved)
        _saved = None
