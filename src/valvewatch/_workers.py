"""Worker processes of the package's process pools (``fleet``, ``benchmark damadics``).

:func:`pool_context` forks the workers from a clean server process (``forkserver``) that
has imported a given module already, so each worker starts with the library loaded and
without the parent's threads; :func:`limit_threads` keeps each worker's thread pools to
one thread, so that parallel workers do not fight over the cores.
"""

from __future__ import annotations

import multiprocessing
from typing import Any

__all__ = ["limit_threads", "pool_context"]

_LIMITED = {"done": False}


def limit_threads() -> None:
    """One thread for this process's BLAS/OpenMP pools, numba's and Arrow's (once).

    Called in every worker before its first job. A job's work is one sequential
    recurrence plus small linear algebra; thread pools that each span every core
    make parallel workers fight over the cores, and the results do not depend on it.
    """
    if _LIMITED["done"]:
        return
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
    try:
        import numba

        numba.set_num_threads(1)
    except (ImportError, ValueError):  # pragma: no cover - numba is a dependency
        pass
    try:
        import pyarrow

        pyarrow.set_cpu_count(1)
    except ImportError:  # pragma: no cover - pyarrow is a dependency
        pass
    _LIMITED["done"] = True


def pool_context(preload: str) -> Any:
    """The multiprocessing context of a pool whose workers have ``preload`` imported:
    ``forkserver`` where the platform has it, else ``spawn``."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload([preload])
        return ctx
    return multiprocessing.get_context("spawn")  # pragma: no cover - Windows
