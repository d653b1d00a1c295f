"""``valvewatch sim-plant``: an OPC UA server publishing simulated valves (needs asyncua)."""

from __future__ import annotations

import argparse
import asyncio
import logging
import textwrap
from pathlib import Path

from .._atomic import atomic_path
from .._errors import ValvewatchError
from .._words import plural
from ..live import PlantFault, PlantSimulator
from ..live.store import to_datetime
from ._args import UsageError
from ._common import info, nonneg_float, nonneg_int, positive_float, positive_int
from ._output import check_output_path


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "sim-plant",
        help="serve simulated valves over OPC UA (a plant to point the monitor at)",
        description=textwrap.dedent(
            """\
            Run an OPC UA server publishing N simulated valves (the paper's valve,
            simulate's defaults) driven by band-limited uniform input, with faults
            scheduled from the command line or a configuration file (--config; write
            a commented one with --example-config FILE). Namespace urn:valvewatch:sim-plant;
            per valve the variables Objects/Plant/<valve>/Input (actuator pressure,
            kPa) and Objects/Plant/<valve>/Position (stem position, %% of stroke),
            node ids ns=<idx>;s=Plant/<valve>/Input and .../Position. Sample k
            carries the source time stamp start + k*dt whatever --speed. Runs
            until Ctrl-C (or --duration simulated seconds).

            fault kinds (--fault VALVE:KIND:SIZE:START_S[:RAMP_S]):
              friction  the Coulomb friction becomes SIZE (fraction of stroke; the
                        valve's own is 0.05), from START_S, growing over RAMP_S
              offset    SIZE kPa added to the actuator pressure (e.g. -5)"""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch sim-plant --endpoint opc.tcp://127.0.0.1:4840 --valves 3
              valvewatch sim-plant --example-config plant-sim.toml   # a commented one
              valvewatch sim-plant --config plant-sim.toml --speed 5 --duration 900
              valvewatch sim-plant --endpoint opc.tcp://127.0.0.1:4840 --valves 20 \\
                  --speed 10 --noise-std 0.002 --fault V002:friction:0.10:60:600 \\
                  --fault V003:offset:-5:60"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--config",
        metavar="FILE",
        default=None,
        help="read the plant ([plant] keys as these options, [[fault]] tables) from a TOML "
        "file; options given here win",
    )
    p.add_argument(
        "--example-config",
        metavar="FILE",
        default=None,
        help="write a commented configuration (three valves, two faults, the plant of "
        "'valvewatch monitor --example-config') to FILE and stop",
    )
    p.add_argument("--force", action="store_true", help="with --example-config: replace FILE")
    p.add_argument(
        "--endpoint",
        metavar="URL",
        help="where to listen: opc.tcp://HOST:PORT (port 0: any free port); required "
        "unless the configuration gives it",
    )
    p.add_argument(
        "--valves",
        type=positive_int,
        metavar="N",
        help="valves V001..; required unless the configuration gives it",
    )
    p.add_argument("--dt", type=positive_float, metavar="S", help="sample time (default: 0.1 s)")
    p.add_argument(
        "--speed",
        type=positive_float,
        metavar="X",
        help="simulated seconds per wall-clock second (default: 1)",
    )
    p.add_argument(
        "--noise-std",
        type=nonneg_float,
        metavar="SIGMA",
        help="Gaussian noise on the measured position, fraction of stroke (default: 0)",
    )
    p.add_argument("--seed", type=nonneg_int, metavar="N", help="random seed (default: 0)")
    p.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="VALVE:KIND:SIZE:START_S[:RAMP_S]",
        help="schedule a fault (repeatable)",
    )
    p.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        metavar="S",
        help="stop after this many simulated seconds (default: run until interrupted); "
        "faster than real time, the plant's clock then starts in the past so that no sample "
        "is stamped ahead of the wall clock",
    )
    p.add_argument(
        "--security",
        default="None",
        metavar="POLICY,MODE",
        help="require OPC UA security: Basic256Sha256 or Aes128_Sha256_RsaOaep, Sign or "
        "SignAndEncrypt (default: None); needs --certificate and --private-key",
    )
    p.add_argument("--certificate", metavar="FILE", help="the server's certificate (.der)")
    p.add_argument("--private-key", metavar="FILE", help="the server's private key (.pem)")
    p.add_argument(
        "--user",
        action="append",
        default=[],
        metavar="NAME:PASSWORD",
        help="a user a session must be (repeatable; anonymous sessions are then refused)",
    )
    p.add_argument(
        "--trust",
        action="append",
        default=[],
        metavar="FILE",
        help="a client certificate to trust (repeatable; default: any client certificate)",
    )
    p.add_argument(
        "--clock-step",
        action="append",
        default=[],
        metavar="VALVE:SIGNAL:AT_S:OFFSET_S",
        help="stamp VALVE's Input or Position sample at AT_S (simulated s) OFFSET_S later "
        "(a hostile clock; repeatable)",
    )
    p.set_defaults(func=run)


def _users(items: list[str]) -> list[tuple[str, str]]:
    out = []
    for item in items:
        name, sep, password = item.partition(":")
        if not sep or not name or not password:
            raise UsageError(f"--user must be NAME:PASSWORD, got {item!r}")
        out.append((name, password))
    return out


def _clock_steps(items: list[str]) -> list[tuple[str, str, float, float]]:
    out = []
    for item in items:
        parts = item.split(":")
        try:
            valve, sig, at_s, offset_s = parts[0], parts[1], float(parts[2]), float(parts[3])
        except (IndexError, ValueError):
            raise UsageError(
                f"--clock-step must be VALVE:SIGNAL:AT_S:OFFSET_S, got {item!r}"
            ) from None
        if len(parts) != 4:
            raise UsageError(f"--clock-step must be VALVE:SIGNAL:AT_S:OFFSET_S, got {item!r}")
        out.append((valve, sig, at_s, offset_s))
    return out


#: The plant's settings when neither the command line nor the configuration gives them.
_DEFAULTS = {"dt": 0.1, "speed": 1.0, "noise_std": 0.0, "seed": 0, "duration": None}


def _write_example(args: argparse.Namespace) -> int:
    from ..live.config import PLANT_EXAMPLE_CONFIG

    out = check_output_path(args.example_config, force=args.force)
    with atomic_path(out) as tmp:
        Path(tmp).write_text(PLANT_EXAMPLE_CONFIG, encoding="utf-8")
    info(args, f"wrote {out}: three valves at opc.tcp://127.0.0.1:4840, faults on V002, V003")
    info(args, f"next: valvewatch sim-plant --config {out}")
    return 0


def settings_of(args: argparse.Namespace) -> list[PlantFault]:
    """Fill ``args``' plant options from --config where the command line left them out
    (then from the defaults); the faults of both, the configuration's first."""
    from ..live.config import load_plant_config

    cfg = None if args.config is None else load_plant_config(args.config)
    given = {} if cfg is None else cfg.plant
    for key in ("endpoint", "valves", *_DEFAULTS):
        if getattr(args, key) is None:
            setattr(args, key, given.get(key, _DEFAULTS.get(key)))
    for key in ("endpoint", "valves"):
        if getattr(args, key) is None:
            raise UsageError(
                f"--{key} is required (or a --config FILE whose [plant] table gives {key})"
            )
    return [*(() if cfg is None else cfg.faults), *(PlantFault.parse(f) for f in args.fault)]


def run(args: argparse.Namespace) -> int:
    if args.example_config is not None:
        return _write_example(args)
    faults = settings_of(args)
    sim = PlantSimulator(
        args.valves, dt=args.dt, noise_std=args.noise_std, faults=faults, rng=args.seed
    )
    try:
        from ..live.opcua import SimPlantServer, serve
    except ImportError as exc:
        raise ValvewatchError(
            f"sim-plant needs the asyncua package ({exc}); install valvewatch[live]"
        ) from None
    server = SimPlantServer(
        sim,
        args.endpoint,
        speed=args.speed,
        duration_s=args.duration,
        clock_steps=_clock_steps(args.clock_step),
        security=args.security,
        certificate=args.certificate,
        private_key=args.private_key,
        users=_users(args.user),
        trusted_clients=args.trust,
    )
    if args.speed > 1 and args.duration is None:
        info(
            args,
            f"sim-plant: at x{args.speed:g} its clock runs ahead of the wall clock by "
            f"{args.speed - 1:g} s a second; a monitor refuses samples stamped beyond its "
            "[source] max_ahead_s (give --duration to start the clock in the past)",
        )
    # asyncua reports every connection at INFO and the plain-text policy at WARNING
    logging.getLogger("asyncua").setLevel(logging.ERROR)

    def ready(s: SimPlantServer) -> None:
        info(
            args,
            f"sim-plant: {plural(len(sim.names), 'valve')} ({sim.names[0]}..{sim.names[-1]}) at "
            f"{s.endpoint}, namespace urn:valvewatch:sim-plant (ns={s.ns}), dt {sim.dt:g} s, "
            f"speed x{s.speed:g}, security {s.security}"
            + (f", users {', '.join(u.name for u in s.users)}" if len(s.users) else "")
            + f"; nodes ns={s.ns};s=Plant/<valve>/Input (kPa) and "
            f".../Position (% of stroke); sample 0 at {to_datetime(s.source_time(0))}",
        )
        for f in faults:
            info(
                args,
                f"  fault: {f.valve} {f.kind} {f.size:g} from {f.start_s:g} s"
                + (f" over {f.ramp_s:g} s" if f.ramp_s else ""),
            )

    n = asyncio.run(serve(server, duration_s=args.duration, on_ready=ready))
    info(args, f"sim-plant: published {n} samples per valve; stopped")
    return 0
