"""Keeping the long-lived objects of a running monitor out of the cyclic collector's passes.

A monitor of many valves holds hundreds of thousands of long-lived objects: the address
space of its own OPC UA server, the subscription's nodes, the models. Python's cyclic
garbage collector walks all of them at each full pass, which at 1000 valves stopped the
event loop for up to a second (measured by ``benchmarks/bench_live.py``, ``gc_passes``).
:func:`settle` freezes what is alive once the monitor has started (after a full pass),
so later passes walk only what was made since; :func:`release` gives the frozen objects
back to the collector when the monitor stops.
"""

from __future__ import annotations

import gc

__all__ = ["release", "settle"]


def settle() -> None:
    """Collect garbage now, then leave every object alive out of later passes.

    Called again after a reconnection, it first gives the objects frozen before back,
    so an earlier connection's objects, garbage by then, are collected.
    """
    gc.unfreeze()
    gc.collect()
    gc.freeze()


def release() -> None:
    """Give the frozen objects back to the collector (the monitor stops)."""
    gc.unfreeze()
