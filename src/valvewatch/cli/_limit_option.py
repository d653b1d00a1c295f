"""``--limit KIND=VALUE`` of ``valvewatch detect``: maintenance limits on ramping faults.

The command line only parses ``KIND=VALUE``; which kinds and values are accepted, and
what is said about each limit, is the library's (:mod:`valvewatch.pipeline._limits`).
"""

from __future__ import annotations

import argparse


def limit_arg(text: str) -> tuple[str, float]:
    """``KIND=VALUE`` -> ``(KIND, VALUE)``; the kind and value are checked by the library."""
    kind, eq, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = None
    if not eq or not kind.strip() or number is None:
        raise argparse.ArgumentTypeError(
            f"expected KIND=VALUE (a fault kind, '=', the limit in its unit), got {text!r}"
        )
    return kind.strip(), number


def add_limit_option(p: argparse.ArgumentParser) -> None:
    """``--limit`` (repeatable, to ``args.limits``: a list of ``(kind, value)`` or None)."""
    p.add_argument(
        "--limit",
        dest="limits",
        type=limit_arg,
        action="append",
        default=None,
        metavar="KIND=VALUE",
        help="a maintenance limit on a fault kind of the diagnosis (friction, "
        "pressure_offset, stroke_time, time_constant, sensor_bias, sensor_gain) in its unit "
        "(%% of stroke, the input's unit, s, ratio), e.g. friction=20 or pressure_offset=-10: "
        "when the diagnosis reports a ramp of that kind, say when it reaches VALUE; repeat "
        "for several",
    )
