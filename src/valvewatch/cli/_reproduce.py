"""``valvewatch reproduce``: the paper's Table 1, Figs. 3 and 5, and the small-fault study."""

from __future__ import annotations

import argparse
import logging
import textwrap
from pathlib import Path
from typing import Any

from .. import report
from .._errors import ParameterError
from .._limits import check_sample_count, check_trials
from .._words import plural
from ..detection import STATISTICS, Predictor
from ..diagnosis import diagnosis_trials, kind_confusion, kind_table
from ..evaluation import (
    PaperSetup,
    fig3_data,
    fig5_data,
    small_faults,
    table1,
    train_paper_predictor,
)
from ..model import load_model
from ..report import dumps, write_json
from ._common import (
    VWArgumentParser,
    check_output_path,
    even_int,
    info,
    nonneg_int,
    open_fraction,
    positive_int,
)
from ._output import progress
from ._tables import SETUP_TEXT, format_diagnosis_trials, format_small_faults, format_table1


def _warmup(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--warmup",
        type=nonneg_int,
        default=50,
        metavar="N",
        help="samples of operation before each trial, not scored, so the stem starts where "
        "operation left it (default: 50; 0 starts it exactly at its first demand)",
    )


def _common(p: argparse.ArgumentParser, *, out_help: str) -> None:
    p.add_argument(
        "--seed",
        type=nonneg_int,
        default=0,
        metavar="N",
        help="seed of the training data, the trials and every random choice (default: 0)",
    )
    p.add_argument(
        "--model",
        default=None,
        metavar="MODEL",
        help="use this trained model file instead of training the predictor on "
        "simulated healthy data",
    )
    p.add_argument("--out", default=None, metavar="FILE", help=out_help)
    p.add_argument(
        "--save-model",
        default=None,
        metavar="MODEL",
        help="also write the predictor trained for --seed to MODEL (the network that "
        "'valvewatch demo --seed' trains; reuse it with --model)",
    )
    p.add_argument("--force", action="store_true", help="replace FILE (and MODEL) if it exists")


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's Table 1, Fig. 3 and Fig. 5, the small-fault study and "
        "the diagnosis trials",
        description=textwrap.dedent(
            f"""\
            Reproduce the paper's results on {SETUP_TEXT}. Unless --model is given,
            the predictor is first trained on 3000 samples of healthy band-limited
            random data (and validated on 3000 more), seeded by --seed."""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    what = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", parser_class=VWArgumentParser)
    what.required = True

    t = what.add_parser(
        "table1",
        help="success rates of fault detection, as the paper's Table 1",
        description=textwrap.dedent(
            """\
            The paper's Table 1 protocol: for each fault (friction 5 % -> 10 %, -5 kPa
            and -8 kPa input pressure offsets) N scored trials, half on the normal and
            half on the faulty valve, each a 160-sample band-limited random input. The
            paper's classifier of sigmoid neurons on (E_u, E_y, E_r) and the common
            threshold are trained per fault on separate labelled trials; the one-class
            rule is calibrated on separate healthy trials only. Prints fault, trials,
            success rate with its 95 % Wilson interval for each rule, and the paper's
            numbers (100 %, 99 %, 100 %)."""
        ),
        epilog="example:\n  valvewatch reproduce table1 --trials 1000 --seed 1 --json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _common(t, out_help="also write the JSON result to FILE")
    t.add_argument(
        "--trials",
        type=even_int,
        default=100,
        metavar="N",
        help="scored trials per fault, half normal and half faulty (default: 100, the paper's)",
    )
    t.add_argument(
        "--train-trials",
        type=even_int,
        default=200,
        metavar="N",
        help="separate labelled trials per fault for the classifier (default: 200)",
    )
    t.add_argument(
        "--calibration-windows",
        type=positive_int,
        default=5000,
        metavar="N",
        help="healthy trials the one-class rule is calibrated on (default: 5000)",
    )
    t.add_argument(
        "--false-alarm-rate",
        type=open_fraction,
        default=0.001,
        metavar="A",
        help="false-alarm rate of the one-class rule (default: 0.001; at 0.01 a balanced "
        "success rate cannot exceed about 99.5 %%)",
    )
    t.add_argument(
        "--statistic",
        choices=STATISTICS,
        default="residual",
        help="statistic of the one-class rule (default: residual energy)",
    )
    _warmup(t)
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(func=run_table1)

    s = what.add_parser(
        "small-faults",
        help="detection of faults smaller than the paper's by the one-class rule",
        description=textwrap.dedent(
            """\
            Detection rates of friction 5 % -> 6 %, -1 kPa and -2 kPa input offsets by
            the one-class rule (residual-energy threshold calibrated on healthy trials
            only) at a chosen false-alarm rate (default 1 %), each on N faulty 160-sample
            trials, and the false-alarm rate measured on fresh healthy trials, all with
            95 % Wilson intervals."""
        ),
        epilog="example:\n  valvewatch reproduce small-faults --trials 2000 --json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _common(s, out_help="also write the JSON result to FILE")
    s.add_argument(
        "--trials",
        type=positive_int,
        default=1000,
        metavar="N",
        help="faulty trials per fault (default: 1000)",
    )
    s.add_argument(
        "--healthy-windows",
        type=positive_int,
        default=10000,
        metavar="N",
        help="fresh healthy trials for the false-alarm check (default: 10000)",
    )
    s.add_argument(
        "--calibration-windows",
        type=positive_int,
        default=10000,
        metavar="N",
        help="healthy trials the rule is calibrated on (default: 10000)",
    )
    s.add_argument(
        "--false-alarm-rate",
        type=open_fraction,
        default=0.01,
        metavar="A",
        help="false-alarm rate the rule is calibrated to (default: 0.01)",
    )
    s.add_argument(
        "--confidence",
        type=open_fraction,
        default=0.95,
        metavar="C",
        help="the rate holds with this probability for the calibration set used (default: 0.95)",
    )
    s.add_argument(
        "--marginal",
        action="store_true",
        help="calibrate the classic conformal way instead: the rate holds on average over "
        "calibration sets (a lower threshold)",
    )
    s.add_argument(
        "--statistic",
        choices=STATISTICS,
        default="residual",
        help="statistic of the one-class rule (default: residual energy)",
    )
    _warmup(s)
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=run_small_faults)

    f3 = what.add_parser(
        "fig3",
        help="PNG of the signal energies of random signals, normal vs friction 10 %%",
        description="The paper's Fig. 3: energies (E_u, E_y, E_r) of random 160-sample "
        "signals of the normal valve and of the valve with friction increased from 5 % to "
        "10 %, as a 3-D scatter and two projections.",
    )
    _common(f3, out_help="PNG file to write (default: fig3.png)")
    f3.add_argument(
        "--signals",
        type=even_int,
        default=60,
        metavar="N",
        help="random signals, half normal, half faulty (default: 60)",
    )
    _warmup(f3)
    f3.set_defaults(func=run_fig3)

    f5 = what.add_parser(
        "fig5",
        help="PNG of the prediction against the valve output on random validation data",
        description="The paper's Fig. 5: free-run prediction of the trained network against "
        "the valve output on a fresh band-limited random validation record.",
    )
    _common(f5, out_help="PNG file to write (default: fig5.png)")
    f5.add_argument(
        "--samples",
        type=positive_int,
        default=600,
        metavar="N",
        help="samples of the validation record (default: 600, 60 s)",
    )
    f5.set_defaults(func=run_fig5)

    dg = what.add_parser(
        "diagnosis",
        help="isolation and size estimation of the diagnosis on simulated faults",
        description=textwrap.dedent(
            """\
            Fault isolation and size estimation, measured on fresh simulated records of
            the paper's valve and four others (other stroke times, time constants,
            friction and noise). Per valve and trial the healthy valve is identified on
            a fresh 3000-sample record, then one fresh record of every fault case is
            diagnosed: friction raised to twice and to 1.5 times the valve's own (the
            paper's 5 -> 10 %% and 5 -> 7.5 %%), input offsets of -8, -5, -2.5 and +5
            kPa, the stroke time raised by half (2 -> 3 s), a sensor bias of +2 %% of
            stroke, and beyond the headline list the time constant raised by half, a
            sensor gain of 0.95 and no fault. Prints the rates per valve, the isolation
            rate and size error (median and 90th percentile, in the fault's unit) per
            fault kind, and the confusion matrix. See 'valvewatch docs diagnosis'."""
        ),
        epilog="example:\n  valvewatch reproduce diagnosis --trials 10 --seed 0 --json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    dg.add_argument(
        "--trials",
        type=positive_int,
        default=5,
        metavar="N",
        help="trials per valve, each of every fault case (default: 5; 20 took 16 min on a busy "
        "2-core machine)",
    )
    dg.add_argument(
        "--seed", type=nonneg_int, default=0, metavar="N", help="random seed (default: 0)"
    )
    dg.add_argument(
        "--segment",
        type=positive_int,
        default=800,
        metavar="N",
        help="samples diagnosed per faulty record (default: 800, five 160-sample windows)",
    )
    dg.add_argument(
        "--protocol",
        choices=("onset", "throughout", "ramp"),
        default="onset",
        help="onset: the valve is healthy at first and the fault begins in the first window, "
        "its onset fitted, as detect diagnoses a flagged run; throughout: the fault acts "
        "from the first sample (an input offset and a sensor bias are then the same model); "
        "ramp: each fault grows linearly over the record (friction x2, offsets -5 and +5 kPa, "
        "stroke time x1.5, sensor bias +2 %%), diagnosed as by onset (default: onset)",
    )
    dg.add_argument("--out", default=None, metavar="FILE", help="also write the JSON to FILE")
    dg.add_argument("--force", action="store_true", help="replace FILE if it exists")
    dg.add_argument("--json", action="store_true", help="print one JSON object")
    dg.set_defaults(func=run_diagnosis)


def get_predictor(args: argparse.Namespace) -> tuple[Predictor, dict[str, Any]]:
    """The model of ``--model``, or the paper's predictor trained with ``--seed``."""
    if args.model:
        if args.save_model:
            raise ParameterError(
                "--save-model: only a predictor trained here can be saved; with --model "
                f"{args.model} it is already in a file"
            )
        m = load_model(args.model)
        fr = m.fit_result_
        return m, {
            "model": args.model,
            "n_sigmoids": getattr(m, "n_sigmoids_", None),
            "validation_nrmse": None if fr is None else fr.validation_nrmse,
        }
    target = None
    if args.save_model:
        if args.out and Path(args.out).resolve() == Path(args.save_model).resolve():
            raise ParameterError(f"--save-model {args.save_model}: is also --out; give two names")
        target = check_output_path(args.save_model, force=args.force, inputs=(args.out or "",))
    model, pinfo = train_paper_predictor(
        PaperSetup(), seed=args.seed, progress=lambda t: progress(args, t)
    )
    if target is not None:
        model.save(target)  # type: ignore[attr-defined]
        info(args, f"wrote {target}")
    return model, pinfo


def _json_out(args: argparse.Namespace) -> Path | None:
    """The --out file, checked before any work: never the --model file, --force to replace."""
    if not args.out:
        return None
    return check_output_path(args.out, force=args.force, inputs=(args.model or "",))


def _write_json(args: argparse.Namespace, out: Path | None, obj: dict[str, Any]) -> None:
    if out is not None:
        write_json(obj, out)
        info(args, f"wrote {out}")


def _check_counts(args: argparse.Namespace, *options: str) -> None:
    """Refuse, before any work, trial counts whose trials would not fit in memory."""
    per_trial = PaperSetup(warmup=getattr(args, "warmup", 50)).trial_samples
    for opt in options:
        check_trials(getattr(args, opt), per_trial, "--" + opt.replace("_", "-"))


def run_table1(args: argparse.Namespace) -> int:
    _check_counts(args, "trials", "train_trials", "calibration_windows")
    out = _json_out(args)
    model, pinfo = get_predictor(args)
    res = table1(
        model,
        setup=PaperSetup(warmup=args.warmup),
        trials=args.trials,
        train_trials=args.train_trials,
        calibration_windows=args.calibration_windows,
        false_alarm_rate=args.false_alarm_rate,
        statistic=args.statistic,
        seed=args.seed,
        predictor_info=pinfo,
        progress=lambda t: progress(args, t),
    )
    d = res.to_dict()
    _write_json(args, out, d)
    print(dumps(d) if args.json else format_table1(res))
    return 0


def run_small_faults(args: argparse.Namespace) -> int:
    _check_counts(args, "trials", "calibration_windows", "healthy_windows")
    out = _json_out(args)
    model, pinfo = get_predictor(args)
    res = small_faults(
        model,
        setup=PaperSetup(warmup=args.warmup),
        trials=args.trials,
        calibration_windows=args.calibration_windows,
        healthy_windows=args.healthy_windows,
        false_alarm_rate=args.false_alarm_rate,
        statistic=args.statistic,
        confidence=None if args.marginal else args.confidence,
        seed=args.seed,
        predictor_info=pinfo,
        progress=lambda t: progress(args, t),
    )
    d = res.to_dict()
    _write_json(args, out, d)
    print(dumps(d) if args.json else format_small_faults(res))
    return 0


def _png(args: argparse.Namespace, default: str) -> Path:
    path = args.out or default
    if Path(path).suffix.lower() != ".png":
        raise ParameterError(f"--out {path}: the figure file must end in .png")
    return check_output_path(path, force=args.force, inputs=(args.model or "",))


def run_fig3(args: argparse.Namespace) -> int:
    _check_counts(args, "signals")
    out = _png(args, "fig3.png")
    model, _ = get_predictor(args)
    data = fig3_data(
        model, setup=PaperSetup(warmup=args.warmup), signals=args.signals, seed=args.seed
    )
    report.plot_fig3(data, out)
    rn, rf = data.normal.residual, data.faulty.residual
    print(
        f"wrote {out}: energies of {args.signals} random signals, normal vs {data.label}; "
        f"residual energy normal {rn.min():.3g}..{rn.max():.3g}, "
        f"faulty {rf.min():.3g}..{rf.max():.3g}"
    )
    return 0


def run_fig5(args: argparse.Namespace) -> int:
    check_sample_count(args.samples, "--samples")
    out = _png(args, "fig5.png")
    model, _ = get_predictor(args)
    data = fig5_data(model, samples=args.samples, seed=args.seed)
    report.plot_fig5(data, out)
    print(
        f"wrote {out}: {args.samples} validation samples, free-run NRMSE {data.nrmse:.4f}, "
        f"fit {data.fit_percent:.1f} %"
    )
    return 0


def run_diagnosis(args: argparse.Namespace) -> int:
    n_cases = 5 if args.protocol == "ramp" else 11
    check_trials(args.trials * n_cases, 3000 + args.segment + 100, "--trials")
    out = None if not args.out else check_output_path(args.out, force=args.force, inputs=())
    if args.segment < 20:
        raise ParameterError(f"--segment {args.segment}: at least 20 samples are diagnosed")
    info(
        args,
        f"diagnosing {plural(args.trials, 'trial')} of {n_cases} cases on each of 5 valves ...",
    )
    # each identification's and diagnosis's own log line is a detail (shown with -v)
    log = logging.getLogger("valvewatch.diagnosis")
    level = log.level
    if not getattr(args, "verbose", False):
        log.setLevel(logging.WARNING)
    try:
        res = diagnosis_trials(
            trials=args.trials,
            segment=args.segment,
            onset=args.protocol in ("onset", "ramp"),
            ramp=args.protocol == "ramp",
            rng=args.seed,
            progress=lambda t: progress(args, t),
        )
    finally:
        log.setLevel(level)
    d = {
        **res.to_dict(),
        "protocol": args.protocol,
        "kinds": kind_table(res),
        "kinds_issue": kind_table(res, issue_only=True),
        "confusion": kind_confusion(res),
    }
    _write_json(args, out, d)
    print(dumps(d) if args.json else format_diagnosis_trials(res, args.protocol))
    return 0
