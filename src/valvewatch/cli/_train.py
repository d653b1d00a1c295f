"""``valvewatch train``: learn the healthy valve from a record and write a model file."""

from __future__ import annotations

import argparse
import sys
import textwrap
from pathlib import Path
from typing import Any

from .._errors import DataError, ParameterError
from ..data import Dataset, ExtraSignals
from ..detection import DEFAULT_WINDOW, ToleranceThreshold, calibrate_for_training
from ..evaluation import check_fit
from ..model import ORDER_CANDIDATES, SELECTIONS, NarxPredictor
from ._common import (
    add_data_options,
    check_output_path,
    info,
    load_record,
    mapping_of,
    nonneg_int,
    open_fraction,
    positive_int,
    read_options,
)
from ._extra_inputs import add_extra_input_options, extra_mapping, extra_pieces, training_extra
from ._tables import format_curve, format_orders
from ._train_records import (
    check_data,
    join_records,
    minimum_of,
    names_of,
    pieces_of,
    split_record,
    with_output,
)

__all__ = ["add_parser", "fit_from_args", "run", "split_record"]

VAL_FRACTION = 0.25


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


#: Fewer training samples than this get a warning (the paper trains on 3000).
MIN_TRAIN_SAMPLES = 1000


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
                  --output-range 0,100 --end 1800 --na 1 --nb 4 --nk 0"""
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
        default="auto",
        metavar="N|auto",
        help="number of sigmoid units, or auto: chosen by cross-validation (default: auto)",
    )
    m.add_argument(
        "--sigmoid-grid",
        type=grid_arg,
        default=(0, 2, 4, 6, 8, 10, 12),
        metavar="N,N,...",
        help="sizes tried by the cross-validation (default: 0,2,4,6,8,10,12)",
    )
    m.add_argument(
        "--na",
        type=order_arg(1),
        default="auto",
        metavar="N|auto",
        help="lagged outputs (default: auto, see below)",
    )
    m.add_argument(
        "--nb",
        type=order_arg(1),
        default="auto",
        metavar="N|auto",
        help="lagged inputs (default: auto)",
    )
    m.add_argument(
        "--nk",
        type=order_arg(0),
        default="auto",
        metavar="N|auto",
        help="input delay, samples (1: u[k-1] drives y[k]; default: auto)",
    )
    m.add_argument(
        "--n-du",
        type=order_arg(0),
        default="auto",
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
        default="detection",
        help="how the final fits are ranked: detection: by the 99th percentile of the "
        "validation residual's window energies (what the one-class threshold is set from), "
        "with 8 more starts at the largest size; nrmse: by validation NRMSE "
        "(default: detection)",
    )
    m.add_argument(
        "--starts",
        type=positive_int,
        default=3,
        metavar="N",
        help="initialisations of the final fit; the best on validation is kept (default: 3)",
    )
    m.add_argument(
        "--average",
        type=positive_int,
        default=8,
        metavar="K",
        help="average the free-run predictions of up to K of the final fits of the chosen "
        "size; a fit joins only if the average then scores at least as well by --selection "
        "(default: 8; 1: the single best fit)",
    )
    m.add_argument(
        "--seed", type=nonneg_int, default=0, metavar="N", help="random seed (default: 0)"
    )
    d = p.add_argument_group("detection")
    d.add_argument(
        "--false-alarm-rate",
        type=open_fraction,
        default=0.01,
        metavar="A",
        help="false-alarm rate of the one-class detector, calibrated on the held-out "
        "validation windows and stored in the model for 'detect' (default: 0.01)",
    )
    d.add_argument(
        "--calibration",
        choices=("tolerance", "conformal"),
        default="tolerance",
        help="tolerance: threshold from a model of the held-out residual and of the model's "
        "error on new inputs, whose rate holds from a short record; conformal: order "
        "statistic of sliding held-out windows, which needs hours of healthy data "
        "(default: tolerance)",
    )
    d.add_argument(
        "--references",
        type=nonneg_int,
        default=4,
        metavar="N",
        help="with --calibration tolerance: N networks refitted from other random starts "
        "and, for N >= 2, N on the training data less one of N blocks; their disagreement with the "
        "model on new inputs estimates its error there (default: 4; 0: the residual "
        "model alone)",
    )
    add_data_options(p, output=True)
    add_extra_input_options(p, train=True)
    p.set_defaults(func=run)


def _records(
    args: argparse.Namespace, minimum: Any, min_len: int
) -> tuple[Dataset, Dataset, list[str], list[str] | None]:
    """The training and validation records (validation held out unless given)."""
    files = names_of(args.data)
    vfiles = None if args.validation is None else names_of(args.validation)
    names = ", ".join(files)
    ds = join_records([with_output(load_record(args, f)) for f in files])
    if vfiles is not None:
        train = ds
        val = join_records([with_output(load_record(args, f)) for f in vfiles])
        how = f"validation record {', '.join(vfiles)}"
    else:
        if ds.n_samples < minimum.total(args.val_fraction):
            raise DataError(
                f"{names}: too few samples to train on: {ds.n_samples} samples; "
                f"{minimum.describe(args.val_fraction)}; give a longer record or a separate "
                "--validation FILE"
            )
        train, val = split_record(ds, args.val_fraction, min_len)
        how = f"last {100 * args.val_fraction:g} % of {names} held out for validation"
    check_data(args, train, val, minimum, min_len)
    info(
        args,
        f"training on {train.n_samples} samples of {names} ({train.dt:g} s, "
        f"{len(train.segments)} segment(s)), {how} ({val.n_samples} samples)",
    )
    if train.n_samples < MIN_TRAIN_SAMPLES:
        print(
            f"warning: only {train.n_samples} training samples; a record that moves the valve "
            f"across its range many times (at least {MIN_TRAIN_SAMPLES} samples) gives a "
            "predictor worth trusting",
            file=sys.stderr,
        )
    return train, val, files, vfiles


def fit_from_args(args: argparse.Namespace) -> tuple[NarxPredictor, Dataset, Dataset]:
    """Read the data, hold out validation, fit the predictor; the model is not saved.

    Returns
    -------
    (model, train, validation)
        The fitted :class:`NarxPredictor`, the training record and the
        validation record (held out from DATA or read from --validation), both
        normalised datasets whose ``segments`` were used.
    """
    return fit_with_extra(args)[:3]


def fit_with_extra(
    args: argparse.Namespace,
) -> tuple[NarxPredictor, Dataset, Dataset, tuple[ExtraSignals, ExtraSignals] | None]:
    """:func:`fit_from_args`, and the extra inputs of the two records (None without)."""
    model = NarxPredictor(
        na=args.na, nb=args.nb, n_sigmoids=args.sigmoids, nk=args.nk, n_du=args.n_du,
        extra_nb=args.extra_input_lags, sigmoid_grid=args.sigmoid_grid, n_starts=args.starts,
        n_average=args.average, selection=args.selection, rng=args.seed,
        progress=lambda line: info(args, "  " + line),
    )  # fmt: skip
    minimum, min_len = minimum_of(args)
    train, val, files, vfiles = _records(args, minimum, min_len)
    us, ys = pieces_of(train, min_len)
    uv, yv = pieces_of(val, min_len)
    ext = training_extra(args, train, val)
    if ext is None:
        model.fit(us, ys, uv, yv)
    else:
        et, ev = extra_pieces(train, ext[0], min_len), extra_pieces(val, ext[1], min_len)
        model.fit(us, ys, uv, yv, extra=et, extra_val=ev)
    assert model.fit_result_ is not None  # set by fit
    o = model.orders_
    # Later refits (the detector's reference networks) use the orders chosen here.
    model.set_params(na=o.na, nb=o.nb, nk=o.nk, n_du=o.n_du)
    model.fit_result_ = model.fit_result_.with_notes(
        data=files[0] if len(files) == 1 else files,
        validation_data=None if vfiles is None else vfiles[0] if len(vfiles) == 1 else vfiles,
        input_column=train.input_name,
        output_column=train.output_name,
        input_map=train.input_map.to_dict(),
        output_map=train.output_map.to_dict(),
        dt=float(train.dt),
        false_alarm_rate=float(args.false_alarm_rate),
    )
    names = ", ".join(files)
    model.data_mapping_ = mapping_of(
        train,
        read_options(args),
        names,
        val,
        ", ".join(vfiles) if vfiles is not None else f"{names} (held out)",
        extra=() if ext is None else extra_mapping(ext[0]),
    )
    return model, train, val, ext


def _calibrate(
    args: argparse.Namespace, model: Any, validation: Dataset, train: Any, extra: Any = None
) -> str:
    """Calibrate the detector that 'detect' uses; store it in the model; say what it is.

    :func:`valvewatch.detection.calibrate_for_training` does the work. When the held-out
    record is too short for the asked rate, the model is saved without a rule and the line
    says why.
    """
    pieces = None
    if train is not None:
        yt = train.require_output()
        keep = [(a, b) for a, b in train.segments if b - a > 2]
        pieces = ([train.u[a:b] for a, b in keep], [yt[a:b] for a, b in keep])
    # The reference networks are refits from other random starts; each is one network
    # ranked among --starts fits of its size (no extra starts, no average), as before the
    # detection-minded pool, which would multiply their cost by about four.
    kept = {k: model.get_params()[k] for k in ("selection_starts", "n_average")}
    model.set_params(selection_starts=0, n_average=1)
    try:
        cal = _run_calibration(args, model, validation, pieces, extra)
    finally:
        model.set_params(**kept)
    model.detector_ = cal.config
    return _describe(args, cal)


def _run_calibration(
    args: argparse.Namespace, model: Any, validation: Dataset, pieces: Any, extra: Any
) -> Any:
    return calibrate_for_training(
        model,
        validation.u,
        validation.require_output(),
        dt=float(validation.dt),
        segments=validation.segments,
        false_alarm_rate=float(args.false_alarm_rate),
        window=int(getattr(args, "window", None) or DEFAULT_WINDOW),
        method=args.calibration,
        train=pieces,
        references=int(args.references),
        rng=int(args.seed),
        progress=lambda line: info(args, line),
        extra=extra,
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
    model, train, val, ext = fit_with_extra(args)
    ev = None if ext is None else ext[1].values
    detector_text = _calibrate(args, model, val, None if ext else train, ev)
    fit = check_fit(
        model, val.u, val.require_output(), [(a, b) for a, b in val.segments if b - a > 1], extra=ev
    )
    assert model.fit_result_ is not None  # set by fit
    model.fit_result_ = model.fit_result_.with_notes(
        data_check={
            "validation_free_run_fit_pct": fit.fit_pct,
            "validation_residual_ratio": fit.residual_ratio,
            "warning": fit.warning,
        }
    )
    model.save(out)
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
            for n, (b, k) in zip(ext[0].names if ext else (), model.orders_.extra, strict=False)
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
    print(f"wrote {out}")
    if fit.warning is not None:  # loud: on stderr even with --quiet, after everything else
        print(f"WARNING: {', '.join(names_of(args.data))}: {fit.warning}", file=sys.stderr)
    return 0
