"""Helpers of every test folder: a free port on 127.0.0.1, and the modules a fresh
process imports.

Servers under test bind port 0 where they can and the test reads the bound port back
(asyncua's servers, ``valvewatch serve`` through its log line); :func:`free_port` is for a
port that must be known before anything listens on it: a source that nothing serves, or
a configuration file written before its server starts.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now (bound to port 0, read back)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def modules_after(code: str) -> set[str]:
    """The modules a fresh Python process has imported after running ``code`` with this
    checkout's ``src`` first on its path (the code must succeed)."""
    out = subprocess.run(
        [sys.executable, "-c", code + "\nimport sys, json; print(json.dumps(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(SRC)},
    )
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.strip().splitlines()[-1]))
