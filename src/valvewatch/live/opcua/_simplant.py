"""``sim-plant``: an OPC UA server publishing the simulated plant's valves (needs asyncua).

Address space (namespace ``urn:valvewatch:sim-plant``)::

    Objects/
      Plant/                      object
        V001/                     object, one per valve
          Input                   Double, kPa: the actuator pressure the controller sends
          Position                Double, % of stroke: the measured stem position
        V002/ ...

Node ids are strings: ``ns=<idx>;s=Plant/V001/Input`` (``idx`` is the namespace index
of ``urn:valvewatch:sim-plant``, 2 on a fresh server); browse names are in the same
namespace. Sample ``k`` of every valve carries the source time stamp
``start_time + k * dt`` whatever ``speed`` (the wall-clock pace is ``dt / speed`` per
sample), so a client that uses source time stamps sees the plant's own clock.
"""

from __future__ import annotations

import asyncio
import contextlib
import datetime as _dt
import logging
import math
import os
import signal
import time
from collections.abc import Callable, Sequence

from asyncua import Server, ua

from ..._errors import ParameterError, ValvewatchError
from ..._users import users_from_tables
from ..._validation import Interval, check
from .._plant import PlantSimulator
from ..config import endpoint_parts, security_text
from ._security import secure_server

__all__ = ["SIM_PLANT_NAMESPACE", "SimPlantServer", "node_id_text", "parse_endpoint", "serve"]

logger = logging.getLogger(__name__)

#: Valves written between two chances for the server to publish (within one sample).
_YIELD_EVERY = 50

#: The namespace URI of the simulated plant's nodes.
SIM_PLANT_NAMESPACE = "urn:valvewatch:sim-plant"


def node_id_text(ns: int, valve: str, signal: str) -> str:
    """The string node id of a valve's signal: ``ns=2;s=Plant/V001/Input``."""
    return f"ns={ns};s=Plant/{valve}/{signal}"


def parse_endpoint(url: str) -> tuple[str, int]:
    """``(host, port)`` of ``opc.tcp://HOST:PORT`` (port 0: any free one)."""
    try:
        return endpoint_parts(url)
    except (ValueError, AttributeError):
        raise ParameterError(
            parameter="endpoint", expected="opc.tcp://HOST:PORT", given=url
        ) from None


class SimPlantServer:
    """A real OPC UA server publishing a :class:`PlantSimulator`'s samples.

    Parameters
    ----------
    simulator : PlantSimulator
        The valves.
    endpoint : str
        ``opc.tcp://HOST:PORT``; port 0 picks a free port (see :attr:`endpoint`).
    speed : float
        Simulated seconds per wall-clock second (default 1: real time).
    start_time : float, optional
        Source time of sample 0, Unix s (default: the time :meth:`start` is called, less
        what ``duration_s`` asks for).
    duration_s : float, optional
        The simulated time the plant will be run for. Faster than real time
        (``speed > 1``) the plant's clock runs ahead of the wall clock; with this the
        default ``start_time`` is that much in the past (``duration_s`` less its
        wall-clock length), so that no sample is ever stamped ahead of the time it is
        published at: a monitor refuses samples stamped beyond its ``max_ahead_s``.
    block : int
        Samples generated per call of the simulator.
    freeze : sequence of (valve, signal, start_s, duration_s), optional
        Frozen transmitters: from ``start_s`` (simulated s) for ``duration_s`` the
        valve's ``signal`` (``'Input'`` or ``'Position'``) keeps publishing the value it
        had at ``start_s``, with advancing source time stamps (to test stale-value
        detection).
    security : str
        ``"POLICY,MODE"`` (``"Basic256Sha256,SignAndEncrypt"``, see
        :data:`valvewatch.live.config.POLICIES`), or ``"None"`` (default).
    certificate, private_key : path-like, optional
        The server's application instance certificate and key (with ``security``).
    users : sequence of (name, password), optional
        Users a session must be (anonymous sessions are then refused).
    trusted_clients : sequence of path-like, optional
        Client certificates trusted (default: any).
    clock_steps : sequence of (valve, signal, at_s, offset_s), optional
        Hostile clocks: the valve's ``signal`` sample at ``at_s`` (simulated s) is
        stamped ``offset_s`` later than the plant's clock says (a year ahead:
        ``365 * 86400``), the samples before and after it as usual (to test the
        monitor's check of source times against its own clock).

    Examples
    --------
    In an event loop::

        srv = SimPlantServer(PlantSimulator(3, rng=0), "opc.tcp://127.0.0.1:0", speed=10)
        await srv.start()
        try:
            await srv.run(samples=600)       # one simulated minute at dt = 0.1 s
        finally:
            await srv.stop()
    """

    def __init__(
        self,
        simulator: PlantSimulator,
        endpoint: str,
        *,
        speed: float = 1.0,
        start_time: float | None = None,
        duration_s: float | None = None,
        block: int = 200,
        freeze: Sequence[tuple[str, str, float, float]] = (),
        clock_steps: Sequence[tuple[str, str, float, float]] = (),
        security: str = "None",
        certificate: str | os.PathLike[str] | None = None,
        private_key: str | os.PathLike[str] | None = None,
        users: Sequence[tuple[str, str]] = (),
        trusted_clients: Sequence[str | os.PathLike[str]] = (),
    ) -> None:
        self.host, self.port = parse_endpoint(endpoint)
        check("SimPlantServer", "speed", speed, Interval(float, 0, None, closed="neither"))
        self.sim = simulator
        self.speed = float(speed)
        self.start_time = start_time
        self.duration_s = duration_s
        self.block = int(block)
        self.samples_published = 0
        self.ns = -1
        self._server: Server | None = None
        self._nodes: list[tuple[ua.NodeId, ua.NodeId]] = []
        self._freeze = _freeze_table(simulator, freeze)
        self._steps = _clock_step_table(simulator, clock_steps)
        self.security = security_text(security, "security")
        if self.security != "None" and (certificate is None or private_key is None):
            raise ParameterError(
                parameter="certificate",
                expected="a certificate and private key with security "
                f"{self.security!r} (valvewatch certificate create makes them)",
                given=certificate,
            )
        self.certificate, self.private_key = certificate, private_key
        self.users = users_from_tables(
            [{"name": n, "role": "viewer", "password": pw} for n, pw in users],
            source="sim-plant --user",
        )
        self.trusted_clients = [os.fspath(f) for f in trusted_clients]
        self._held: dict[tuple[int, int], float] = {}

    @property
    def endpoint(self) -> str:
        """The endpoint URL clients connect to (with the actual port once started)."""
        return f"opc.tcp://{self.host}:{self.port}"

    async def start(self) -> None:
        """Build the address space and start listening."""
        srv = Server()
        await srv.init()
        srv.set_endpoint(f"opc.tcp://{self.host}:{self.port}")
        srv.set_server_name("valvewatch sim-plant")
        await secure_server(
            srv,
            security=(self.security,),
            certificate=self.certificate,
            private_key=self.private_key,
            users=self.users,
            anonymous=not len(self.users),
            trusted_clients=self.trusted_clients,
        )
        self.ns = await srv.register_namespace(SIM_PLANT_NAMESPACE)
        plant = await srv.nodes.objects.add_object(
            ua.NodeId.from_string(f"ns={self.ns};s=Plant"), ua.QualifiedName("Plant", self.ns)
        )
        self._nodes = []
        for name in self.sim.names:
            obj = await plant.add_object(
                ua.NodeId.from_string(f"ns={self.ns};s=Plant/{name}"),
                ua.QualifiedName(name, self.ns),
            )
            pair = []
            for sig, unit in (("Input", "kPa"), ("Position", "%")):
                var = await obj.add_variable(
                    ua.NodeId.from_string(node_id_text(self.ns, name, sig)),
                    ua.QualifiedName(sig, self.ns),
                    ua.Variant(math.nan, ua.VariantType.Double),
                )
                await var.write_attribute(
                    ua.AttributeIds.Description,
                    ua.DataValue(ua.Variant(ua.LocalizedText(f"{sig}, {unit}"))),
                )
                pair.append(var.nodeid)
            self._nodes.append((pair[0], pair[1]))
        try:
            await srv.start()
        except OSError as exc:
            raise ValvewatchError(
                f"cannot listen on {self.endpoint}: {exc.strerror or exc}"
            ) from None
        assert srv.bserver is not None
        self.port = int(srv.bserver.port)
        self._server = srv
        if self.start_time is None:
            self.start_time = time.time() - self.lead_s(self.duration_s)
        logger.debug(
            "sim-plant: %d valves at %s (namespace %s = ns %d), dt %g s, speed x%g",
            len(self.sim.names),
            self.endpoint,
            SIM_PLANT_NAMESPACE,
            self.ns,
            self.sim.dt,
            self.speed,
        )

    async def stop(self) -> None:
        """Stop the server."""
        if self._server is not None:
            srv, self._server = self._server, None
            await srv.stop()

    def lead_s(self, duration_s: float | None) -> float:
        """How far ahead of the wall clock a run of ``duration_s`` simulated seconds at
        this speed takes the plant's clock (0 at real time or slower)."""
        if duration_s is None or self.speed <= 1.0:
            return 0.0
        return float(duration_s) * (1.0 - 1.0 / self.speed)

    def source_time(self, k: int) -> float:
        """Source time stamp of sample ``k``, Unix s."""
        assert self.start_time is not None
        return self.start_time + k * self.sim.dt

    async def run(self, *, samples: int | None = None, duration_s: float | None = None) -> int:
        """Publish samples at ``dt / speed`` wall-clock seconds each.

        Parameters
        ----------
        samples : int, optional
            Stop after this many samples.
        duration_s : float, optional
            Stop after this much simulated time, s. Without either, run until cancelled.

        Returns
        -------
        int
            Samples published by this call.
        """
        srv = self._server
        if srv is None:
            raise ValvewatchError("the sim-plant server is not started")
        limit = samples
        if duration_s is not None:
            n = round(duration_s / self.sim.dt)
            limit = n if limit is None else min(limit, n)
        loop = asyncio.get_running_loop()
        wall0 = loop.time()
        k0 = self.samples_published
        period = self.sim.dt / self.speed
        done = 0
        while limit is None or done < limit:
            n = self.block if limit is None else min(self.block, limit - done)
            blk = self.sim.next_block(n)
            for j in range(n):
                k = blk.first + j
                delay = wall0 + (k - k0) * period - loop.time()
                if delay > 0:
                    await asyncio.sleep(delay)
                elif j % 20 == 0:
                    await asyncio.sleep(0)  # let clients be served when running behind
                src = ua.DateTime.fromtimestamp(self.source_time(k), tz=_dt.UTC)
                now = ua.DateTime.now(_dt.UTC)
                for i, (n_in, n_pos) in enumerate(self._nodes):
                    if i and i % _YIELD_EVERY == 0:
                        # let the server publish what is written so far, as a plant's
                        # server does at its publishing interval while it samples on
                        await asyncio.sleep(0)
                    for sig, node, value in (
                        (0, n_in, blk.pressure_kpa[i, j]),
                        (1, n_pos, blk.position_pct[i, j]),
                    ):
                        if self._freeze:
                            value = self._frozen_value(i, sig, k, float(value))
                        stamp = src
                        if self._steps and (i, sig, k) in self._steps:
                            stamp = src + _dt.timedelta(seconds=self._steps[i, sig, k])
                        await srv.write_attribute_value(
                            node,
                            ua.DataValue(
                                ua.Variant(float(value), ua.VariantType.Double),
                                SourceTimestamp=stamp,
                                ServerTimestamp=now,
                            ),
                        )
                self.samples_published += 1
                done += 1
        return done

    def _frozen_value(self, i: int, sig: int, k: int, value: float) -> float:
        """The value published for valve ``i``'s signal ``sig`` at sample ``k``."""
        for k0, k1 in self._freeze.get((i, sig), ()):
            if k0 <= k < k1:
                return self._held.setdefault((i, sig), value)
        self._held.pop((i, sig), None)
        return value


def _freeze_table(
    sim: PlantSimulator, freeze: Sequence[tuple[str, str, float, float]]
) -> dict[tuple[int, int], list[tuple[int, int]]]:
    """(valve index, signal index) -> sample ranges [k0, k1) in which it is frozen."""
    out: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for valve, sig, start_s, duration_s in freeze:
        if valve not in sim.names or sig not in ("Input", "Position"):
            raise ParameterError(
                f"The 'freeze' parameter of SimPlantServer names valve {valve!r} and signal "
                f"{sig!r}; expected one of {sim.names[:3]}... and 'Input' or 'Position'."
            )
        if not (start_s >= 0 and duration_s > 0):
            raise ParameterError(
                "The 'freeze' parameter of SimPlantServer needs start_s >= 0 and duration_s > 0."
                f" Got {start_s!r} and {duration_s!r}."
            )
        k0 = round(start_s / sim.dt)
        key = (sim.names.index(valve), 0 if sig == "Input" else 1)
        out.setdefault(key, []).append((k0, k0 + round(duration_s / sim.dt)))
    return out


def _clock_step_table(
    sim: PlantSimulator, steps: Sequence[tuple[str, str, float, float]]
) -> dict[tuple[int, int, int], float]:
    """(valve index, signal index, sample) -> seconds its stamp is moved by."""
    out: dict[tuple[int, int, int], float] = {}
    for valve, sig, at_s, offset_s in steps:
        if valve not in sim.names or sig not in ("Input", "Position"):
            raise ParameterError(
                f"The 'clock_steps' parameter of SimPlantServer names valve {valve!r} and "
                f"signal {sig!r}; expected one of {sim.names[:3]}... and 'Input' or 'Position'."
            )
        if not (math.isfinite(at_s) and at_s >= 0 and math.isfinite(offset_s)):
            raise ParameterError(
                "The 'clock_steps' parameter of SimPlantServer needs at_s >= 0 and a finite "
                f"offset_s. Got {at_s!r} and {offset_s!r}."
            )
        key = (sim.names.index(valve), 0 if sig == "Input" else 1, round(at_s / sim.dt))
        out[key] = float(offset_s)
    return out


async def serve(
    server: SimPlantServer,
    *,
    duration_s: float | None = None,
    on_ready: Callable[[SimPlantServer], None] | None = None,
    handle_signals: bool = True,
) -> int:
    """Start ``server``, publish until ``duration_s`` (simulated) or SIGINT/SIGTERM, stop.

    Returns the number of samples published. The server is stopped cleanly however the
    run ends.
    """
    loop = asyncio.get_running_loop()
    await server.start()
    task = asyncio.ensure_future(server.run(duration_s=duration_s))
    installed = []
    if handle_signals:
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                loop.add_signal_handler(sig, task.cancel)
                installed.append(sig)
            except (NotImplementedError, RuntimeError):  # pragma: no cover - not on this OS
                pass
    try:
        if on_ready is not None:
            on_ready(server)
        with contextlib.suppress(asyncio.CancelledError):
            await task
    finally:
        for sig in installed:
            loop.remove_signal_handler(sig)
        if not task.done():
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
        await server.stop()
    return server.samples_published
