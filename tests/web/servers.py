"""Real dashboards for the tests: ``valvewatch serve`` in a child process, uvicorn in a
thread, and Starlette's test client, each on 127.0.0.1 at a port the server chose itself
(port 0: no port is picked by the test and then taken by someone else)."""

from __future__ import annotations

import os
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

from starlette.testclient import TestClient

from valvewatch.web._events import closing_server

_LISTENING = re.compile(r"valvewatch serve: the dashboard of .* on (https?://\S+?)/?$")


def local_client(app, **kw) -> TestClient:
    """Starlette's test client, asking for the loopback name (an allowed host)."""
    return TestClient(app, base_url="http://localhost", raise_server_exceptions=False, **kw)


class ServeProcess:
    """``valvewatch serve STORE --port 0 ARGS`` in a child process, until :meth:`stop`.

    ``url`` is the address the server says it listens on (its first line on stderr);
    ``lines`` everything else it printed.
    """

    def __init__(self, store: Path, *args: str, env: dict[str, str] | None = None, wait_s=60):
        cmd = [sys.executable, "-m", "valvewatch", "serve", str(store), "--port", "0", *args]
        self.proc = subprocess.Popen(
            cmd,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, **(env or {})},
        )
        self.lines: list[str] = []
        self._queue: queue.Queue[str | None] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        deadline = time.monotonic() + wait_s
        while True:
            try:
                line = self._queue.get(timeout=max(0.01, deadline - time.monotonic()))
            except queue.Empty:
                line = None
            if line is None:
                self.stop()
                raise RuntimeError(f"the server did not start: {self.output()}")
            found = _LISTENING.search(line.rstrip())
            if found:
                self.url = found.group(1)
                self.port = int(self.url.rsplit(":", 1)[1])
                return
            self.lines.append(line)

    def _read(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self._queue.put(line)
        self._queue.put(None)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def output(self) -> str:
        while True:
            try:
                line = self._queue.get_nowait()
            except queue.Empty:
                break
            if line is not None:
                self.lines.append(line)
        return "".join(self.lines)[-4000:]

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
        return self.proc.returncode


class ThreadedServer:
    """An application under uvicorn in a thread (signals left alone), on a port it chose."""

    def __init__(self, app, **config) -> None:
        import uvicorn

        self.app = app
        started = threading.Event()
        cfg = uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", **config)
        self.server = closing_server(
            cfg, app.state.events, signals=False, on_start=lambda s: started.set()
        )
        self.thread = threading.Thread(target=self.server.run, daemon=True)
        self.thread.start()
        assert started.wait(30), "uvicorn did not start"
        host, port = self.server.address()
        self.url = f"http://{host}:{port}"

    def stop(self) -> float:
        t = time.monotonic()
        self.server.stop()
        self.thread.join(15)
        assert not self.thread.is_alive(), "uvicorn did not stop"
        return time.monotonic() - t


def wait_for(condition, timeout_s: float, what: str, every_s: float = 0.05) -> None:
    """Wait until ``condition()`` is true (AssertionError naming ``what`` after
    ``timeout_s``)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"{what} within {timeout_s:g} s"
        time.sleep(every_s)


def rss_peak_kib(pid: int) -> int:
    """The peak resident memory of process ``pid`` (VmHWM), KiB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    raise RuntimeError("no VmHWM in /proc")
