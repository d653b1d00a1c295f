"""The monitor's alarm webhook: POSTed JSON, timeout, bounded retries, failures journaled,
never blocking the event loop (against an HTTP server on 127.0.0.1 started here)."""

from __future__ import annotations

import asyncio
import json

import pytest

from valvewatch.live import ConfigError
from valvewatch.live.alarms import AlarmState, AlarmStatus, Transition
from valvewatch.live.config import WebhookConfig
from valvewatch.live.config._config import load_config
from valvewatch.live.opcua._webhook import Webhook
from valvewatch.live.store import NOTIFICATION_FIELDS, transition_notification

T0 = 1.8e9


class Server:
    """A tiny HTTP server: answers each POST with ``status`` (or never, with None)."""

    def __init__(self, status: int | None = 200) -> None:
        self.status = status
        self.bodies: list[dict] = []
        self.hits = 0

    async def handle(self, reader, writer):
        self.hits += 1
        head = await reader.readuntil(b"\r\n\r\n")
        n = next(
            int(line.split(b":")[1])
            for line in head.split(b"\r\n")
            if line.lower().startswith(b"content-length")
        )
        self.bodies.append(json.loads(await reader.readexactly(n)))
        if self.status is None:
            await asyncio.sleep(30)  # never answers
        writer.write(f"HTTP/1.1 {self.status} X\r\nContent-Length: 0\r\n\r\n".encode())
        await writer.drain()
        writer.close()

    async def __aenter__(self):
        self.srv = await asyncio.start_server(self.handle, "127.0.0.1", 0)
        self.url = f"http://127.0.0.1:{self.srv.sockets[0].getsockname()[1]}/hook?x=1"
        return self

    async def __aexit__(self, *exc):
        self.srv.close()


def _raise():
    t = Transition(
        T0,
        AlarmState.NORMAL,
        AlarmState.UNACKNOWLEDGED,
        "2 of the last 2 windows faulty (on-delay)",
        "window",
        condition="friction rose from 5.0 % to about 10 % of stroke",
        action="check the packing, lubricate the stem",
        onset=T0 - 32.0,
        ranked=json.dumps([{"fault": "friction", "size": 10.1, "unit": "% of stroke"}]),
    )
    alarm = AlarmStatus(state=AlarmState.UNACKNOWLEDGED, active=True, raised_at=T0)
    return transition_notification("V002", t, alarm, "maintenance_required")


async def _deliver(status, *, timeout_s=1.0, retries=2):
    journal = []
    async with Server(status) as srv:
        hook = Webhook(WebhookConfig(srv.url, timeout_s, retries), lambda *a: journal.append(a))
        task = asyncio.ensure_future(hook.run())
        ticks = 0
        hook.send(_raise())
        loop = asyncio.get_running_loop()
        end = loop.time() + 20
        while not (hook.delivered or hook.failed) and loop.time() < end:
            await asyncio.sleep(0.01)
            ticks += 1  # the loop keeps running while the notification is sent
        task.cancel()
        return hook, srv, journal, ticks


def test_a_raise_is_posted_as_json_with_cause_action_onset():
    hook, srv, journal, _ = asyncio.run(_deliver(200))
    assert hook.delivered == 1 and hook.failed == 0 and journal == [] and srv.hits == 1
    (n,) = srv.bodies
    assert list(n) == ["event", "time", *NOTIFICATION_FIELDS]
    assert n["event"] == "raised" and n["valve"] == "V002" and n["state"] == "unacknowledged"
    assert n["cause"] == "friction rose from 5.0 % to about 10 % of stroke"
    assert n["action"] == "check the packing, lubricate the stem"
    assert n["onset"] == "2027-01-15T07:59:28.000000+00:00"
    assert (n["fault"], n["size"], n["status"]) == ("friction", 10.1, "maintenance_required")


def test_a_refusing_endpoint_is_retried_then_journaled():
    hook, srv, journal, _ = asyncio.run(_deliver(500, retries=2))
    assert srv.hits == 3 and hook.failed == 1 and hook.delivered == 0
    ((valve, _t, event, cause),) = journal
    assert (valve, event) == ("V002", "webhook_failed")
    assert "HTTP status 500 (after 3 attempts)" in cause


def test_a_silent_endpoint_times_out_without_blocking_the_loop():
    hook, srv, journal, ticks = asyncio.run(_deliver(None, timeout_s=0.3, retries=1))
    assert srv.hits == 2 and hook.failed == 1
    assert "TimeoutError" in journal[0][3] and "after 2 attempts" in journal[0][3]
    assert ticks > 50  # 1.6 s of sends and waits; the loop ticked all along


def test_nothing_listening_is_journaled():
    async def run():
        journal = []
        hook = Webhook(WebhookConfig("http://127.0.0.1:9/x", 0.5, 0), lambda *a: journal.append(a))
        hook.send(_raise())
        await hook.drain(5.0)
        return hook, journal

    hook, journal = asyncio.run(run())
    assert hook.failed == 1 and journal[0][2] == "webhook_failed"


BASE = """
[source]
endpoint = "opc.tcp://127.0.0.1:4840"
namespace = "urn:valvewatch:sim-plant"
[store]
path = "store"
[alarm]
{alarm}
[[valve]]
name = "V001"
model = "{model}"
input = "Plant/V001/Input"
position = "ns=2;s=Plant/V001/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]
"""


def test_the_webhook_is_read_from_the_alarm_table(tmp_path, model_file):
    p = tmp_path / "m.toml"
    text = 'webhook = "http://127.0.0.1:8000/alarms"\nwebhook_retries = 4\non_count = 2'
    p.write_text(BASE.format(alarm=text, model=model_file))
    cfg = load_config(p)
    assert cfg.webhook == WebhookConfig("http://127.0.0.1:8000/alarms", 5.0, 4)
    assert cfg.valves[0].alarm.on_count == 2
    p.write_text(BASE.format(alarm="on_count = 2", model=model_file))
    assert load_config(p).webhook is None


@pytest.mark.parametrize(
    ("alarm", "words"),
    [
        ('webhook = "ftp://x/y"', "'webhook' must be an http:// or https:// URL"),
        ('webhook = "http://h/x"\nwebhook_timeout_s = 0', "'webhook_timeout_s' must be"),
        ('webhook = "http://h/x"\nwebhook_retries = 99', "'webhook_retries' must be"),
        ("webhook_retries = 1", "'webhook_retries' needs 'webhook'"),
    ],
)
def test_a_bad_webhook_is_a_one_line_config_error(tmp_path, model_file, alarm, words):
    p = tmp_path / "m.toml"
    p.write_text(BASE.format(alarm=alarm, model=model_file))
    with pytest.raises(ConfigError) as e:
        load_config(p)
    assert words in str(e.value) and "[alarm]" in str(e.value) and "\n" not in str(e.value)
