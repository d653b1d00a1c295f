"""``valvewatch simulate --loop``: the options of the closed-loop simulation, and its run.

``simulate`` adds these options with :func:`add_loop_options` and hands its run to
:func:`run_loop` when ``--loop`` is given; the simulation itself is
:func:`valvewatch.closedloop.simulate_loop`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .._errors import ParameterError
from .._limits import check_sample_count
from ..closedloop import (
    LOOP_TYPES,
    Actuator,
    Historian,
    LoadDisturbance,
    ManualStretches,
    PIDController,
    Process,
    SetpointSchedule,
    damadics_valve,
    paper_valve,
    process_preset,
    simulate_loop,
    stiction_valve,
    tuned_pi,
)
from ..data import write_table
from ..valve import FaultSpec, ValveParams
from ._common import (
    check_output_path,
    finite_float,
    fraction,
    info,
    nonneg_float,
    positive_float,
    value_range,
)

VALVES = ("paper", "damadics", "choudhury", "he")


def _pair(text: str, what: str) -> tuple[float, float]:
    parts = text.split(":")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return finite_float(parts[0]), finite_float(parts[1])


def _time_size(text: str) -> tuple[float, float]:
    return _pair(text, "TIME_S:SIZE")


def _amp_period(text: str) -> tuple[float, float]:
    a, p = _pair(text, "AMPLITUDE:PERIOD_S")
    if a < 0 or p <= 0:
        raise argparse.ArgumentTypeError(f"expected AMPLITUDE >= 0 and PERIOD_S > 0, got {text!r}")
    return a, p


def _stretch(text: str) -> tuple[float, float]:
    a, b = _pair(text, "START_S:STOP_S")
    if not 0 <= a < b:
        raise argparse.ArgumentTypeError(f"expected 0 <= START_S < STOP_S, got {text!r}")
    return a, b


def _integral_time(text: str) -> float:
    if text.strip().lower() in ("inf", "none", "off"):
        return math.inf
    return positive_float(text)


def _loop_types() -> str:
    return "; ".join(f"{k}: {v[0]}" for k, v in LOOP_TYPES.items())


def add_loop_options(p: argparse.ArgumentParser) -> None:
    """The ``--loop`` option group of ``simulate``."""
    g = p.add_argument_group(
        "closed loop (--loop): the valve inside a PI(D) control loop, recorded as a historian "
        "does; columns time_s, sp, pv, op (controller output, %), pressure_kpa, position "
        "(and mode, 1 auto / 0 manual, when the loop is in manual at times). --dt is the "
        "controller's scan and simulation step (default 0.1 s); --fault START and RAMP "
        "count those steps; --noise-std is the position transmitter's noise"
    )
    add = g.add_argument
    add("--loop", action="store_true", help="simulate the valve inside a control loop")
    add(
        "--duration",
        type=positive_float,
        default=3600.0,
        metavar="S",
        help="length of the record, s (default: 3600)",
    )
    add(
        "--valve",
        choices=VALVES,
        default="paper",
        help="the valve: the paper's (default; --friction, --stroke-time, --time-constant "
        "and --fault apply), the DAMADICS actuator, or Choudhury's or He's data-driven "
        "stiction model (--stiction-size, --slip-jump)",
    )
    add(
        "--stiction-size",
        type=nonneg_float,
        default=4.0,
        metavar="S",
        help="stiction models: deadband plus stickband, %% of span (default: 4)",
    )
    add(
        "--slip-jump",
        type=nonneg_float,
        default=2.0,
        metavar="J",
        help="stiction models: the jump when the valve breaks free, %% of span (default: 2)",
    )
    add(
        "--actuator",
        choices=("A1", "A2", "A3"),
        default="A3",
        help="which DAMADICS actuator (default: A3)",
    )
    _add_process_options(add)
    _add_schedule_options(add)
    _add_historian_options(add)


def _add_process_options(add: Any) -> None:
    add(
        "--loop-type",
        choices=tuple(LOOP_TYPES),
        default="fopdt",
        help="the process (default: fopdt). " + _loop_types().replace("%", "%%"),
    )
    add(
        "--process-gain",
        type=finite_float,
        default=None,
        metavar="K",
        help="process gain, %% of PV per %% of valve travel (integrating: per second)",
    )
    add(
        "--process-time-constant",
        type=nonneg_float,
        default=None,
        metavar="S",
        help="process time constant, s",
    )
    add("--dead-time", type=nonneg_float, default=None, metavar="S", help="dead time, s")
    add(
        "--kc",
        type=positive_float,
        default=None,
        metavar="KC",
        help="controller gain, %% output per %% PV (default: tuned for the process)",
    )
    add(
        "--ti",
        type=_integral_time,
        default=None,
        metavar="S",
        help="integral time, s ('inf' for none; default: tuned for the process)",
    )
    add("--td", type=nonneg_float, default=0.0, metavar="S", help="derivative time, s")
    add(
        "--action",
        choices=("reverse", "direct"),
        default=None,
        help="controller action (default: reverse for a process that rises when the valve opens)",
    )
    add(
        "--tuning-speed",
        type=positive_float,
        default=1.0,
        metavar="X",
        help="with the default tuning: 1 robust, 2 or more aggressive (default: 1)",
    )


def _add_schedule_options(add: Any) -> None:
    add(
        "--setpoint-every",
        type=value_range,
        default=(120.0, 300.0),
        metavar="MIN,MAX",
        help="a setpoint step after a random MIN..MAX s (default: 120,300)",
    )
    add("--no-setpoint-steps", action="store_true", help="hold the setpoint constant")
    add(
        "--setpoint-range",
        type=value_range,
        default=(30.0, 70.0),
        metavar="LO,HI",
        help="the steps' levels are drawn from LO..HI %% (default: 30,70)",
    )
    add(
        "--setpoint-start",
        type=finite_float,
        default=50.0,
        metavar="SP",
        help="setpoint at the start, %% (default: 50)",
    )
    add(
        "--setpoint-ramp",
        type=nonneg_float,
        default=0.0,
        metavar="S",
        help="reach each new setpoint by a ramp of S seconds (default: 0, a step)",
    )
    add(
        "--load-walk",
        type=nonneg_float,
        default=0.0,
        metavar="STD",
        help="load disturbance: a random walk, %% of valve travel per sqrt(s) (default: 0)",
    )
    add(
        "--load-bound",
        type=value_range,
        default=(-10.0, 10.0),
        metavar="LO,HI",
        help="the random walk stays within LO..HI %% (default: -10,10)",
    )
    add(
        "--load-step",
        type=_time_size,
        action="append",
        default=[],
        metavar="T:SIZE",
        help="a load step of SIZE %% at T s (repeat for several)",
    )
    add(
        "--oscillation",
        type=_amp_period,
        default=None,
        metavar="AMP:PERIOD",
        help="an outside oscillating disturbance: amplitude %%, period s",
    )
    add(
        "--manual",
        type=_stretch,
        action="append",
        default=[],
        metavar="START:STOP",
        help="the loop in manual (output held) from START to STOP s (repeat for several)",
    )


def _add_historian_options(add: Any) -> None:
    add(
        "--pv-noise",
        type=nonneg_float,
        default=0.0,
        metavar="SIGMA",
        help="noise of the PV transmitter, %% (the controller sees it; default: 0)",
    )
    add(
        "--record-every",
        type=positive_float,
        default=None,
        metavar="S",
        help="the historian records every S seconds (a multiple of --dt; default: --dt)",
    )
    add(
        "--record-mode",
        choices=("hold", "mean"),
        default="hold",
        help="the historian keeps the value at each sample (hold) or the interval's mean",
    )
    add(
        "--quantum",
        type=fraction,
        default=0.0,
        metavar="Q",
        help="the recorded position is quantised to Q of stroke (0.001 = 0.1 %%)",
    )
    add(
        "--spikes",
        type=fraction,
        default=0.0,
        metavar="FRACTION",
        help="spikes on this fraction of the recorded positions (0.01 = 1 %%)",
    )
    add(
        "--spike-size",
        type=value_range,
        default=(0.02, 0.10),
        metavar="LO,HI",
        help="a spike's size, fraction of stroke (default: 0.02,0.10)",
    )
    add(
        "--frozen-per-hour",
        type=nonneg_float,
        default=0.0,
        metavar="N",
        help="frozen stretches of the recorded position per hour (a stale tag)",
    )
    add(
        "--frozen-s",
        type=positive_float,
        default=30.0,
        metavar="S",
        help="duration of a frozen stretch, s (default: 30)",
    )


def _process(args: argparse.Namespace) -> Process:
    proc = process_preset(args.loop_type)
    changes: dict[str, Any] = {}
    for opt, name in (("process_gain", "gain"), ("process_time_constant", "time_constant_s"),
                      ("dead_time", "dead_time_s")):  # fmt: skip
        if getattr(args, opt) is not None:
            changes[name] = getattr(args, opt)
    return replace(proc, **changes)


def _controller(args: argparse.Namespace, proc: Process) -> PIDController:
    ctrl = tuned_pi(proc, speed=args.tuning_speed)
    changes: dict[str, Any] = {"derivative_time_s": args.td}
    if args.kc is not None:
        changes["gain"] = args.kc
    if args.ti is not None:
        changes["integral_time_s"] = args.ti
    if args.action is not None:
        changes["action"] = args.action
    return replace(ctrl, **changes)


def _valve(args: argparse.Namespace, faults: Sequence[FaultSpec]) -> Actuator:
    if args.valve != "paper" and faults:
        raise ParameterError(
            "--fault, --pressure-offset-kpa and --fault-friction are faults "
            f"of the paper's valve; they do not apply with --valve {args.valve}"
        )
    if args.valve == "damadics":
        return damadics_valve(args.actuator)
    if args.valve in ("choudhury", "he"):
        return stiction_valve(args.valve, size_pct=args.stiction_size,
                              slip_jump_pct=args.slip_jump)  # fmt: skip
    params = ValveParams(
        stroke_time_s=args.stroke_time, time_constant_s=args.time_constant, friction=args.friction
    )
    return paper_valve(params, faults)


def _specs(args: argparse.Namespace) -> dict[str, Any]:
    lo, hi = sorted(args.setpoint_range)
    every = None if args.no_setpoint_steps else tuple(sorted(args.setpoint_every))
    amp, period = args.oscillation or (0.0, 100.0)
    return {
        "setpoint": SetpointSchedule(
            start=args.setpoint_start, interval_s=every, low=lo, high=hi, ramp_s=args.setpoint_ramp
        ),
        "load": LoadDisturbance(
            walk_std=args.load_walk,
            walk_bound=tuple(sorted(args.load_bound)),
            step_times_s=tuple(t for t, _ in sorted(args.load_step)),
            step_sizes=tuple(s for _, s in sorted(args.load_step)),
            oscillation_amplitude=amp,
            oscillation_period_s=period,
        ),
        "manual": ManualStretches(stretches_s=tuple(args.manual)) if args.manual else None,
        "historian": Historian(
            sample_s=args.record_every,
            sampling=args.record_mode,
            position_noise_std=args.noise_std,
            quantum=args.quantum,
            spike_fraction=args.spikes,
            spike_size=tuple(sorted(args.spike_size)),
            frozen_per_hour=args.frozen_per_hour,
            frozen_s=args.frozen_s,
        ),
    }


def run_loop(args: argparse.Namespace, faults: Sequence[FaultSpec]) -> int:
    """Simulate the loop the options describe and write its record."""
    if args.input is not None:
        raise ParameterError("--input drives the valve open loop; it cannot be given with --loop")
    if args.adc_bits is not None:
        raise ParameterError("--adc-bits is not used with --loop; give --quantum (of stroke)")
    dt = 0.1 if args.dt is None else args.dt
    check_sample_count(args.duration / dt, "--duration", "simulation steps")
    every = args.record_every
    if every is not None and (round(every / dt) < 1 or abs(round(every / dt) * dt - every) > 1e-9):
        raise ParameterError(f"--record-every ({every:g} s) must be a whole multiple of --dt "
                             f"({dt:g} s), the simulation step")  # fmt: skip
    out = check_output_path(args.out, force=args.force)
    proc = _process(args)
    ctrl = _controller(args, proc)
    valve = _valve(args, faults)
    rec = simulate_loop(args.duration, dt=dt, valve=valve, process=proc, controller=ctrl,
                        pv_noise_std=args.pv_noise, rng=args.seed, **_specs(args))  # fmt: skip
    write_table(rec.to_frame(), out)
    s = rec.settings
    info(args, f"valve: {s['valve']}\nprocess: {s['process']}\ncontroller: {s['controller']}\n"
               f"historian: {s['historian']}")  # fmt: skip
    err = rec.trace.pv - rec.trace.sp
    moving = np.abs(np.diff(rec.trace.position)) > 1e-9
    print(
        f"wrote {out}: {rec.n_samples} samples at {rec.dt:g} s ({rec.n_samples * rec.dt:g} s) "
        f"of a {args.loop_type} loop, seed {args.seed}\n"
        f"  setpoint {rec.sp.min():.1f}..{rec.sp.max():.1f} %, output {rec.op.min():.1f}.."
        f"{rec.op.max():.1f} %, position {rec.position.min():.3f}..{rec.position.max():.3f} "
        f"of stroke, moving in {100 * moving.mean():.0f} % of steps, "
        f"rms control error {np.sqrt(np.mean(err**2)):.2f} %"
    )
    return 0
