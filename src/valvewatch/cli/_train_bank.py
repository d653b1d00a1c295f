"""``valvewatch train --residual OUT=IN[,EXTRA...]``: learn a bank of residual predictors.

Each ``--residual`` trains one member with the one training path of ``train`` (the same
orders, sizes, seed and calibration options), predicting column OUT from column IN and
the extra measured inputs EXTRA; its rule is calibrated at the bank's false-alarm rate
divided by the number of members, so that the bank's decision (any residual fires)
holds the rate overall. The bank is written as one bank file
(:class:`~valvewatch.evaluation.ResidualBank`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from .._errors import ParameterError
from ..pipeline import Residual, TrainedFiles, TrainingSettings, train_residual_bank
from ._data_options import GIVEN, read_options

__all__ = ["add_bank_options", "bank_spec", "run_bank"]

#: Options of the one-output path that a bank gives per residual instead.
_PER_RESIDUAL = ("input_col", "output_col", "input_range", "output_range", "input_unit",
                 "output_unit")  # fmt: skip


def residual_arg(text: str) -> tuple[str, tuple[str, ...]]:
    """``OUT=IN[,EXTRA...]`` -> ``(OUT, (IN, EXTRA, ...))``."""
    out, eq, rest = text.partition("=")
    ins = tuple(c.strip() for c in rest.split(","))
    if not eq or not out.strip() or not ins or any(not c for c in ins):
        raise argparse.ArgumentTypeError(
            f"expected OUT=IN[,EXTRA...] (the predicted column, '=', the columns that drive "
            f"it), got {text!r}"
        )
    if out.strip() in ins:
        raise argparse.ArgumentTypeError(f"{text!r}: column {out.strip()!r} cannot drive itself")
    if len(set(ins)) != len(ins):
        raise argparse.ArgumentTypeError(f"{text!r} names an input twice")
    return out.strip(), ins


def column_range_arg(text: str) -> tuple[str, tuple[float, float]]:
    """``COL=LO,HI`` -> ``(COL, (LO, HI))``."""
    from ._args import value_range

    col, eq, rest = text.partition("=")
    if not eq or not col.strip():
        raise argparse.ArgumentTypeError(f"expected COL=LO,HI, got {text!r}")
    return col.strip(), value_range(rest)


def add_bank_options(p: argparse.ArgumentParser) -> None:
    """``--residual`` and ``--column-range`` on the ``train`` parser."""
    g = p.add_argument_group(
        "residual bank (several measured outputs)",
        "With --residual, train learns one predictor per measured output instead of the\n"
        "position alone and writes a bank file for 'detect' and 'model-info'. Every other\n"
        "model and detection option applies to each member; --false-alarm-rate is the\n"
        "bank's overall rate, each member's rule is calibrated at its share (rate / number\n"
        "of residuals), and a window is faulty when any residual fires (Bonferroni).",
    )
    g.add_argument(
        "--residual",
        type=residual_arg,
        action="append",
        default=None,
        metavar="OUT=IN[,EXTRA...]",
        help="one member of the bank: predict column OUT from column IN and the extra "
        "measured inputs EXTRA (e.g. --residual X=CV --residual F=X,P1,P2); repeat for "
        "each residual. Replaces --input-col, --output-col, their ranges and units and "
        "--extra-input-col",
    )
    g.add_argument(
        "--column-range",
        type=column_range_arg,
        action="append",
        default=None,
        metavar="COL=LO,HI",
        help="with --residual: engineering values of column COL mapped to 0 and 1 "
        "(default for every column: 0,1, the normalised readings of DAMADICS records); "
        "repeat per column",
    )


def bank_spec(
    args: argparse.Namespace,
) -> tuple[list[tuple[str, tuple[str, ...]]], dict[str, tuple[float, float]]]:
    """The residuals and column ranges of the command line, checked against the options."""
    residuals = list(args.residual)
    given = set(getattr(args, GIVEN, ())) & set(_PER_RESIDUAL)
    clash = sorted(given) + [
        k for k in ("extra_input_col", "extra_input_range") if getattr(args, k, None)
    ]
    if clash:
        flags = ", ".join("--" + k.replace("_", "-") for k in clash)
        raise ParameterError(
            f"--residual gives each member's columns and ranges; {flags} cannot be given "
            "with it (use --residual OUT=IN[,EXTRA...] and --column-range COL=LO,HI)"
        )
    outs = [o for o, _ in residuals]
    dup = {o for o in outs if outs.count(o) > 1}
    if dup:
        raise ParameterError(f"--residual: the column '{sorted(dup)[0]}' is predicted twice")
    ranges: dict[str, tuple[float, float]] = {}
    used = set(outs) | {c for _, ins in residuals for c in ins}
    for col, r in args.column_range or ():
        if col in ranges:
            raise ParameterError(f"--column-range: the column '{col}' is given twice")
        if col not in used:
            raise ParameterError(f"--column-range: the column '{col}' is in no --residual")
        ranges[col] = r
    return residuals, ranges


def _member_line(r: Residual, t: TrainedFiles) -> str:
    model = t.trained.predictor
    tr = model.fit_result_
    o = model.orders_
    cal = t.trained.calibration
    assert tr is not None and cal.rule is not None  # fitted and calibrated
    return (
        f"  {r.output} from {', '.join(r.inputs)}: orders na={o.na} nb={o.nb} nk={o.nk}, "
        f"{model.n_sigmoids_} sigmoid units; validation free-run fit "
        f"{tr.validation_fit_pct:.2f} %; residual energy over {cal.window}-"
        f"sample windows above {cal.rule.threshold_:.4g}"
    )


def run_bank(
    args: argparse.Namespace,
    out: Path,
    settings: TrainingSettings,
    validation: list[str] | None,
    progress: Callable[[str], None],
) -> int:
    """Train the bank of the command line (:func:`valvewatch.pipeline.train_residual_bank`),
    write the bank file ``out``, print what was learned."""
    residuals, ranges = bank_spec(args)
    done = train_residual_bank(
        list(args.data),
        read_options(args),
        settings,
        [Residual(o, ins) for o, ins in residuals],
        column_ranges=ranges,
        validation=validation,
        progress=progress,
    )
    lines = []
    for r, t in zip(done.residuals, done.members, strict=True):
        lines.append(_member_line(r, t))
        if t.trained.fit_check.warning is not None:
            lines.append(f"  WARNING: {r.output}: {t.trained.fit_check.warning}")
    bank, rate, each = done.bank, done.bank.false_alarm_rate, done.rate_each
    bank.save(out)
    print(f"residual bank of {len(bank.members)} predictors:")
    print("\n".join(lines))
    print(
        f"detector: a window is faulty when any residual fires; each rule is calibrated to "
        f"{100 * each:g} % false alarms ({100 * rate:g} % / {len(bank.members)}), so the bank "
        f"fires on at most {100 * rate:g} % of healthy windows (Bonferroni)"
    )
    print(f"wrote {out}")
    return 0
