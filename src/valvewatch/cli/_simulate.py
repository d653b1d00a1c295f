"""``valvewatch simulate``: the paper's valve driven by a random input or a file's input."""

from __future__ import annotations

import argparse
import textwrap

import numpy as np
import pandas as pd

from .. import excitation
from .._errors import ParameterError
from .._limits import check_sample_count
from ..data import DEFAULT_INPUT, DEFAULT_OUTPUT, DEFAULT_TIME, write_table
from ..valve import PAPER_MODEL, FaultSpec, ValveParams, fault_kinds, parse_fault, simulate
from ._common import (
    add_data_options,
    check_output_path,
    finite_float,
    fraction,
    info,
    load_record,
    nonneg_float,
    nonneg_int,
    positive_float,
    positive_int,
)
from ._loop_simulate import add_loop_options, run_loop

EXCITATIONS = excitation.EXCITATIONS


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the paper's pneumatic valve and write a data file",
        description=textwrap.dedent(
            """\
            Simulate the stem position of a pneumatic control valve (the paper's
            first-principles model: velocity-limited stroke, first-order motion for
            small changes, no motion inside the Coulomb friction band), driven by
            band-limited uniform noise over 20..100 kPa or by the input column of a
            file, optionally with a fault. Writes time_s, pressure_kpa and position
            (fraction of stroke) to a CSV or Parquet file."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch simulate --out healthy.csv --samples 3000 --seed 1
              valvewatch simulate --out sticky.csv --friction 0.10 --seed 2
              valvewatch simulate --out worn.csv --fault friction:0.10:1000:500
              valvewatch simulate --out drift.csv --pressure-offset-kpa -5 \\
                  --fault-start 1000 --fault-ramp 500
              valvewatch simulate --out replay.csv --input plant.csv \\
                  --input-col "CV %%" --input-range 0,100"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", required=True, metavar="FILE", help="output file (.csv or .parquet)")
    p.add_argument("--force", action="store_true", help="replace FILE if it exists")
    p.add_argument(
        "--samples",
        type=positive_int,
        default=3000,
        metavar="N",
        help="number of samples (default: 3000; ignored with --input)",
    )
    p.add_argument(
        "--seed",
        type=nonneg_int,
        default=0,
        metavar="N",
        help="random seed of the input signal and the noise (default: 0)",
    )
    v = p.add_argument_group("valve (the paper's Appendix A model)")
    v.add_argument(
        "--stroke-time",
        type=positive_float,
        default=2.0,
        metavar="S",
        help="full-stroke time under velocity-limited motion, s (default: 2)",
    )
    v.add_argument(
        "--time-constant",
        type=positive_float,
        default=1.0,
        metavar="S",
        help="time constant of small movements, s (default: 1)",
    )
    v.add_argument(
        "--friction",
        type=fraction,
        default=0.05,
        metavar="F",
        help="Coulomb friction as a fraction of stroke (default: 0.05)",
    )
    f = p.add_argument_group("fault injection")
    f.add_argument(
        "--fault",
        action="append",
        type=_fault_arg,
        default=[],
        metavar="KIND:SIZE[:START[:RAMP]]",
        help="inject a fault, START and RAMP in samples (default 0: from the start, abrupt); "
        "repeat for several. KIND: "
        + "; ".join(
            f"{'/'.join((k.name, *k.aliases))}: {k.summary}".replace("%", "%%")
            for k in fault_kinds(PAPER_MODEL)
        ),
    )
    f.add_argument(
        "--pressure-offset-kpa",
        type=finite_float,
        default=0.0,
        metavar="P",
        help="offset added to the actuator pressure, kPa (e.g. -5)",
    )
    f.add_argument(
        "--fault-friction",
        type=fraction,
        default=None,
        metavar="F",
        help="friction the valve changes to when the fault starts (e.g. 0.10)",
    )
    f.add_argument(
        "--fault-start",
        type=nonneg_int,
        default=0,
        metavar="N",
        help="sample at which --pressure-offset-kpa and --fault-friction start (default: 0)",
    )
    f.add_argument(
        "--fault-ramp",
        type=nonneg_int,
        default=0,
        metavar="N",
        help="samples over which they grow to full size (default: 0, abrupt)",
    )
    m = p.add_argument_group("measurement")
    m.add_argument(
        "--noise-std",
        type=nonneg_float,
        default=0.0,
        metavar="SIGMA",
        help="Gaussian noise on the measured position, fraction of stroke (default: 0)",
    )
    m.add_argument(
        "--adc-bits",
        type=positive_int,
        default=None,
        metavar="B",
        help="quantise the measured position to B bits",
    )
    e = p.add_argument_group("input signal")
    e.add_argument(
        "--input",
        default=None,
        metavar="FILE",
        help="drive the valve with this file's input column instead of noise",
    )
    e.add_argument(
        "--excitation",
        choices=EXCITATIONS,
        default="band-limited",
        help="random input: levels held for random times (band-limited, the "
        "paper's), low-pass filtered noise, or a multilevel sequence",
    )
    e.add_argument(
        "--min-hold",
        type=positive_int,
        default=5,
        metavar="N",
        help="shortest hold of a level, samples (default: 5)",
    )
    e.add_argument(
        "--max-hold",
        type=positive_int,
        default=30,
        metavar="N",
        help="longest hold of a level, samples (default: 30)",
    )
    add_data_options(
        p,
        output=False,
        dt_help="sample time in seconds (default: 0.1, or the input file's)",
    )
    add_loop_options(p)
    p.set_defaults(func=run)


def _fault_arg(text: str) -> FaultSpec:
    try:
        return parse_fault(text, model=PAPER_MODEL)
    except ParameterError as exc:  # said for the option: "expected KIND:SIZE..., got ..."
        text = str(exc) if exc.parameter != "text" else f"expected {exc.expected}, got {exc.shown}"
        raise argparse.ArgumentTypeError(text) from None


def _input_signal(args: argparse.Namespace, rng: np.random.Generator) -> np.ndarray:
    if args.min_hold > args.max_hold:
        raise ParameterError(
            f"--min-hold ({args.min_hold}) must not exceed --max-hold ({args.max_hold})"
        )
    return excitation.excitation_signal(
        args.excitation, args.samples, min_hold=args.min_hold, max_hold=args.max_hold, rng=rng
    )


def _faults(args: argparse.Namespace) -> list[FaultSpec]:
    faults = list(args.fault)
    if args.pressure_offset_kpa != 0.0:
        faults.append(
            FaultSpec(
                "pressure_offset", args.pressure_offset_kpa, args.fault_start, args.fault_ramp
            )
        )
    if args.fault_friction is not None:
        faults.append(FaultSpec("friction", args.fault_friction, args.fault_start, args.fault_ramp))
    kinds = [f.kind for f in faults]
    for kind in dict.fromkeys(k for k in kinds if kinds.count(k) > 1):
        raise ParameterError(
            f"more than one {kind} fault: give each kind once (--fault, --pressure-offset-kpa "
            "and --fault-friction add to the same list)"
        )
    return faults


def run(args: argparse.Namespace) -> int:
    if args.loop:
        return run_loop(args, _faults(args))
    if args.input is None:
        check_sample_count(args.samples, "--samples")
    out = check_output_path(args.out, force=args.force, inputs=(args.input or "",))
    params = ValveParams(
        stroke_time_s=args.stroke_time, time_constant_s=args.time_constant, friction=args.friction
    )
    rng = np.random.default_rng(args.seed)
    if args.input is not None:
        rec = load_record(args, args.input, require_output=False)
        u, dt = rec.u, rec.dt
        source = f"input column '{rec.input_name}' of {args.input}"
    else:
        dt = 0.1 if args.dt is None else args.dt
        u = _input_signal(args, rng)
        source = f"{args.excitation} uniform noise, seed {args.seed}"
    faults = _faults(args)
    y = simulate(
        u, params, dt=dt, faults=faults, noise_std=args.noise_std, adc_bits=args.adc_bits, rng=rng
    )
    pressure = params.input_low_kpa + u * params.input_span_kpa
    frame = pd.DataFrame(
        {DEFAULT_TIME: np.arange(u.size) * dt, DEFAULT_INPUT: pressure, DEFAULT_OUTPUT: y}
    )
    write_table(frame, out)
    moving = np.abs(np.diff(y)) > max(1e-9, 3 * args.noise_std)
    fault_text = ", ".join(f.describe(params) for f in faults) or "none injected"
    healthy = ValveParams()
    if not faults and params.friction != healthy.friction:
        # the README's sticky record: a valve built with more friction than the paper's
        fault_text += (
            f" (its friction {100 * params.friction:g} % is the valve's own, against "
            f"{100 * healthy.friction:g} % of the paper's healthy valve)"
        )
    info(
        args,
        f"valve: Ts {params.stroke_time_s:g} s, Tc {params.time_constant_s:g} s, "
        f"friction {100 * params.friction:g} %; fault: {fault_text}",
    )
    print(
        f"wrote {out}: {u.size} samples at {dt:g} s ({u.size * dt:g} s) from {source}\n"
        f"  pressure {pressure.min():.1f}..{pressure.max():.1f} kPa, "
        f"position {y.min():.3f}..{y.max():.3f} of stroke, "
        f"moving in {100 * moving.mean():.0f} % of samples, "
        f"mean |demand - position| {np.mean(np.abs(u - y)):.3f}"
    )
    return 0
