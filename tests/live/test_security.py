"""OPC UA security both ways over real asyncua on 127.0.0.1 (bounded in time).

The secure session end to end: ``sim-plant`` requiring Basic256Sha256 SignAndEncrypt
and a user, the monitor connecting with its certificate, its own server (secure,
trusting one client certificate, with an operator and a viewer) refusing an anonymous
or a viewer's Acknowledge and taking the operator's; then the refusals: an unknown
server certificate, an untrusted client, a wrong password, a session opened by hand
over an unsecured channel.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import stat

import pytest

pytest.importorskip("asyncua")

from asyncua import Client, ua
from asyncua.crypto import security_policies

from valvewatch.cli import main
from valvewatch.live import AlarmState, Store
from valvewatch.live._plant import PlantFault, PlantSimulator
from valvewatch.live.config import load_config
from valvewatch.live.opcua import (
    MONITOR_NAMESPACE,
    MonitorService,
    SimPlantServer,
    create_certificate,
    status_node_id,
)

from .helpers import wait_until
from .test_service import VALVE

PLANT_USER, PLANT_PASSWORD = "monitor", "the monitor's plant passphrase"
OPERATOR_PASSWORD = "ana's passphrase for the monitor"
VIEWER_PASSWORD = "vic reads and never acts here"

CONFIG = """
[source]
endpoint = "{endpoint}"
namespace = "urn:valvewatch:sim-plant"
reconnect_min_s = 0.2
reconnect_max_s = 1.0
security = "Basic256Sha256,SignAndEncrypt"
certificate = "pki/monitor.der"
private_key = "pki/monitor.pem"
server_certificate = "{server_certificate}"
user = "{user}"
password = "{password}"

[store]
path = "store"
flush_s = 0.2

[server]
endpoint = "opc.tcp://127.0.0.1:0"
security = "Basic256Sha256,SignAndEncrypt"
certificate = "pki/monitor.der"
private_key = "pki/monitor.pem"
trusted_clients = ["pki/scada.der"]

[[server.user]]
name = "ana"
role = "operator"
password = "{operator}"

[[server.user]]
name = "vic"
role = "viewer"
password = "{viewer}"

[alarm]
on_count = 2
on_window = 3
{valves}
"""


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    """Certificates and keys of the plant, the monitor, a SCADA client and a stranger."""
    d = tmp_path_factory.mktemp("pki")
    return {n: create_certificate(d, n) for n in ("plant", "monitor", "scada", "stranger")}


def _write_config(tmp_path, pki, endpoint, **kw):
    (tmp_path / "pki").mkdir(exist_ok=True)
    for n in ("monitor", "scada"):
        for p in (pki[n].certificate, pki[n].private_key):
            (tmp_path / "pki" / p.name).write_bytes(p.read_bytes())
    values = dict(
        endpoint=endpoint,
        server_certificate=pki["plant"].certificate,
        user=PLANT_USER,
        password=PLANT_PASSWORD,
        operator=OPERATOR_PASSWORD,
        viewer=VIEWER_PASSWORD,
        valves="".join(VALVE.format(name=n) for n in ("V001", "V002")),
    )
    values.update(kw)
    path = tmp_path / "monitor.toml"
    path.write_text(CONFIG.format(**values))
    path.chmod(0o600)
    return path


def _plant(pki, **kw):
    faults = [PlantFault("V002", "offset", -8.0, 20.0)]
    sim = PlantSimulator(2, dt=0.1, noise_std=0.002, faults=faults, rng=7)
    return SimPlantServer(
        sim,
        "opc.tcp://127.0.0.1:0",
        speed=20.0,
        duration_s=200.0,
        security="Basic256Sha256,SignAndEncrypt",
        certificate=pki["plant"].certificate,
        private_key=pki["plant"].private_key,
        users=[(PLANT_USER, PLANT_PASSWORD)],
        trusted_clients=[pki["monitor"].certificate],
        **kw,
    )


async def _client(endpoint, pki, who="scada", user=None, password=None):
    """A client over Basic256Sha256 SignAndEncrypt with ``who``'s certificate."""
    c = Client(endpoint, timeout=10)
    c.application_uri = pki[who].application_uri
    await c.set_security(
        security_policies.SecurityPolicyBasic256Sha256,
        str(pki[who].certificate),
        str(pki[who].private_key),
        None,
        str(pki["monitor"].certificate),
        ua.MessageSecurityMode.SignAndEncrypt,
    )
    if user is not None:
        c.set_user(user)
        c.set_password(password)
    return c


async def _call(client, ns, valve, method, *args):
    obj = client.get_node(f"ns={ns};s=valvewatch/{valve}")
    try:
        return await obj.call_method(f"{ns}:{method}", *args)
    except ua.UaStatusCodeError as exc:
        return type(exc).__name__


def test_certificate_create(tmp_path, capsys):
    assert main(["certificate", "create", "--out", str(tmp_path), "--name", "monitor"]) == 0
    out = capsys.readouterr().out
    assert "urn:valvewatch:monitor" in out and "SHA-256 thumbprint" in out
    key = tmp_path / "monitor.pem"
    assert (tmp_path / "monitor.der").stat().st_size > 500
    assert stat.S_IMODE(key.stat().st_mode) == 0o600
    before = key.read_bytes()
    # never overwritten without --force; a bad name is one line
    assert main(["certificate", "create", "--out", str(tmp_path), "--name", "monitor"]) == 2
    assert "exists; give --force" in capsys.readouterr().err
    assert key.read_bytes() == before
    assert main(["certificate", "create", "--out", str(tmp_path), "--name", "a/b"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--name" in err
    assert (
        main(["certificate", "create", "--out", str(tmp_path), "--name", "m", "--days", "0"]) == 2
    )
    capsys.readouterr()
    assert (
        main(["certificate", "create", "--out", str(tmp_path), "--name", "monitor", "--force"]) == 0
    )
    assert key.read_bytes() != before


@pytest.mark.slow
def test_a_secure_session_end_to_end(tmp_path, pki, model_file):
    async def scenario():
        plant = _plant(pki)
        await plant.start()
        cfg = load_config(_write_config(tmp_path, pki, plant.endpoint))
        assert cfg.warnings == ()  # a complete secure set-up: nothing to warn of
        service = MonitorService(cfg)
        task = asyncio.ensure_future(service.run(handle_signals=False))
        feed = None
        seen = {}
        try:
            await wait_until(
                lambda: task.done() or (service.connected and service.server.port > 0),
                "the monitor to connect securely and serve",
            )
            assert not task.done(), task.exception()
            feed = asyncio.ensure_future(plant.run(duration_s=200.0))
            endpoint = service.server.endpoint
            # an unsecured client finds no endpoint it may use
            with pytest.raises(ua.UaError):
                async with Client(endpoint, timeout=10) as c:
                    pass
            anonymous = await _client(endpoint, pki)
            async with anonymous as c:
                ns = await c.get_namespace_index(MONITOR_NAMESPACE)
                health = c.get_node(status_node_id(ns, "V002", "DeviceHealth"))

                async def alarmed():
                    return await health.read_value() == 4

                await wait_until(alarmed, "V002's fault to raise its alarm", timeout=90)
                seen["anonymous ack"] = await _call(c, ns, "V002", "Acknowledge")
            async with await _client(endpoint, pki, user="vic", password=VIEWER_PASSWORD) as c:
                seen["viewer ack"] = await _call(c, ns, "V002", "Acknowledge")
                seen["viewer read"] = await c.get_node(health.nodeid).read_value()
            async with await _client(endpoint, pki, user="ana", password=OPERATOR_PASSWORD) as c:
                seen["operator ack"] = await _call(c, ns, "V002", "Acknowledge")
            for who, user, pw in (
                ("scada", "ana", "wrong"),
                ("stranger", "ana", OPERATOR_PASSWORD),
            ):
                try:
                    async with await _client(endpoint, pki, who, user, pw) as c:
                        seen[f"{who} {pw[:5]}"] = "connected"
                except Exception as exc:
                    seen[f"{who} {pw[:5]}"] = type(exc).__name__
        finally:
            if feed is not None:
                feed.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await feed
            service.stop()
            await asyncio.wait_for(task, 30)
            await plant.stop()
        return service, seen

    service, seen = asyncio.run(asyncio.wait_for(scenario(), 180))
    assert seen["anonymous ack"] == "BadUserAccessDenied"
    assert seen["viewer ack"] == "BadUserAccessDenied" and seen["viewer read"] == 4
    assert seen["operator ack"] == [ua.Variant("acknowledged", ua.VariantType.String)] or (
        seen["operator ack"] == "acknowledged"
    )
    assert seen["scada wrong"] == "BadUserAccessDenied"  # a wrong password
    assert seen["stranger ana's"] != "connected"  # a client certificate not trusted
    with Store(service.cfg.store_path) as s:
        assert s.state("V002").alarm.state is AlarmState.ACKNOWLEDGED
        acks = [(e.to_state, e.by) for e in s.journal("V002") if e.by]
        assert acks == [("acknowledged", "ana (OPC UA)")]  # the operator's, by name, only
        assert s.state("V001").window_seq >= 3  # the secure stream was judged


@pytest.mark.slow
def test_an_unknown_server_certificate_is_refused_in_one_line(tmp_path, pki, model_file, capsys):
    async def start():
        plant = _plant(pki)
        await plant.start()
        return plant

    async def run(plant):
        cfg = _write_config(
            tmp_path, pki, plant.endpoint, server_certificate=pki["stranger"].certificate
        )
        code = await asyncio.to_thread(main, ["-q", "monitor", str(cfg), "--duration", "60"])
        await plant.stop()
        return code

    async def scenario():
        return await run(await start())

    assert asyncio.run(asyncio.wait_for(scenario(), 120)) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "presents a certificate that is not trusted" in err and "SHA-256" in err
    assert "add that file to [source] server_certificate" in err
    saved = list((tmp_path / "pki" / "rejected").glob("*.der"))
    assert len(saved) == 1 and saved[0].read_bytes() == pki["plant"].certificate.read_bytes()


@pytest.mark.slow
def test_the_ruleset_not_a_client_check_refuses_a_hand_made_unsecured_session(tmp_path, pki):
    """asyncua accepts a session over an unsecured (discovery) channel even when it offers
    no such endpoint; a method called there must still be refused."""

    async def scenario():
        from valvewatch.live.config import ServerConfig
        from valvewatch.live.opcua import MonitorServer

        called = []

        async def act(valve, action, duration, by):
            called.append(by)
            return "acknowledged"

        cfg = ServerConfig(
            "opc.tcp://127.0.0.1:0",
            security=("Basic256Sha256,SignAndEncrypt",),
            certificate=pki["monitor"].certificate,
            private_key=pki["monitor"].private_key,
        )
        server = MonitorServer(cfg.endpoint, ["V001"], on_action=act, config=cfg)
        await server.start()
        try:
            c = Client(server.endpoint, timeout=10)
            await c.connect_socket()
            await c.send_hello()
            await c.open_secure_channel()
            params = ua.CreateSessionParameters()
            params.ClientDescription = ua.ApplicationDescription()
            params.EndpointUrl = server.endpoint
            params.SessionName = "by hand"
            params.RequestedSessionTimeout = 60000
            params.ClientNonce = os.urandom(32)
            await c.uaclient.create_session(params)
            act_p = ua.ActivateSessionParameters()
            act_p.UserIdentityToken = ua.AnonymousIdentityToken()
            act_p.UserIdentityToken.PolicyId = "anonymous"
            await c.uaclient.activate_session(act_p)
            obj = c.get_node(f"ns={server.ns};s=valvewatch/V001")
            try:
                await obj.call_method(f"{server.ns}:Acknowledge")
                outcome = "called"
            except ua.UaStatusCodeError as exc:
                outcome = type(exc).__name__
            with contextlib.suppress(Exception):
                c.disconnect_socket()
        finally:
            await server.stop()
        return outcome, called

    outcome, called = asyncio.run(asyncio.wait_for(scenario(), 60))
    assert outcome == "BadUserAccessDenied" and called == []


def test_a_server_reachable_from_other_machines_needs_security_and_users(tmp_path, model_file):
    from valvewatch.live.config import ConfigError

    text = (
        '[source]\nendpoint = "opc.tcp://127.0.0.1:4840"\nnamespace = "n"\n'
        '[store]\npath = "store"\n'
        '[server]\nendpoint = "opc.tcp://0.0.0.0:4841"\n' + VALVE.format(name="V001")
    )
    (tmp_path / "m.toml").write_text(text)
    with pytest.raises(ConfigError, match="reachable from other machines: it needs 'security'"):
        load_config(tmp_path / "m.toml")
    assert main(["monitor", str(tmp_path / "m.toml")]) == 2
    assert not (tmp_path / "store").exists()  # refused before anything starts


def test_password_guessing_is_throttled_per_user_name():
    """A wrong password costs scrypt on the event loop: after 5 failures in 10 s a name is
    refused unchecked, an unknown name costs nothing, a right password stays cached."""
    import time

    from valvewatch._users import users_from_tables
    from valvewatch.live.opcua._security import UserManager

    users = users_from_tables(
        [{"name": "ana", "role": "operator", "password": OPERATOR_PASSWORD}], source="t"
    )
    um = UserManager(users, anonymous=False)
    assert um.get_user(None, "ana", OPERATOR_PASSWORD).name == "ana"
    assert um.get_user(None) is None  # anonymous refused here
    t = time.process_time()
    for _ in range(50):
        assert um.get_user(None, "ana", "guess") is None
        assert um.get_user(None, "mallory", "guess") is None
    cpu = time.process_time() - t
    assert len(um._checks["ana"]) == UserManager.CHECKS  # only 5 of the 50 were checked
    assert cpu < 50 * 0.07  # far less than 50 checks' worth (each about 0.07 s)
    assert um.get_user(None, "ana", OPERATOR_PASSWORD).name == "ana"  # cached: still in


@pytest.mark.parametrize("security", ["Aes128_Sha256_RsaOaep,Sign", "Basic256Sha256,Sign"])
@pytest.mark.slow
def test_the_monitor_s_client_meets_the_other_policies(tmp_path, pki, security):
    """The client side of every policy and mode the configuration accepts (the secure
    session test above runs Basic256Sha256 SignAndEncrypt)."""
    from valvewatch.live.config import SourceConfig
    from valvewatch.live.opcua._security import secure_client

    async def scenario():
        plant = _plant(pki)
        plant.security = security
        await plant.start()
        try:
            src = SourceConfig(
                endpoint=plant.endpoint,
                security=security,
                certificate=str(pki["monitor"].certificate),
                private_key=str(pki["monitor"].private_key),
                server_certificate=(str(pki["plant"].certificate),),
                user=PLANT_USER,
                password=PLANT_PASSWORD,
            )
            c = Client(plant.endpoint, timeout=10)
            await secure_client(c, src)
            async with c:
                node = c.get_node(f"ns={plant.ns};s=Plant/V001/Input")
                return await node.read_browse_name(), c.security_policy.URI
        finally:
            await plant.stop()

    name, uri = asyncio.run(asyncio.wait_for(scenario(), 60))
    assert name.Name == "Input" and uri.endswith(security.split(",")[0])
