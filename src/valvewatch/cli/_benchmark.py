"""``valvewatch benchmark damadics``: the DAMADICS Step I scenarios and their indices."""

from __future__ import annotations

import argparse
import os
import textwrap
from typing import Any

from .. import report
from ..evaluation.damadics import (
    DEFAULT_FALSE_ALARM_RATE,
    DEFAULT_HOLD_S,
    DEFAULT_WINDOW_S,
    STEP1_SCENARIOS,
    DamadicsBenchmarkResult,
    benchmark_damadics,
    find_scenario,
    scenario_trace,
)
from ..report import dumps
from ._common import (
    UsageError,
    VWArgumentParser,
    check_output_path,
    info,
    nonneg_int,
    open_fraction,
    positive_int,
)

_ACTUATORS = ("A1", "A2", "A3")


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "benchmark",
        help="run valvewatch's detector on a fault-detection benchmark (DAMADICS)",
        description="Run valvewatch's detector on a published fault-detection benchmark.",
    )
    what = p.add_subparsers(dest="benchmark", metavar="BENCHMARK", parser_class=VWArgumentParser)
    what.required = True
    d = what.add_parser(
        "damadics",
        help=f"the {len(STEP1_SCENARIOS)} DAMADICS Step I scenarios on the simulated actuator, "
        "with the benchmark's indices",
        description=textwrap.dedent(
            f"""\
            The DAMADICS actuator benchmark, Step I: the detector (stem position predicted
            from CV by the neural predictor, flow from position and pressures by a static
            regression, one-class rules on both residuals' energies over
            {DEFAULT_WINDOW_S} s windows, false-alarm rate held overall) is trained on
            healthy simulated data of the actuator, then each of the
            {len(STEP1_SCENARIOS)} scenarios is simulated with DGen's test signals and
            the indices of the Benchmark Definition's Appendix II are computed: detection
            time t_dt (to the last rising edge of the decision, s), false and true
            detection rates r_fd, r_td, detection sensitivity f_sd."""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    d.add_argument(
        "--actuator",
        type=str.upper,
        choices=_ACTUATORS,
        default="A3",
        help="the Lublin actuator simulated (default: A3, DABLib's own)",
    )
    d.add_argument("--json", action="store_true", help="print the result as one JSON object")
    d.add_argument(
        "--seed",
        type=nonneg_int,
        default=0,
        metavar="N",
        help="seed of the healthy data, the predictor and every scenario's noise (default: 0)",
    )
    d.add_argument(
        "--false-alarm-rate",
        type=open_fraction,
        default=DEFAULT_FALSE_ALARM_RATE,
        metavar="A",
        help="fraction of healthy windows in which the decision may fire, both residuals "
        f"together (default: {DEFAULT_FALSE_ALARM_RATE:g})",
    )
    d.add_argument(
        "--hold",
        type=nonneg_int,
        default=DEFAULT_HOLD_S,
        metavar="S",
        help="off-delay: the decision stays faulty this many seconds after the last firing "
        f"(default: {DEFAULT_HOLD_S}; 0: the rules' raw decision)",
    )
    d.add_argument(
        "--plot-scenario",
        default=None,
        metavar="NAME",
        help="instead of the table, draw one scenario (e.g. f16-abrupt-0.5, "
        "f18-incipient-1): fault signal, residuals and decision; needs --out",
    )
    d.add_argument(
        "--isolation",
        action="store_true",
        help="also isolate the faults: a signature classifier trained on simulated faults "
        "of the actuator, the isolation indices t_it, r_fi, r_ti, r_mi, f_si per scenario "
        "and the groups of faults the signals cannot tell apart (see 'valvewatch docs diagnosis')",
    )
    d.add_argument(
        "--physical",
        action="store_true",
        help="with --isolation: also fit each member of a fault group with the simulator "
        "and split the groups where that is measured to isolate (slower)",
    )
    d.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="processes that run the scenarios (default: the cores; the table is the same "
        "for any number)",
    )
    d.add_argument("--out", default=None, metavar="FILE.png", help="the figure's file")
    d.add_argument(
        "--record",
        default=None,
        metavar="FILE.csv",
        help="instead of the benchmark, write a healthy simulated record of the actuator "
        "(DGen's signals at 1 s, noise of --seed; columns t_s, CV, X, F, P1, P2, normalised "
        "0..1) to FILE.csv and stop",
    )
    d.add_argument(
        "--samples",
        type=positive_int,
        default=3000,
        metavar="N",
        help="with --record: samples of the record (default: 3000, 50 min)",
    )
    d.add_argument(
        "--force", action="store_true", help="replace FILE.png (or --record) if it exists"
    )
    d.set_defaults(func=run_damadics)


def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def format_damadics(res: DamadicsBenchmarkResult) -> str:
    """The 44-row table of indices, with a header and the counts."""
    lines = [
        f"DAMADICS Step I on actuator {res.actuator} (simulated), seed {res.seed}, "
        f"false-alarm rate {res.false_alarm_rate:g} per {res.window} s window "
        f"(both residuals), off-delay {res.hold} s",
        f"{'fault':<6}{'mode':<10}{'strength':>9}{'t_dt s':>9}{'r_fd':>7}{'r_td':>7}"
        f"{'f_sd':>7}  {'detected':<9}fired",
    ]
    for r in res.rows:
        s, ix = r.scenario, r.indices
        lines.append(
            f"{s.fault:<6}{s.mode:<10}{s.strength:>9g}{_fmt(ix.t_dt, '.0f'):>9}"
            f"{ix.r_fd:>7.3f}{ix.r_td:>7.3f}{_fmt(ix.f_sd, '.3f'):>7}  "
            f"{'yes' if ix.detected else 'no':<9}{','.join(r.fired) or '-'}"
        )
    hc = res.healthy_control
    if hc is not None:
        first = hc["first_alarm_s"]
        lines.append(
            f"healthy control ({hc['samples']} s, no fault): "
            + (
                "never fires"
                if first is None
                else f"first fires at {first:.0f} s, high {100 * hc['fraction_high']:.1f} % "
                "of the time; a detection later than that is not told apart from the healthy "
                "actuator"
            )
        )
    c = res.counts()
    lines.append(
        f"{c['detected']} of {c['scenarios']} detected; r_fd = 0 in {c['r_fd_zero']} of "
        f"{c['scenarios']}; {res.seconds:.1f} s"
    )
    return "\n".join(lines)


def _write_record(args: argparse.Namespace) -> int:
    """--record FILE: a healthy simulated record of the actuator, DGen's signals at 1 s."""
    import numpy as np

    from .._atomic import atomic_path
    from .._limits import check_sample_count
    from ..evaluation.damadics import dgen_record

    check_sample_count(args.samples, "--samples")
    out = check_output_path(args.record, force=args.force)
    if out.suffix.lower() != ".csv":
        raise UsageError(f"--record {args.record}: the record file must end in .csv")
    r = dgen_record(args.samples, actuator=args.actuator, rng=args.seed)
    cols = np.column_stack([r.time_s, r.cv, r.x, r.flow, r.p1, r.p2])
    with atomic_path(out) as tmp:
        np.savetxt(tmp, cols, delimiter=",", header="t_s,CV,X,F,P1,P2", comments="", fmt="%.7g")
    info(
        args,
        f"wrote {out}: {args.samples} samples at 1 s of the healthy simulated {args.actuator} "
        f"(DGen's signals, noise seed {args.seed}); columns t_s, CV, X, F, P1, P2, normalised "
        "0..1",
    )
    return 0


def run_damadics(args: argparse.Namespace) -> int:
    if args.record is not None:
        return _write_record(args)
    if args.physical and not args.isolation:
        raise UsageError("--physical is for --isolation")
    if args.isolation:
        if args.plot_scenario is not None or args.out is not None:
            raise UsageError("--isolation prints a table; it takes no --plot-scenario or --out")
        from ._damadics_isolation import run_isolation

        return run_isolation(args)
    if args.plot_scenario is not None:
        find_scenario(args.plot_scenario)  # a bad name fails before any work
        if args.out is None:
            raise UsageError("--plot-scenario needs --out FILE.png")
        out = check_output_path(args.out, force=args.force)
        info(args, f"training the detector for {args.actuator} and running {args.plot_scenario}")
        tr = scenario_trace(
            args.plot_scenario,
            actuator=args.actuator,
            seed=args.seed,
            false_alarm_rate=args.false_alarm_rate,
            hold=args.hold,
        )
        report.plot_damadics_scenario(tr, out)
        info(args, f"wrote {out}")
        if args.json:
            d: dict[str, Any] = {"scenario": tr.scenario.label, **tr.indices.to_dict()}
            print(dumps(d))
        return 0
    if args.out is not None:
        raise UsageError("--out is for the figure of --plot-scenario")

    def progress(i: int, n: int, label: str) -> None:
        if label == "training":
            info(args, f"training the detector on healthy simulated {args.actuator} data")
        elif i < n:
            info(args, f"[{i + 1}/{n}] {label}")

    res = benchmark_damadics(
        args.actuator,
        seed=args.seed,
        false_alarm_rate=args.false_alarm_rate,
        progress=progress,
        hold=args.hold,
        workers=args.workers or os.cpu_count() or 1,
    )
    print(dumps(res.to_dict()) if args.json else format_damadics(res))
    return 0
