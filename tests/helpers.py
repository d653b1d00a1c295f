"""Helpers of every test folder: a free port on 127.0.0.1.

Servers under test bind port 0 where they can and the test reads the bound port back
(asyncua's servers, ``valvewatch serve`` through its log line); :func:`free_port` is for a
port that must be known before anything listens on it: a source that nothing serves, or
a configuration file written before its server starts.
"""

from __future__ import annotations

import socket


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now (bound to port 0, read back)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
