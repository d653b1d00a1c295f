"""``valvewatch train``: learn the healthy valve from a record and write a model file."""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path
from typing import Any

from .._errors import ParameterError
from ..detection import ToleranceThreshold
from ..model import ORDER_CANDIDATES, SELECTIONS
from ..pipeline import TrainedFiles, TrainingSettings, train_valve_files
from ._common import (
    add_data_options,
    check_output_path,
    nonneg_int,
    open_fraction,
    positive_int,
    read_options,
)
from ._extra_inputs import add_extra_input_options
from ._output import progress
from ._tables import format_curve, format_orders
from ._train_bank import add_bank_options, run_bank

__all__ = ["add_parser", "fit_from_args", "run", "settings_of"]

#: Every training flag's default is the setting's (the manifest's empty cells take the same).
_DEFAULT = TrainingSettings()
VAL_FRACTION = _DEFAULT.val_fraction


def order_arg(low: int) -> Any:
    """An argparse type: a whole number >= ``low`` or 'auto'."""

    def parse(text: str) -> int | str:
        if text == "auto":
            return text
        try:
            v = int(text)
        except ValueError:
            v = low - 1
        if v < low:
            raise argparse.ArgumentTypeError(
                f"expected a whole number >= {low} or 'auto', got {text!r}"
            )
        return v

    return parse


def sigmoids_arg(text: str) -> int | str:
    if text == "auto":
        return text
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a whole number >= 0 or 'auto', got {text!r}"
        ) from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0 or 'auto', got {text!r}")
    return v


def grid_arg(text: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected N,N,... (whole numbers), got {text!r}"
        ) from None
    if not vals or any(v < 0 for v in vals):
        raise argparse.ArgumentTypeError(f"expected N,N,... (whole numbers >= 0), got {text!r}")
    return vals


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "train",
        help="learn a healthy valve from a record and write a model file",
        description=textwrap.dedent(
            f"""\
            Identify the paper's neural predictor of a healthy valve from DATA: the
            analysis step ranks basis families (linear, polynomial, sinusoid,
            Gaussian, wavelet, sigmoid) by their share of the output; the synthesis
            network (one linear neuron plus N sigmoid units on lagged inputs and
            lagged outputs) is trained by Levenberg-Marquardt on the free-run output
            error, with N chosen by cross-validation and the orders (--na, --nb, --nk,
            --n-du) not given chosen by a search. DATA may be several files of the same
            valve, each its own segment. Without --validation the last
            {100 * VAL_FRACTION:g} %% of DATA (--val-fraction) is held out for validation
            and not trained on. Prints the analysis table, the order search, the
            cross-validation curve, the chosen N and the validation fit; writes the model
            as JSON."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch simulate --out healthy.csv --seed 1 --noise-std 0.002
              valvewatch train healthy.csv --out valve.json
              valvewatch train plant.csv --out plant.json --input-col LC74_20CV_pct \\
                  --output-col LC74_20X_pct --time-col t_s --input-range 0,100 \\
                  --output-range 0,100 --end 1800 --na 1 --nb 4 --nk 0
              valvewatch train damadics.csv --out bank.json --time-col t_s \\
                  --residual X=CV --residual F=X,P1,P2   (a bank: one residual per output)"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "data",
        metavar="DATA",
        nargs="+",
        help="healthy record(s) (CSV, Parquet or MATLAB); several files are recordings of "
        "the same valve, each its own segment (no recurrence runs from one into the next)",
    )
    p.add_argument("--out", required=True, metavar="MODEL", help="model file to write (.json)")
    p.add_argument("--force", action="store_true", help="replace MODEL if it exists")
    p.add_argument(
        "--validation",
        default=None,
        metavar="FILE",
        nargs="+",
        help="separate healthy record(s) for validation (same layout options as DATA; "
        "several files are separate segments)",
    )
    p.add_argument(
        "--val-fraction",
        type=open_fraction,
        default=VAL_FRACTION,
        metavar="F",
        help=f"without --validation: fraction at the end of DATA held out (default: "
        f"{VAL_FRACTION:g})",
    )
    m = p.add_argument_group("model")
    m.add_argument(
        "--sigmoids",
        type=sigmoids_arg,
        default=_DEFAULT.sigmoids,
        metavar="N|auto",
        help="number of sigmoid units, or auto: chosen by cross-validation (default: auto)",
    )
    m.add_argument(
        "--sigmoid-grid",
        type=grid_arg,
        default=_DEFAULT.sigmoid_grid,
        metavar="N,N,...",
        help="sizes tried by the cross-validation (default: 0,2,4,6,8,10,12)",
    )
    m.add_argument(
        "--na",
        type=order_arg(1),
        default=_DEFAULT.na,
        metavar="N|auto",
        help="lagged outputs (default: auto, see below)",
    )
    m.add_argument(
        "--nb",
        type=order_arg(1),
        default=_DEFAULT.nb,
        metavar="N|auto",
        help="lagged inputs (default: auto)",
    )
    m.add_argument(
        "--nk",
        type=order_arg(0),
        default=_DEFAULT.nk,
        metavar="N|auto",
        help="input delay, samples (1: u[k-1] drives y[k]; default: auto)",
    )
    m.add_argument(
        "--n-du",
        type=order_arg(0),
        default=_DEFAULT.n_du,
        metavar="N|auto",
        help="lagged input increments u[k-nk-j] - u[k-nk-j-1] among the regressors "
        "(default: auto). Every order left auto is chosen from "
        + ", ".join(f"{k} {'/'.join(map(str, v))}" for k, v in ORDER_CANDIDATES.items())
        + " by the free-run validation NRMSE of a cheap fit of each combination "
        "(4 sigmoid units, one start, 30 steps); the chosen orders are then fitted in full",
    )
    m.add_argument(
        "--selection",
        choices=SELECTIONS,
        default=_DEFAULT.selection,
        help="how the final fits are ranked: detection: by the 99th percentile of the "
        "validation residual's window energies (what the one-class threshold is set from), "
        "with 8 more starts at the largest size; nrmse: by validation NRMSE "
        "(default: detection)",
    )
    m.add_argument(
        "--starts",
        type=positive_int,
        default=_DEFAULT.starts,
        metavar="N",
        help="initialisations of the final fit; the best on validation is kept (default: 3)",
    )
    m.add_argument(
        "--average",
        type=positive_int,
        default=_DEFAULT.average,
        metavar="K",
        help="average the free-run predictions of up to K of the final fits of the chosen "
        "size; a fit joins only if the average then scores at least as well by --selection "
        "(default: 8; 1: the single best fit)",
    )
    m.add_argument(
        "--seed",
        type=nonneg_int,
        default=_DEFAULT.seed,
        metavar="N",
        help="random seed (default: 0)",
    )
    d = p.add_argument_group("detection")
    d.add_argument(
        "--false-alarm-rate",
        type=open_fraction,
        default=_DEFAULT.false_alarm_rate,
        metavar="A",
        help="false-alarm rate of the one-class detector, calibrated on the held-out "
        "validation windows and stored in the model for 'detect' (default: 0.01)",
    )
    d.add_argument(
        "--calibration",
        choices=("tolerance", "conformal"),
        default=_DEFAULT.calibration,
        help="tolerance: threshold from a model of the held-out residual and of the model's "
        "error on new inputs, whose rate holds from a short record; conformal: order "
        "statistic of sliding held-out windows, which needs hours of healthy data "
        "(default: tolerance)",
    )
    d.add_argument(
        "--references",
        type=nonneg_int,
        default=_DEFAULT.references,
        metavar="N",
        help="with --calibration tolerance: N networks refitted from other random starts "
        "and, for N >= 2, N on the training data less one of N blocks; their disagreement with the "
        "model on new inputs estimates its error there (default: 4; 0: the residual "
        "model alone)",
    )
    add_data_options(p, output=True)
    add_extra_input_options(p, train=True)
    add_bank_options(p)
    p.set_defaults(func=run)


def settings_of(args: argparse.Namespace) -> TrainingSettings:
    """The training options of the command line."""
    ranges = getattr(args, "extra_input_range", None)
    if ranges and not getattr(args, "extra_input_col", None):
        raise ParameterError("--extra-input-range is given without --extra-input-col")
    return TrainingSettings.from_values(vars(args))


def _progress(args: argparse.Namespace) -> Any:
    """The library's progress lines on stderr; a warning is printed even with --quiet."""

    def say(line: str) -> None:
        if line.startswith("warning: "):
            print(line, file=sys.stderr, flush=True)
        else:
            progress(args, line)

    return say


def _validation(args: argparse.Namespace) -> list[str] | None:
    return None if args.validation is None else list(args.validation)


def fit_from_args(args: argparse.Namespace) -> TrainedFiles:
    """Read the data, hold out validation, train the valve's model; the model is not saved.

    The whole of it is :func:`valvewatch.pipeline.train_valve_files`, as for
    ``fleet train``.
    """
    return train_valve_files(
        list(args.data),
        read_options(args),
        settings_of(args),
        validation=_validation(args),
        progress=_progress(args),
    )


def _describe(args: argparse.Namespace, cal: Any) -> str:
    if cal.rule is None:
        return f"detector: not calibrated: {cal.reason}"
    rate = 100 * cal.false_alarm_rate
    head = f"residual energy over {cal.window}-sample windows above {cal.rule.threshold_:.4g}"
    if isinstance(cal.rule, ToleranceThreshold):
        d = cal.rule.details_
        how = (
            f"the order statistic of {d['held_out_windows']} held-out windows"
            if cal.rule.method_ == "empirical"
            else f"a model of the residual of {d['held_out_samples']} held-out samples "
            f"(variance bound at {100 * cal.rule.confidence:g} % confidence) and "
            + (
                f"of the model error on new inputs from {cal.references} reference fits"
                if cal.references
                else "no reference fits (none are made for extra inputs)"
            )
        )
        return (
            f"detector: tolerance rule, {head}, for {rate:g} % false alarms on fresh "
            f"healthy data, from {how}"
        )
    c = cal.rule.calibration_
    assert c is not None
    text = (
        f"detector: one-class rule, {head}, calibrated to {rate:g} % false alarms on {c.n} "
        f"sliding windows of {cal.samples} held-out healthy samples"
    )
    if cal.short_record:
        return text + (
            f"\n  note: the held-out data hold only {cal.independent_windows} separate "
            f"windows, so the false-alarm rate on fresh data may be well above {rate:g} %; "
            f"give a longer healthy record with --validation (at least "
            f"{cal.recommended_samples} samples)"
        )
    lo, hi = c.far_interval
    return text + f" (rate of this threshold {100 * lo:.2f}-{100 * hi:.2f} % with 95 % probability)"


def run(args: argparse.Namespace) -> int:
    inputs = [*args.data, *(args.validation or [])]
    out = check_output_path(args.out, force=args.force, inputs=tuple(inputs))
    if Path(args.out).suffix.lower() != ".json":
        raise ParameterError(f"--out {args.out}: the model file must end in .json")
    if getattr(args, "residual", None):
        return run_bank(args, out, settings_of(args), _validation(args), _progress(args))
    if getattr(args, "column_range", None):
        raise ParameterError("--column-range is given without --residual")
    trained = fit_from_args(args).trained
    model, fit = trained.predictor, trained.fit_check
    detector_text = _describe(args, trained.calibration)
    trained.model.save(out)
    tr = model.fit_result_
    assert tr is not None  # set by fit
    if model.analysis_ is not None:
        print("analysis (share of the output by basis family):")
        print(model.analysis_.format())
    if tr.order_search:
        print(format_orders(tr.order_search, model.orders_))
    print("cross-validation (free-run NRMSE = rms(y - yhat) / std(y)):")
    print(format_curve(model.cv_curve_, model.n_sigmoids_))
    print(
        f"chosen N = {model.n_sigmoids_} sigmoid units "
        f"({model.n_params_} parameters, orders na={model.orders_.na} nb={model.orders_.nb} "
        f"nk={model.orders_.nk} n_du={model.orders_.n_du}"
        + "".join(
            f"; {n}: nb={b} nk={k}"
            for n, (b, k) in zip(
                trained.extra[0].names if trained.extra else (), model.orders_.extra, strict=False
            )
        )
        + ")"
        + (f"; the prediction is the average of {tr.n_members} fits" if tr.n_members > 1 else "")
    )
    print(
        f"validation: free-run fit {tr.validation_fit_pct:.2f} % "
        f"(NRMSE {tr.validation_nrmse:.5f}), training NRMSE {tr.train_nrmse:.5f}; "
        f"trained in {tr.seconds.total:.2f} s"
    )
    if not tr.stable:
        print(
            "warning: no initialisation passed the stability check (the free-run model may "
            "diverge or oscillate on inputs unlike the training data); try more --starts, "
            "other orders (--na, --nb, --nk) or a longer, more varied training record"
        )
    print(detector_text)
    if trained.physical is not None:
        print(f"healthy valve (physical model): {trained.physical_note}")
    else:
        print(f"healthy valve (physical model): none stored: {trained.physical_note}")
    if trained.routine_report is not None:
        print("what the training record can show (routine-data verdicts stored):")
        print(textwrap.indent(trained.routine_report.describe(), "  "))
    print(f"wrote {out}")
    if fit.warning is not None:  # loud: on stderr even with --quiet, after everything else
        print(f"WARNING: {', '.join(args.data)}: {fit.warning}", file=sys.stderr)
    return 0
