"""``valvewatch inspect``: read a data file with the layout options, show what is seen."""

from __future__ import annotations

import argparse
import json
import textwrap
from typing import Any

from ..data import record_summary
from ._common import add_data_options, load_record


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "inspect",
        help="read a data file and show what valvewatch sees (samples, dt, ranges, gaps)",
        description=textwrap.dedent(
            """\
            Read a data file exactly as train, detect and simulate --input would, with
            the same layout options, and print what came out: format and layout, the
            columns used, the number of samples and the sample time, each signal's
            range in engineering units and normalised, missing cells and historian
            status texts, repeated time stamps, resampling, gaps and segments. Use it
            to check a historian export before training."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch inspect plant.csv --input-col "CV [%%]" --output-col "X [%%]"
              valvewatch inspect export.csv --layout long --input-col FIC101.OP \\
                  --output-col FIC101.ZT --dt 1 --json
              valvewatch inspect OneHourTestData_ExampleII.mat --input-col 5 \\
                  --output-col 6 --time-col 0 --input-unit %% --output-unit %%"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("data", metavar="DATA", help="data file (.csv, .tsv, .txt, .parquet, .mat)")
    p.add_argument(
        "--no-output",
        action="store_true",
        help="the file has only an input column (as for simulate --input)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_data_options(
        p,
        output=True,
        dt_help="sample time, s (default: the median step of the time column); a different "
        "value resamples the record",
    )
    p.set_defaults(func=run)


def _signal_line(role: str, s: dict[str, Any]) -> str:
    unit = f" {s['unit']}" if s["unit"] and s["unit"] != "fraction" else ""
    e, n = s["engineering"], s["normalised"]
    lo, hi = s["range"]
    return (
        f"  {role:<6} '{s['column']}': {e['min']:.4g}..{e['max']:.4g}{unit} "
        f"(mean {e['mean']:.4g}, std {e['std']:.3g}); range {lo:g}..{hi:g}{unit} "
        f"-> {n['min']:.3f}..{n['max']:.3f} normalised"
    )


def run(args: argparse.Namespace) -> int:
    ds = load_record(args, args.data, require_output=not args.no_output)
    s = record_summary(ds)
    if args.json:
        print(json.dumps(s, indent=None, sort_keys=False))
        return 0
    r = ds.report
    assert r is not None
    how = r.file_format
    if r.delimiter:
        how += f", {r.delimiter}-separated, decimal '{r.decimal}'"
    if r.header_line:
        how += f", header on line {r.header_line}"
    if r.skipped_lines:
        how += f", lines {', '.join(map(str, r.skipped_lines))} skipped"
    lines = [f"{r.source}: {how}; {r.layout} layout"]
    t = f"time {r.time_kind}"
    if r.time_start:
        t += f" from {r.time_start}"
    lines.append(
        f"  {r.rows} rows -> {r.samples} samples at dt {r.dt:g} s ({r.dt_source}), "
        f"{s['duration_s']:g} s; {t}"
    )
    if args.start is not None or args.end is not None:
        lo = f"{args.start:g} s" if args.start is not None else "the start"
        hi = f"{args.end:g} s" if args.end is not None else "the end"
        lines.append(
            f"  selected: {ds.n_samples} of {r.samples} samples, from {lo} to {hi} "
            f"after the first sample"
        )
    lines.append(_signal_line("input", s["input"]))
    if "output" in s:
        lines.append(_signal_line("output", s["output"]))
    if r.n_missing:
        per = ", ".join(f"{k} {v}" for k, v in sorted(r.status_counts.items(), key=lambda x: -x[1]))
        lines.append(f"  missing cells: {r.n_missing} ({per})")
    else:
        lines.append("  missing cells: none")
    if r.rows_without_time:
        lines.append(f"  rows without a time stamp: {r.rows_without_time} (dropped)")
    lines.append(
        f"  repeated time stamps: {r.duplicates}"
        + (f" (kept {r.duplicate_policy})" if r.duplicates else "")
    )
    if r.resampled:
        lines.append(
            f"  resampled to {r.dt:g} s ({r.resample_policy}; steps up to {r.max_gap_s:g} s "
            f"bridged): {r.filled} samples filled"
        )
    else:
        lines.append("  resampled: no (the file's rows are the samples)")
    seg = s["segment_lengths"]
    if r.gaps:
        shown = ", ".join(f"{a:g}..{b:g} s" for a, b in r.gaps[:5])
        more = f", ... ({len(r.gaps)} in all)" if len(r.gaps) > 5 else ""
        lines.append(
            f"  segments: {seg['count']} ({seg['min']}..{seg['max']} samples); "
            f"gaps at {shown}{more}"
        )
    else:
        lines.append(f"  segments: 1 ({seg['max']} samples); no gaps")
    for note in r.notes:
        lines.append(f"  note: {note}")
    print("\n".join(lines))
    return 0
