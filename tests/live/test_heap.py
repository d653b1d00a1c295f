"""The monitor's long-lived objects are kept out of the collector's passes, and given back."""

from __future__ import annotations

import gc
import weakref

from valvewatch.live.opcua import _heap


class _Cycle:
    def __init__(self) -> None:
        self.me = self


def test_settle_freezes_what_is_alive_and_collects_garbage_first():
    gc.unfreeze()
    before = gc.get_threshold()
    try:
        c = _Cycle()
        gone = weakref.ref(c)
        del c  # cyclic garbage: collected by settle, not frozen
        keep = [_Cycle() for _ in range(10)]
        _heap.settle()
        assert gc.get_freeze_count() > 0
        assert gone() is None
        frozen = gc.get_freeze_count()
        _heap.settle()  # again (a reconnection): unfrozen, collected, frozen again
        assert abs(gc.get_freeze_count() - frozen) < frozen
        assert gc.get_threshold()[0] >= _heap.YOUNG_THRESHOLD
        _heap.release()
        assert gc.get_freeze_count() == 0
        assert gc.get_threshold() == before
        assert len(keep) == 10
    finally:
        _heap.release()
        gc.set_threshold(*before)
