"""``valvewatch loop-check``: oscillation, valve stiction and valve health of control loops."""

from __future__ import annotations

import argparse
import json
import textwrap
from typing import Any

from ._common import (
    UsageError,
    check_output_path,
    delimiter_text,
    info,
    positive_float,
    text_list,
    value_range,
)

SUMMARY = "check control loops from OP and PV: oscillation, valve stiction and its size, travel"
_LOOP_TYPES = ("flow", "pressure", "level", "temperature", "composition")


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "loop-check",
        help=SUMMARY,
        description=textwrap.dedent(
            """\
            Read control-loop records (controller output OP, process variable PV,
            setpoint SP and mode; no valve position needed) and say for each: whether
            the loop oscillates (period, regularity, and whether loops checked together
            share the oscillation), whether its valve sticks (stiction, no stiction or
            cannot tell, with a probability and each method's own verdict), the
            stiction's size S and slip jump J in % of the valve's span with an
            interval, and the valve's travel, reversals, time at the limits and in
            manual. Stretches in manual are left out. The columns are found by name
            (MV/OP, PV, SP/SV, MODE) unless given; the loop type comes from the tag
            (FIC flow, PIC pressure, LIC level, TIC temperature, AIC composition)
            unless given. Exit status 0 whatever the verdict, 2 for bad input."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch loop-check export.txt
              valvewatch loop-check FIC101.csv --op-col OUT --pv-col MEAS --json
              valvewatch loop-check LIC5.csv --loop-type level --plot lic5.png
              valvewatch loop-check FIC1.txt FIC2.txt PIC3.txt   # shared oscillations"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "data",
        nargs="+",
        metavar="FILE",
        help="loop records (.csv, .txt, .tsv, .parquet, .mat; wide or long)",
    )
    cols = p.add_argument_group("columns (found by name when not given)")
    for role, what in (("op", "controller output"), ("pv", "process variable"),
                       ("sp", "setpoint"), ("mode", "controller mode"),
                       ("position", "measured valve position, where there is one"),
                       ("time", "time stamps")):  # fmt: skip
        cols.add_argument(f"--{role}-col", metavar="C", help=f"column (or tag) of the {what}")
    p.add_argument("--loop-type", choices=_LOOP_TYPES,
                   help="the loop's type (default: from the tag's letters)")  # fmt: skip
    p.add_argument(
        "--op-range",
        type=value_range,
        metavar="LO,HI",
        help="OP values that are 0 and 100 %% of the valve's span (default: %%)",
    )
    p.add_argument(
        "--auto-modes",
        type=text_list,
        metavar="M,M",
        help="mode values that mean automatic (default: 1, AUTO, CAS ...)",
    )
    p.add_argument(
        "--dt",
        type=positive_float,
        metavar="S",
        help="sample time, s (default: the median step of the time stamps)",
    )
    p.add_argument(
        "--layout",
        choices=("auto", "wide", "long"),
        default="auto",
        help="wide (a column per signal) or long (tag, time, value rows)",
    )
    p.add_argument("--delimiter", type=delimiter_text, help="text delimiter (default: detected)")
    p.add_argument(
        "--json",
        action="store_true",
        help='print one JSON object (several files: {"loops": [...]})',
    )
    p.add_argument("--plot", metavar="FIG",
                   help="write a figure: OP, PV, SP over time and the OP-PV plot with the "
                        "fitted valve (one FILE only)")  # fmt: skip
    p.add_argument("--force", action="store_true", help="replace an existing figure")
    p.set_defaults(func=run)


def _read(args: argparse.Namespace) -> list[Any]:
    from ..data import AUTO_MODES, ReadOptions, read_loop

    time_col = args.time_col if args.time_col is not None else "time_s"
    opts = ReadOptions(time_col=time_col, dt=args.dt, layout=args.layout,
                       delimiter=args.delimiter)  # fmt: skip
    kwargs: dict[str, Any] = {
        "op_col": args.op_col, "pv_col": args.pv_col, "sp_col": args.sp_col,
        "mode_col": args.mode_col, "position_col": args.position_col,
        "op_range": args.op_range, "loop_type": args.loop_type,
        "auto_modes": args.auto_modes or AUTO_MODES, "options": opts,
    }  # fmt: skip
    return [read_loop(f, **kwargs) for f in args.data]


def _lines(d: dict[str, Any]) -> list[str]:
    osc, st, valve = d["oscillation"], d["stiction"], d["valve"]
    kind = f"{d['loop_type']} loop" if d["loop_type"] else "loop of unknown type"
    judged = d["judged_samples"]
    out = [
        f"{d['source']}: {d['tag'] or 'no tag'} ({kind}), {d['samples']} samples at "
        f"{d['dt_s']:g} s" + (f", samples {judged[0]}..{judged[1]} judged" if judged else "")
    ]
    if osc["present"]:
        shared = {"shared": f", shared with {', '.join(osc['shared_with'])}",
                  "own": ", not shared by the other loops"}.get(osc["source"], "")  # fmt: skip
        out.append(f"  oscillation: period {osc['period_s']:.0f} s, regularity "
                   f"{osc['regularity']:.1f}{shared}")  # fmt: skip
    else:
        reg = osc["regularity"]
        out.append("  oscillation: none regular" + (f" (regularity {reg:.2f})" if reg else ""))
    line = f"  stiction: {st['verdict']}, probability {st['probability']:.2f}"
    if st["size_pct"] is not None:
        lo, hi = st["interval_pct"]
        unit = "% of span" if d["op_in_span"] else "(OP units)"
        line += (f"; S {st['size_pct']:.2f} {unit} ({lo:.2f}..{hi:.2f}), "
                 f"J {st['slip_jump_pct']:.2f}")  # fmt: skip
    out += [line, f"    {st['reason']}"]
    for m in st["methods"]:
        stat = "" if m["statistic"] is None else f" ({m['statistic']:.3g})"
        out.append(f"    {m['name']}: {m['verdict']}{stat}: {m['reason']}")
    out.append(f"  valve: travel {valve['travel_pct']:.1f} % ({valve['signal']}), "
               f"{valve['reversals']} reversals, {valve['time_at_limits_s']:g} s at the limits, "
               f"{valve['time_in_manual_s']:g} s in manual")  # fmt: skip
    return out


def run(args: argparse.Namespace) -> int:
    if args.plot and len(args.data) > 1:
        raise UsageError("valvewatch loop-check: error: --plot takes one FILE; give one file")
    if args.plot:
        check_output_path(args.plot, force=args.force, inputs=tuple(args.data))
    records = _read(args)
    from ..loops import check_loops

    checks = check_loops(records)
    if args.plot:
        from ..loops import plot_loop_check

        plot_loop_check(checks[0], args.plot)
        info(args, f"wrote {args.plot}")
    dicts = [c.to_dict() for c in checks]
    if args.json:
        print(json.dumps(dicts[0] if len(dicts) == 1 else {"loops": dicts}))
        return 0
    for d in dicts:
        print("\n".join(_lines(d)))
    return 0
