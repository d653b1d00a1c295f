"""``valvewatch detect``: run a trained model beside a record and call each window."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import DataError, ParameterError
from .._words import plural
from ..data import Dataset, release_reader_memory, write_table
from ..detection import DEFAULT_WINDOW, RESTARTS, rule_kinds
from ..model import ValveModel
from ..pipeline import (
    NOT_JUDGED,
    WINDOW_FIELDS,
    RecordDetection,
    RuleChoice,
    check_limits,
    check_record_windows,
    choose_rule,
    detect_record,
    healthy_fit,
)
from ..report import dumps
from ._common import (
    add_data_options,
    check_output_path,
    info,
    load_record,
    positive_float,
    positive_int,
)
from ._extra_inputs import add_extra_input_options, extra_for_model
from ._limit_option import add_limit_option


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "detect",
        help="run a trained model beside a valve record and call each window normal or faulty",
        description=textwrap.dedent(
            """\
            Run the trained predictor in parallel with the record (free run, started
            from the measured position at the start of each contiguous segment), form
            the residual r = y - yhat, the energies of input, output and residual over
            windows (160 samples by default, consecutive unless --step is given) and
            call each window normal or faulty.

            Rules: one-class (default) uses the residual-energy threshold that
            'valvewatch train' calibrated on held-out healthy data to a chosen
            false-alarm rate and stored in the model file; threshold uses
            --threshold E on the residual energy; --rule-file uses any rule saved as
            JSON from the Python API (e.g. the paper's sigmoid classifier).

            Diagnosis: when windows are faulty and the model stores the healthy
            valve's physical fit (train adds it), every fault hypothesis (friction,
            input offset, stroke time, time constant, sensor bias and gain) is fitted
            to the faulty windows of the record together, as one fault, starting from
            the healthy parameters, and ranked by BIC; the table's last line says the
            top one in words (or "unknown fault", or the group the record cannot tell
            apart), --json adds the ranked list as summary.diagnosis, and --plot draws
            the fitted faulty model beside the measurement.

            Maintenance limits: with --limit KIND=VALUE (repeatable), when the
            diagnosis reports a fault of that kind growing linearly in time (a ramp),
            the table says when it reaches VALUE at the fitted rate, with the range
            from the rate's 95 %% interval, and --json adds summary.time_to_limit;
            when it reports no such ramp it says so, with no time."""
        ),
        epilog=textwrap.dedent(
            """\
            exit status: 0 when the record was scored (whatever the verdicts), 1 only
            with --fail-on-fault and at least one faulty window, 2 for bad input.

            examples:
              valvewatch detect model.json plant.csv
              valvewatch detect model.json plant.csv --step 40 --json > verdicts.json
              valvewatch detect model.json plant.csv --rule threshold --threshold 0.02
              valvewatch detect model.json plant.csv --fail-on-fault -q
              valvewatch detect model.json plant.csv --plot plant-detect.png
              valvewatch detect model.json plant.csv --csv verdicts.parquet
              valvewatch detect model.json plant.csv --limit friction=20 --limit pressure_offset=-10
              valvewatch detect bank.json plant.csv --json   (a bank: train --residual)

            every window has its start and end as sample indices counted in the
            whole record (samples left out in a gap included), its wall-clock start
            and end (ISO 8601 when the file has date-time stamps, else seconds) and
            its rms residual in %% of stroke beside the energies."""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "model",
        metavar="MODEL",
        help="model file written by 'valvewatch train', or a residual bank file (train "
        "--residual): every residual is scored, each one's energy shown, and a window is "
        "faulty when any fires",
    )
    p.add_argument("data", metavar="DATA", help="record to check (.csv, .parquet, ...)")
    p.add_argument(
        "--window",
        type=positive_int,
        default=None,
        metavar="N",
        help=f"samples per window (default: the calibrated window, else {DEFAULT_WINDOW})",
    )
    p.add_argument(
        "--step",
        type=positive_int,
        default=None,
        metavar="N",
        help="samples between window starts (default: the window: consecutive windows; "
        "smaller: sliding windows)",
    )
    p.add_argument(
        "--rule",
        choices=rule_kinds(),
        default=None,
        help="decision rule: the one of this kind stored in the model, or for a rule made "
        "from a threshold (threshold) the one given by --threshold (default: the rule "
        "stored in the model by 'train')",
    )
    p.add_argument(
        "--threshold",
        type=positive_float,
        default=None,
        metavar="E",
        help="threshold on the score for a rule made from a threshold alone: for --rule "
        "threshold, the residual energy (sum of squared residual over a window, fraction of "
        "stroke squared)",
    )
    p.add_argument(
        "--rule-file",
        default=None,
        metavar="FILE",
        help="JSON description of a fitted rule (DecisionRule.to_dict()); overrides --rule",
    )
    p.add_argument(
        "--restart",
        choices=RESTARTS,
        default=None,
        help="start the predictor from the measured position once per segment or at every "
        "window (default: as calibrated, else segment)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument(
        "--fail-on-fault",
        action="store_true",
        help="exit with status 1 when any window is faulty (default: 0 whenever scoring worked)",
    )
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        default=None,
        help="also draw the measured and predicted position, the residual and the window "
        "scores against the threshold into this PNG",
    )
    p.add_argument(
        "--csv",
        metavar="FILE",
        default=None,
        help="also write one row per window (indices, wall-clock start and end, energies, "
        "rms residual %%, score, verdict) to FILE: CSV, or Parquet when FILE ends in .parquet",
    )
    add_limit_option(p)
    p.add_argument(
        "--force", action="store_true", help="replace the --plot or --csv file if it exists"
    )
    add_data_options(
        p,
        output=True,
        dt_help="sample time, s, when the file has no time column",
    )
    add_extra_input_options(p)
    p.set_defaults(func=run)


def _choose_rule(args: argparse.Namespace, valve: ValveModel) -> RuleChoice:
    """The rule the options choose (:func:`valvewatch.pipeline.choose_rule`)."""
    return choose_rule(
        valve,
        rule=args.rule,
        threshold=args.threshold,
        rule_file=args.rule_file or None,
        window=args.window,
        restart=args.restart,
        model_name=args.model,
    )


def rms_basis(rec: Dataset) -> str:
    """What ``residual_rms_pct`` is a percentage of: the stroke, and the span it is read as."""
    m = rec.output_map
    if m.unit in ("fraction", "%"):
        return "stroke"
    return f"stroke, read as the output span {m.describe()}"


def _when(v: str | float) -> str:
    return v if isinstance(v, str) else f"{v:.1f}"


def _report(args: argparse.Namespace, rec: Dataset, found: RecordDetection, rule_text: str) -> str:
    res, diag = found.result, found.diagnosis
    clock = res.time is not None and res.time.has_clock
    wt = 25 if clock else 9
    unit = "" if clock else " s"
    lines = [
        f"{args.data}: {rec.n_samples} samples at {rec.dt:g} s, "
        f"{plural(len(rec.segments), 'segment')}; model {args.model}",
        f"rule: {rule_text}",
        *(
            []
            if found.routine is None
            else [
                "verdicts: the healthy physical model's residual judged window by window "
                "(routine data: windows that cannot show a fault are not judged); E_r and "
                "score are the rule's"
            ]
        ),
        f"windows of {res.window} samples, step {res.step}, predictor started at every "
        f"{res.restart}; k: sample index in the whole record; rms r: residual in % of "
        f"{rms_basis(rec)}",
        "",
        f"{'window':>6} {'start k':>8} {'end k':>8} {'start' + unit:>{wt}} {'end' + unit:>{wt}} "
        f"{'E_u':>9} {'E_y':>9} {'E_r':>10} {'rms r %':>8} {'score':>10}  verdict",
    ]
    for i, w in enumerate(found.windows()):
        lines.append(
            f"{i + 1:>6} {w['start']:>8} {w['end']:>8} {_when(w['start_time']):>{wt}} "
            f"{_when(w['end_time']):>{wt}} {w['energy_input']:>9.3f} {w['energy_output']:>9.3f} "
            f"{w['energy_residual']:>10.4g} {w['residual_rms_pct']:>8.3f} {w['score']:>10.4g}  "
            f"{'FAULTY' if w['faulty'] else w['verdict']}"
        )
    s = res.summary()
    n, k = s["windows"], s["faulty"]
    first = ""
    if k:
        when = s["first_faulty_time"]
        first = f"; first faulty window starts at {_when(when)}{'' if clock else ' s'}"
    lines.append("")
    lines.append(f"summary: {k} of {n} windows faulty ({100 * k / n:.0f} %){first}")
    if found.routine is not None:
        lines.extend(routine_lines(found.summary()["routine"], n))
    if s["segments_too_short"]:
        lines.append(
            f"note: {plural(len(s['segments_too_short']), 'segment')} shorter than a window not "
            "scored"
        )
    lines.append(f"diagnosis: {diag.note}")
    if diag.action:
        lines.append(f"action: {diag.action}")
    lines.extend(f"time to limit: {f.note}" for f in diag.limits)
    return "\n".join(lines)


def routine_lines(s: dict[str, Any], n: int) -> list[str]:
    """The summary's lines on the windows not judged, and per fault kind the share of the
    record's windows that were judged and could show it."""
    why = [f"{s[key]} {word}" for word, key in NOT_JUDGED.items() if s[key]]
    lines = [
        f"not judged: {s['not_judged']} of {n} windows"
        + (f" ({', '.join(why)}); only faulty windows raise an alarm" if why else "")
    ]
    if s["can_show_fraction"]:  # shares of all n windows, as the train report's
        lines.append(
            f"judged windows that could show, of all {n}: "
            + ", ".join(f"{k} {100 * v:.0f} %" for k, v in s["can_show_fraction"].items())
        )
    return lines


def write_windows(found: RecordDetection, path: Path) -> None:
    """One row per window (the ``--json`` keys, plus its number) to CSV or Parquet."""
    import pandas as pd  # only when a table is written

    rows = found.windows()
    cols = ["window", *WINDOW_FIELDS]
    df = pd.DataFrame([{"window": i + 1, **w} for i, w in enumerate(rows)], columns=cols)
    write_table(df, path, overwrite=True)


def _json_output(args: argparse.Namespace, rec: Dataset, found: RecordDetection) -> dict[str, Any]:
    """What ``--json`` prints: the windows and the summary, with the diagnosis."""
    res, diag = found.result, found.diagnosis
    out = res.to_dict()
    out["windows"] = found.windows()
    first = out["summary"]["first_faulty_start"]
    assert res.time is not None
    out["summary"].update(
        {
            "model": args.model,
            "data": args.data,
            "dt": rec.dt,
            "first_faulty_time_s": (
                None
                if first is None
                else float(res.time.time_s[res.energies.start[np.argmax(res.faulty)]])
            ),
            "time_kind": "datetime" if res.time.has_clock else "seconds",
            "residual_rms_pct_of": rms_basis(rec),
            "rule_description": res.rule,
            **diag.summary(),
        }
    )
    if found.routine is not None:
        out["summary"]["routine"] = found.summary()["routine"]
    return out


def run(args: argparse.Namespace) -> int:
    valve = ValveModel.load(args.model)
    if valve.is_bank:  # a residual bank (train --residual)
        from ._detect_bank import run_bank

        if args.limits:
            raise ParameterError(
                f"--limit: {args.model} is a residual bank, which gives no diagnosis to "
                "forecast from; use a model file from 'valvewatch train'"
            )

        return run_bank(args, valve)
    plot = table = None
    if args.plot is not None:
        if Path(args.plot).suffix.lower() != ".png":
            raise DataError(f"{args.plot}: --plot writes a PNG; give a name ending in .png")
        plot = check_output_path(args.plot, force=args.force, inputs=(args.model, args.data))
    if args.csv is not None:
        if Path(args.csv).suffix.lower() not in (".csv", ".parquet"):
            raise DataError(
                f"{args.csv}: --csv writes a .csv file, or Parquet for a name ending in .parquet"
            )
        table = check_output_path(args.csv, force=args.force, inputs=(args.model, args.data))
        if plot is not None and table == plot:
            raise DataError(f"{args.csv}: --csv and --plot name the same file")
    chosen = _choose_rule(args, valve)
    limits = check_limits(args.limits, healthy_fit(valve)[0]) if args.limits else ()
    rec = load_record(args, args.data, model=valve, model_path=args.model)  # its data mapping
    y = rec.require_output()
    ev = extra_for_model(args, valve, rec, args.model)
    rec = rec.signals_only()  # the file's table can go: a long record's other copy
    release_reader_memory()
    check_record_windows(rec, chosen.window, step=args.step, restart=chosen.restart, name=args.data)
    info(args, f"detecting on {args.data} with {chosen.description}")
    found = detect_record(
        valve,
        rec,
        rule=chosen.rule,
        window=chosen.window,
        restart=chosen.restart,
        step=args.step,
        extra=ev,
        names=(args.model, args.data),
        routine=args.rule_file is None and args.threshold is None,
        limits=limits,
        signals=plot is not None,  # the per-sample traces only for the figure
    )
    if found.warning is not None:
        info(args, f"warning: {found.warning}")
    res, diag = found.result, found.diagnosis
    if table is not None:
        write_windows(found, table)
    if args.json:
        print(dumps(_json_output(args, rec, found)))
    else:
        print(_report(args, rec, found, chosen.description))
    if table is not None:
        info(args, f"wrote {table}")
    if plot is not None:
        from ..report import plot_residual_trace  # matplotlib only when a figure is asked for

        assert rec.time_s is not None
        plot_residual_trace(
            res,
            y,
            plot,
            dt=rec.dt,
            t0=float(rec.time_s[0]),
            title=Path(args.data).name,
            diagnosis=diag.diagnosis,
        )
        info(args, f"wrote {plot}")
    return 1 if args.fail_on_fault and bool(np.any(res.faulty)) else 0
