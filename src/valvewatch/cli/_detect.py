"""``valvewatch detect``: run a trained model beside a record and call each window."""

from __future__ import annotations

import argparse
import json
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import DataError, ModelFileError, ParameterError
from ..detection import (
    DEFAULT_WINDOW,
    RESTARTS,
    DecisionRule,
    DetectionResult,
    calibrate_for_training,
    check_rule_fits,
    detect,
    rule_class,
    rule_from_config,
    rule_from_dict,
    rule_kinds,
    sample_time_warning,
)
from ..model import load_model
from ..report import dumps
from ._common import (
    add_data_options,
    check_output_path,
    info,
    load_record,
    positive_float,
    positive_int,
)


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
            JSON from the Python API (e.g. the paper's sigmoid classifier)."""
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
              valvewatch detect model.json plant.csv --plot plant-detect.png"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("model", metavar="MODEL", help="model file written by 'valvewatch train'")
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
        default="one-class",
        help="decision rule: the one of this kind stored in the model, or for a rule made "
        "from a threshold (threshold) the one given by --threshold (default: one-class, the "
        "threshold stored in the model)",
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
    p.add_argument("--force", action="store_true", help="replace the --plot file if it exists")
    add_data_options(
        p,
        output=True,
        dt_help="sample time, s, when the file has no time column",
    )
    p.set_defaults(func=run)


def _read_rule_file(path: str) -> DecisionRule:
    p = Path(path)
    if not p.is_file():
        raise DataError(f"{path}: no such rule file")
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"{path}: not a JSON rule description ({exc})") from exc
    if isinstance(d, dict) and "rule" not in d and isinstance(d.get("detector"), dict):
        d = d["detector"]
    try:
        return rule_from_dict(d)
    except ModelFileError as exc:
        raise ModelFileError(f"{path}: {exc}") from exc


def _choose_rule(args: argparse.Namespace, model: Any) -> tuple[DecisionRule, int, str, str]:
    """The rule, window, restart mode, and a one-line description of where they came from."""
    stored = getattr(model, "detector_", None)
    window = args.window or DEFAULT_WINDOW
    restart = args.restart or "segment"
    if args.rule_file:
        rule = _read_rule_file(args.rule_file)
        try:
            check_rule_fits(rule, model, window)
        except ParameterError as exc:
            raise ParameterError(f"--rule-file {args.rule_file}: {exc}") from exc
        return rule, window, restart, f"{rule.kind} rule from {args.rule_file}"
    cls = rule_class(args.rule)
    if args.threshold is not None:
        if not cls.from_threshold_alone:
            takes = [k for k in rule_kinds() if rule_class(k).from_threshold_alone]
            raise ParameterError(f"--threshold applies to --rule {' or '.join(takes)} only")
        rule = cls.from_threshold(args.threshold)
        what = "residual energy" if args.rule == "threshold" else f"{args.rule} score"
        return rule, window, restart, f"{what} above {args.threshold:g}"
    if not isinstance(stored, dict) or stored.get("rule") != args.rule:
        if cls.from_threshold_alone:
            what = "a residual energy" if args.rule == "threshold" else "a threshold on its score"
            raise ParameterError(f"--rule {args.rule} needs --threshold E ({what})")
        raise ModelFileError(
            f"{args.model}: the model has no calibrated {args.rule} rule; re-run "
            "'valvewatch train' (it calibrates a one-class rule on held-out healthy data) or "
            "use --rule threshold --threshold E"
        )
    try:
        rule, cal_window, restart = rule_from_config(
            stored, window=args.window, restart=args.restart
        )
    except ModelFileError as exc:
        raise ModelFileError(f"{args.model}: {exc}") from exc
    except ParameterError as exc:  # another window than calibrated: say it with the options
        cal = int(stored.get("window", DEFAULT_WINDOW))
        raise ParameterError(
            f"--window {args.window}: the model's {args.rule} threshold was calibrated on "
            f"{cal}-sample windows and holds only for them; use --window {cal}, or --rule "
            "threshold --threshold E for another window"
        ) from exc
    far = stored.get("false_alarm_rate")
    n = stored.get("calibration_windows")
    text = (
        f"one-class: residual energy above {rule.threshold_:.4g}, calibrated to "
        f"{100 * float(far):g} % false alarms on {n} healthy windows"
        if far is not None
        else f"{rule.kind} rule stored in the model"
    )
    return rule, cal_window, restart, text


def _report(args: argparse.Namespace, rec: Any, res: DetectionResult, rule_text: str) -> str:
    t = rec.time_s
    lines = [
        f"{args.data}: {rec.n_samples} samples at {rec.dt:g} s, {len(rec.segments)} segment"
        f"{'s' if len(rec.segments) != 1 else ''}; model {args.model}",
        f"rule: {rule_text}",
        f"windows of {res.window} samples, step {res.step}, predictor started at every "
        f"{res.restart}",
        "",
        f"{'window':>6} {'start s':>9} {'end s':>9} {'E_u':>9} {'E_y':>9} {'E_r':>10} "
        f"{'score':>10}  verdict",
    ]
    e = res.energies
    for i in range(res.n_windows):
        a, b = int(e.start[i]), int(e.end[i])
        lines.append(
            f"{i + 1:>6} {t[a]:>9.1f} {t[b - 1] + rec.dt:>9.1f} {e.input[i]:>9.3f} "
            f"{e.output[i]:>9.3f} {e.residual[i]:>10.4g} {res.score[i]:>10.4g}  "
            f"{'FAULTY' if res.faulty[i] else 'normal'}"
        )
    s = res.summary()
    n, k = s["windows"], s["faulty"]
    if n == 0:
        lines.append(f"no window of {res.window} samples fits in any segment of the record")
    else:
        first = f"; first faulty window starts at {t[s['first_faulty_start']]:.1f} s" if k else ""
        lines.append("")
        lines.append(f"summary: {k} of {n} windows faulty ({100 * k / n:.0f} %){first}")
    if s["segments_too_short"]:
        lines.append(
            f"note: {len(s['segments_too_short'])} segment(s) shorter than a window were not scored"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    plot = None
    if args.plot is not None:
        if Path(args.plot).suffix.lower() != ".png":
            raise DataError(f"{args.plot}: --plot writes a PNG; give a name ending in .png")
        plot = check_output_path(args.plot, force=args.force, inputs=(args.model, args.data))
    model = load_model(args.model)
    rule, window, restart, rule_text = _choose_rule(args, model)
    rec = load_record(args, args.data, model=model, model_path=args.model)  # its data mapping
    y = rec.require_output()
    warning = sample_time_warning(getattr(model, "detector_", None) or {}, rec.dt)
    if warning is not None:
        info(args, f"warning: {warning}")
    info(args, f"detecting on {args.data} with {rule_text}")
    res = detect(
        model,
        rec.u,
        y,
        rule,
        window=window,
        step=args.step,
        segments=rec.segments,
        restart=restart,
    )
    if args.json:
        out = res.to_dict()
        assert rec.time_s is not None
        out["summary"].update(
            {
                "model": args.model,
                "data": args.data,
                "dt": rec.dt,
                "first_faulty_time_s": (
                    float(rec.time_s[out["summary"]["first_faulty_start"]])
                    if out["summary"]["first_faulty_start"] is not None
                    else None
                ),
                "rule_description": res.rule,
            }
        )
        print(dumps(out))
    else:
        print(_report(args, rec, res, rule_text))
    if plot is not None:
        from ..report import plot_residual_trace  # matplotlib only when a figure is asked for

        assert rec.time_s is not None
        plot_residual_trace(
            res, y, plot, dt=rec.dt, t0=float(rec.time_s[0]), title=Path(args.data).name
        )
        info(args, f"wrote {plot}")
    return 1 if args.fail_on_fault and bool(np.any(res.faulty)) else 0


def calibrate_for_train(args: argparse.Namespace, model: Any, validation: Any) -> str:
    """Calibrate the one-class rule of a freshly trained model on its held-out healthy record.

    Called by ``valvewatch train``: stores the rule in ``model.detector_`` (so that
    ``detect`` uses it) and returns the lines for the user
    (:func:`valvewatch.detection.calibrate_for_training` does the work). When the record
    is too short for the asked false-alarm rate, the model is saved without a rule and the
    line says why.
    """
    cal = calibrate_for_training(
        model,
        validation.u,
        validation.require_output(),
        dt=float(validation.dt),
        segments=validation.segments,
        false_alarm_rate=float(getattr(args, "false_alarm_rate", 0.01)),
        window=int(getattr(args, "window", None) or DEFAULT_WINDOW),
    )
    model.detector_ = cal.config
    if cal.rule is None:
        return f"detector: not calibrated: {cal.reason}"
    c = cal.rule.calibration_
    assert c is not None
    rate = 100 * cal.false_alarm_rate
    text = (
        f"detector: one-class rule, residual energy over {cal.window}-sample windows above "
        f"{c.threshold:.4g}, calibrated to {rate:g} % false alarms on {c.n} sliding "
        f"windows of {cal.samples} held-out healthy samples"
    )
    if cal.short_record:
        text += (
            f"\n  note: the held-out data hold only {cal.independent_windows} separate "
            f"windows, so the false-alarm rate on fresh data may be well above {rate:g} %; "
            f"give a longer healthy record with --validation (at least "
            f"{cal.recommended_samples} samples)"
        )
    else:
        lo, hi = c.far_interval
        text += f" (rate of this threshold {100 * lo:.2f}-{100 * hi:.2f} % with 95 % probability)"
    return text
