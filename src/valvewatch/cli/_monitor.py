"""``valvewatch monitor``: watch a plant's valves over OPC UA (needs asyncua)."""

from __future__ import annotations

import argparse
import asyncio
import importlib.util
import logging
import sys
import textwrap
from pathlib import Path
from typing import Any

from .._atomic import atomic_path
from .._errors import ParameterError, ValvewatchError
from .._words import plural
from ..live.config import load_config
from ..live.store import DIAGNOSED, to_datetime
from ._common import info, positive_float
from ._output import check_output_path


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "monitor",
        help="watch valves over OPC UA: window verdicts, ISA-18.2 alarms, NE 107 status",
        description=textwrap.dedent(
            """\
            Subscribe to every configured valve's input and position on the plant's
            OPC UA server, resample to each model's dt, run the streaming detector,
            keep an ISA-18.2 alarm and the NE 107 status per valve, and record every
            window verdict and alarm change in the store ([store] path). Reconnects
            with backoff when the server goes away; resumes from the store after a
            restart. Prints each alarm change. Stops cleanly on Ctrl-C or SIGTERM.
            The configuration is checked whole before anything starts; its keys
            are in 'valvewatch docs monitoring'."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch monitor --example-config plant.toml   # a commented one to edit
              valvewatch monitor plant.toml
              valvewatch alarms plant-store        # in another terminal"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("config", metavar="CONFIG.toml", nargs="?", help="the monitor's configuration")
    p.add_argument(
        "--example-config",
        metavar="FILE",
        default=None,
        help="write a commented configuration for three valves of "
        "'valvewatch sim-plant --endpoint opc.tcp://127.0.0.1:4840 --valves 3' to FILE "
        "and stop (valid once the valve.json it names exists beside it)",
    )
    p.add_argument("--force", action="store_true", help="with --example-config: replace FILE")
    p.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        metavar="S",
        help="stop after this many wall-clock seconds (default: run until interrupted)",
    )
    p.set_defaults(func=run)


def _dashboard(cfg: Any) -> Any:
    """The ``[web]`` table's settings (checked now), or None; needs valvewatch[web]."""
    if cfg.web is None:  # without a dashboard, its package (and pandas) is never loaded
        return None
    from ..web import web_settings

    settings = web_settings(cfg)
    missing = [m for m in ("starlette", "uvicorn") if importlib.util.find_spec(m) is None]
    if settings is not None and missing:
        raise ValvewatchError(
            f"the configuration's [web] table needs {' and '.join(missing)}; "
            "install them with pip install 'valvewatch[web]'"
        )
    return settings


def _write_example(args: argparse.Namespace) -> int:
    from ..live.config import EXAMPLE_CONFIG

    out = check_output_path(args.example_config, force=args.force)
    with atomic_path(out) as tmp:
        Path(tmp).write_text(EXAMPLE_CONFIG, encoding="utf-8")
    info(args, f"wrote {out}: three valves, model valve.json, store plant-store")
    info(args, f"next: valvewatch train RECORD.csv --out {out.parent / 'valve.json'}")
    info(args, "      valvewatch sim-plant --endpoint opc.tcp://127.0.0.1:4840 --valves 3")
    info(args, f"      valvewatch monitor {out}")
    return 0


#: How often the printed NE 107 status of every valve is compared with the served one, s.
STATUS_POLL_S = 0.5


def status_lines(service: Any, shown: dict[str, Any], now: float) -> list[str]:
    """A line per valve whose NE 107 status differs from ``shown`` (which is updated):
    ``2026-12-25T07:02:11.000000+00:00  V002  NE 107: Good -> Failure (signals lost)``.

    A valve's first status (Function check until a window is judged) is recorded
    without a line.
    """
    lines = []
    for name in service.monitors:
        st = service.published_status(name)
        before = shown.get(name)
        shown[name] = st.status
        if before is None or before is st.status:
            continue
        why = f" ({'; '.join(st.reasons)})" if st.reasons else ""
        lines.append(
            f"{to_datetime(now)}  {name}  NE 107: {before.label} -> {st.status.label}{why}"
        )
    return lines


async def _watch_status(service: Any, task: asyncio.Future[Any]) -> None:
    """Print a line whenever a valve's NE 107 status changes, until ``task`` ends."""
    import time

    shown: dict[str, Any] = {}
    while True:
        for line in status_lines(service, shown, time.time()):
            print(line, flush=True)
        if task.done():
            return
        await asyncio.wait([task], timeout=STATUS_POLL_S)


def run(args: argparse.Namespace) -> int:
    if args.example_config is not None:
        if args.config is not None:
            raise ParameterError(
                "give either CONFIG.toml or --example-config FILE, not both",
                params=("--example-config",),
            )
        return _write_example(args)
    if args.config is None:
        raise ParameterError(
            "monitor needs CONFIG.toml (or --example-config FILE to write one)",
            params=("config",),
        )
    cfg = load_config(args.config)
    for w in cfg.warnings:
        print(f"valvewatch monitor: warning: {w}", file=sys.stderr)
    web = _dashboard(cfg)
    try:
        from ..live.opcua import MonitorService
    except ImportError as exc:
        raise ValvewatchError(
            f"monitor needs the asyncua package ({exc}); install valvewatch[live]"
        ) from None
    # asyncua logs a lost connection as tracebacks of its own tasks; the monitor reports
    # it in one line (and journals it), so only asyncua's critical messages are shown
    logging.getLogger("asyncua").setLevel(logging.CRITICAL)
    # each diagnosed window's fit is logged by the diagnosis package; the alarm's raise
    # prints its diagnosis, and the store keeps every window's
    logging.getLogger("valvewatch.diagnosis").setLevel(logging.WARNING)

    def changed(valve: str, records: list[Any], transitions: list[Any]) -> None:
        for t in transitions:
            st = service.monitors[valve].status
            moved = f"{t.from_state.value} -> {t.to_state.value}"
            print(
                f"{to_datetime(t.time)}  {valve}  {moved if t.event != DIAGNOSED else t.event}  "
                f"({t.cause})  priority {t.priority}  NE 107: {st.label}",
                flush=True,
            )
            for label, text in (("cause", t.condition), ("action", t.action)):
                if text:
                    print(f"{'':<32}  {valve}  {label}: {text}", flush=True)
            if t.onset is not None:
                print(f"{'':<32}  {valve}  onset: {to_datetime(t.onset)}", flush=True)
            if t.diagnosis:
                print(f"{'':<32}  {valve}  diagnosis: {t.diagnosis}", flush=True)

    service = MonitorService(cfg, on_windows=changed)
    info(
        args,
        f"monitor: {plural(len(cfg.valves), 'valve')} from {cfg.source.endpoint}, "
        f"store {cfg.store_path}",
    )

    async def main() -> None:
        task = asyncio.ensure_future(service.run())
        watch = asyncio.ensure_future(_watch_status(service, task))
        if web is not None:
            from ..web import run_dashboard

            info(args, f"monitor: dashboard on {web.url}")
            dashboard = asyncio.ensure_future(run_dashboard(cfg, web, task))
        if args.duration is not None:
            done, _ = await asyncio.wait([task], timeout=args.duration)
            if not done:
                service.stop()
        await task
        await watch
        if web is not None:
            await dashboard

    asyncio.run(main())
    info(args, "monitor: stopped")
    return 0
