"""A commented monitor configuration to start from (``valvewatch monitor --example-config``).

It watches three valves of ``valvewatch sim-plant --endpoint opc.tcp://127.0.0.1:4840
--valves 3`` with one model file, ``valve.json`` beside it (``valvewatch train`` makes
one), and is valid as written once that file exists.
"""

from __future__ import annotations

__all__ = ["EXAMPLE_CONFIG"]

_VALVE = """
[[valve]]
name = "{name}"
model = "valve.json"                    # a model file with a calibrated rule (train makes one)
input = "Plant/{name}/Input"              # a browse path under Objects, or a node id
position = "Plant/{name}/Position"        # such as "ns=2;s=Plant/{name}/Position"
input_range = [20.0, 100.0]             # input values that map to 0 and 1 (kPa here)
position_range = [0.0, 100.0]           # position values that map to 0 and 1 (% here)
description = "feed valve {name}"         # optional tag metadata the dashboard shows
"""

#: The example configuration, comments included.
EXAMPLE_CONFIG = """\
# A valvewatch monitor configuration (TOML). Check it and run it with
#   valvewatch monitor THIS_FILE
# Every key and its default: 'valvewatch docs monitoring' ("The monitor: valvewatch monitor
# CONFIG.toml"). The plant it watches: valvewatch sim-plant --example-config plant-sim.toml

[source]
endpoint = "opc.tcp://127.0.0.1:4840"   # the plant's OPC UA server
namespace = "urn:valvewatch:sim-plant"  # URI of the names in browse paths
reconnect_min_s = 1.0                   # backoff after a lost connection, doubling ...
reconnect_max_s = 5.0                   # ... up to this (keep it short next to a window)
timeout_s = 10.0                        # per request
max_ahead_s = 5.0                       # a sample stamped further ahead of this machine's
                                        # clock is refused (keep the clocks on NTP)
# security = "Basic256Sha256,SignAndEncrypt"   # with certificate, private_key,
# server_certificate, and user + password: 'valvewatch docs monitoring', "Security, step by
# step"

[store]
path = "plant-store"                    # relative to this file's folder
flush_s = 5.0                           # commit verdicts and state this often

[alarm]                                 # for every valve (ISA-18.2)
on_count = 2                            # raise when 2 of the last 3 windows are faulty
on_window = 3
off_delay = 3                           # return to normal after 3 normal windows
latching = true
priority = "low"                        # "high", "medium" or "low"

# [server]                              # the monitor's own OPC UA server (NE 107 status,
# endpoint = "opc.tcp://127.0.0.1:4841" # Acknowledge / Shelve); beyond loopback it needs
#                                       # security and [[server.user]] tables

# [web]                                 # the dashboard (needs valvewatch[web])
# host = "127.0.0.1"
# port = 8050                          # 0: any free port
""" + "".join(_VALVE.format(name=f"V{i:03d}") for i in (1, 2, 3))
