"""``valvewatch predict``: run a trained model in free-run beside a record."""

from __future__ import annotations

import argparse
import textwrap

import pandas as pd

from .._errors import ParameterError
from .._words import plural
from ..model import ValveModel
from ..pipeline import predict_record
from ._common import add_data_options, check_output_path, info, load_record
from ._extra_inputs import add_extra_input_options, extra_for_model

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "predict",
        help="predict what the healthy valve would do for a record's input",
        description=textwrap.dedent(
            """\
            Run the model in MODEL in free-run (parallel) mode on the input of DATA:
            it sees the input and its own past predictions, never the measured
            position. Each contiguous segment of DATA starts from its first measured
            positions when DATA has the output column, else from the first input
            (a valve at rest). Writes DATA's columns plus 'predicted', the predicted
            position in the units of the output column. DATA is read with the data
            mapping stored in the model (columns, units, ranges, time column, sample
            time, resampling, extra measured inputs: see 'valvewatch model-info MODEL');
            each option given here overrides its field of the mapping."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch predict valve.json test.csv --out test-pred.csv
              valvewatch predict valve.json test.csv --out one-step.csv --mode one-step"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("model", metavar="MODEL", help="model file written by 'valvewatch train'")
    p.add_argument("data", metavar="DATA", help="record to predict (CSV, Parquet or MATLAB)")
    p.add_argument("--out", required=True, metavar="FILE", help="output file (.csv or .parquet)")
    p.add_argument("--force", action="store_true", help="replace FILE if it exists")
    p.add_argument(
        "--mode",
        choices=("free-run", "one-step"),
        default="free-run",
        help="free-run (default) or one-step-ahead from the measured position",
    )
    add_data_options(p, output=True)
    add_extra_input_options(p)
    p.set_defaults(func=run)


def _old_file_ranges(args: argparse.Namespace, valve: ValveModel) -> None:
    """A model file without a data mapping (an older one): the ranges its notes hold are
    the defaults of --input-range and --output-range."""
    if valve.data_mapping is not None:
        return
    tr = valve.notes
    for opt, key in (("input_range", "input_map"), ("output_range", "output_map")):
        m = tr.get(key)
        if getattr(args, opt, None) is None and isinstance(m, dict) and "low" in m:
            setattr(args, opt, (float(m["low"]), float(m["high"])))


def run(args: argparse.Namespace) -> int:
    out = check_output_path(args.out, force=args.force, inputs=(args.model, args.data))
    valve = ValveModel.load(args.model)
    if valve.is_bank:
        raise ParameterError(
            f"MODEL {args.model}: is a residual bank; predict takes one model file"
        )
    _old_file_ranges(args, valve)
    ds = load_record(
        args,
        args.data,
        require_output=args.mode == "one-step",
        model=valve,
        model_path=args.model,
    )
    ev = extra_for_model(args, valve, ds, args.model)
    res = predict_record(valve, ds, mode=args.mode, extra=ev, name=args.data)
    frame = pd.DataFrame(dict(ds.extra)) if ds.extra else pd.DataFrame({"time_s": ds.time_s})
    if len(frame) != ds.n_samples:  # pragma: no cover - the reader aligns extra with samples
        frame = pd.DataFrame({"time_s": ds.time_s, ds.input_name: ds.input_eng})
    frame["predicted"] = ds.output_map.denormalise(res.predicted)
    from ..data import write_table

    write_table(frame, out)
    info(
        args,
        f"model {args.model}: N = {valve.network.n_sigmoids_} sigmoids, max lag {res.lag}; "
        f"{plural(res.predicted_segments, 'segment')} predicted ({args.mode})",
    )
    msg = f"wrote {out}: {ds.n_samples} samples, column 'predicted' ({ds.output_map.describe()})"
    if res.fit_pct is not None:  # over the predicted samples: not each segment's start
        msg += f"; {args.mode} fit {res.fit_pct:.2f} % against '{ds.output_name}'"
    print(msg)
    return 0
