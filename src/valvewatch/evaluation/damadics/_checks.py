"""The argument checks shared by the DAMADICS benchmark's functions (one message each)."""

from __future__ import annotations

import numpy as np

from ..._errors import check_param
from ...valve.damadics import ACTUATORS

__all__ = [
    "check_actuator",
    "check_hold",
    "check_rate",
    "check_seed",
    "check_window",
    "check_workers",
    "int_in",
]


def check_rate(owner: str, rate: object) -> float:
    """``false_alarm_rate`` as a float in (0, 0.5)."""
    if isinstance(rate, int | float) and not isinstance(rate, bool) and 0 < rate < 0.5:
        return float(rate)
    check_param(owner, "false_alarm_rate", False, "a fraction in (0, 0.5)", rate)
    raise AssertionError  # unreachable: check_param raised


def int_in(owner: str, name: str, v: object, lo: int, hi: int, what: str) -> int:
    """The argument ``name`` as an int in ``lo..hi`` (``what`` says what it counts)."""
    if isinstance(v, int | np.integer) and not isinstance(v, bool) and lo <= v <= hi:
        return int(v)
    check_param(owner, name, False, f"an integer {lo}..{hi} ({what})", v)
    raise AssertionError  # unreachable: check_param raised


def check_window(owner: str, window: object) -> int:
    """``window``: samples of the energy window at 1 s, 2..600."""
    return int_in(owner, "window", window, 2, 600, "samples at 1 s")


def check_hold(owner: str, hold: object) -> int:
    """``hold``: samples of the decision's off-delay at 1 s, 0..3600."""
    return int_in(owner, "hold", hold, 0, 3600, "samples at 1 s")


def check_workers(owner: str, workers: object) -> int:
    """``workers``: processes, 1..256."""
    return int_in(owner, "workers", workers, 1, 256, "processes")


def check_seed(owner: str, seed: object) -> int:
    """``seed``: a non-negative 63-bit integer."""
    return int_in(owner, "seed", seed, 0, 2**63 - 1, "a seed")


def check_actuator(owner: str, actuator: object) -> str:
    """``actuator``: one of the Lublin actuators, any case; returned upper-case."""
    names = tuple(ACTUATORS)
    ok = isinstance(actuator, str) and actuator.upper() in names
    check_param(owner, "actuator", ok, f"one of {', '.join(names)}", actuator)
    return str(actuator).upper()
