"""The simulated plant's configuration file (``valvewatch sim-plant --config FILE``).

A TOML file with a ``[plant]`` table (the options of ``sim-plant``: ``endpoint``,
``valves``, ``dt``, ``speed``, ``noise_std``, ``seed``, ``duration``) and any number of
``[[fault]]`` tables (``valve``, ``kind``, ``size``, ``start_s``, ``ramp_s``: the parts of
``--fault VALVE:KIND:SIZE:START_S[:RAMP_S]``). Every problem is reported at once, each
with its table and key. :data:`PLANT_EXAMPLE_CONFIG` is the commented example that
``sim-plant --example-config`` writes: the plant that ``monitor --example-config``
watches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..._errors import ParameterError
from .._plant import PlantFault
from ._config import _read_toml
from ._problems import Problems

__all__ = ["PLANT_EXAMPLE_CONFIG", "PlantConfig", "load_plant_config"]

#: ``[plant]`` key -> (type, what a value must be).
PLANT_KEYS: dict[str, tuple[type, str]] = {
    "endpoint": (str, "an endpoint opc.tcp://HOST:PORT"),
    "valves": (int, "an integer >= 1"),
    "dt": (float, "a sample time > 0 in s"),
    "speed": (float, "a number > 0 (simulated seconds per wall-clock second)"),
    "noise_std": (float, "a number >= 0 (fraction of stroke)"),
    "seed": (int, "an integer >= 0"),
    "duration": (float, "a time > 0 in simulated s"),
}
FAULT_KEYS = ("valve", "kind", "size", "start_s", "ramp_s")


@dataclass(frozen=True)
class PlantConfig:
    """A read plant configuration: the ``[plant]`` keys the file gives, and its faults."""

    plant: dict[str, Any]
    faults: tuple[PlantFault, ...]


def _value_ok(key: str, v: Any) -> bool:
    kind = PLANT_KEYS[key][0]
    if isinstance(v, bool):
        return False
    if kind is str:
        return isinstance(v, str) and v.startswith("opc.tcp://")
    if kind is int:
        return isinstance(v, int) and v >= (1 if key == "valves" else 0)
    if not (isinstance(v, int | float) and math.isfinite(v)):
        return False
    return v >= 0 if key == "noise_std" else v > 0


def _plant_table(p: Problems, doc: dict[str, Any]) -> dict[str, Any]:
    table = doc.get("plant", {})
    if not isinstance(table, dict):
        p.add("[plant]", "must be a table")
        return {}
    out = {}
    for key, v in table.items():
        if key not in PLANT_KEYS:
            p.add("[plant]", f"unknown key '{key}' (expected one of {', '.join(PLANT_KEYS)})")
        elif not _value_ok(key, v):
            p.add(f"[plant] {key}", f"expected {PLANT_KEYS[key][1]}, got {v!r}")
        else:
            out[key] = float(v) if PLANT_KEYS[key][0] is float else v
    return out


def _faults(p: Problems, doc: dict[str, Any]) -> tuple[PlantFault, ...]:
    tables = doc.get("fault", [])
    if not isinstance(tables, list):
        p.add("[[fault]]", "must be an array of tables ([[fault]])")
        return ()
    out = []
    for i, t in enumerate(tables, start=1):
        where = f"[[fault]] #{i}"
        if not isinstance(t, dict):
            p.add(where, "must be a table")
            continue
        unknown = sorted(set(t) - set(FAULT_KEYS))
        missing = [k for k in FAULT_KEYS[:4] if k not in t]
        if unknown or missing:
            for k in unknown:
                p.add(where, f"unknown key '{k}' (expected one of {', '.join(FAULT_KEYS)})")
            for k in missing:
                p.add(where, f"missing key '{k}'")
            continue
        try:
            out.append(PlantFault(**t))
        except (ParameterError, TypeError) as exc:
            p.add(where, str(exc))
    return tuple(out)


def load_plant_config(path: str | Path) -> PlantConfig:
    """Read and check a plant configuration.

    Raises
    ------
    ConfigError
        With every problem found, each naming its table and key, in one line.
    """
    p = Problems(str(path))
    doc = _read_toml(Path(path), str(path))
    for k in doc:
        if k not in ("plant", "fault"):
            p.add("top level", f"unknown key '{k}' (expected plant, fault)")
    plant = _plant_table(p, doc)
    faults = _faults(p, doc)
    n = plant.get("valves")
    if n is not None:
        names = {f"V{i:03d}" for i in range(1, int(n) + 1)}
        for i, f in enumerate(faults, start=1):
            if f.valve not in names:
                p.add(f"[[fault]] #{i} valve", f"{f.valve!r} is not one of V001..V{n:03d}")
    p.raise_if_any()
    return PlantConfig(plant, faults)


#: The example plant configuration, comments included.
PLANT_EXAMPLE_CONFIG = """\
# A valvewatch sim-plant configuration (TOML): simulated valves served over OPC UA.
# Serve it with
#   valvewatch sim-plant --config THIS_FILE
# Options given on the command line win over the keys here. The plant is the one that
# 'valvewatch monitor --example-config' watches: three valves V001..V003 at the endpoint
# below, each with the variables Plant/<valve>/Input (actuator pressure, kPa) and
# Plant/<valve>/Position (stem position, % of stroke).

[plant]
endpoint = "opc.tcp://127.0.0.1:4840"   # where to listen (port 0: any free port)
valves = 3                              # V001, V002, V003
dt = 0.1                                # sample time, s (the model's dt)
speed = 1.0                             # simulated seconds per wall-clock second; above 1
                                        # give duration, or the plant's clock runs ahead
noise_std = 0.002                       # noise on the measured position, fraction of stroke
seed = 0                                # seed of the inputs and the noise
# duration = 600.0                      # stop after this many simulated seconds

# One table per scheduled fault (as --fault VALVE:KIND:SIZE:START_S[:RAMP_S]).
[[fault]]
valve = "V002"
kind = "friction"                       # the Coulomb friction becomes size (fraction of
size = 0.10                             # stroke; the valve's own is 0.05) ...
start_s = 120.0                         # ... from 120 s after the start ...
ramp_s = 300.0                          # ... growing over 300 s (0: at once)

[[fault]]
valve = "V003"
kind = "offset"                         # size kPa added to the actuator pressure
size = -5.0
start_s = 120.0
"""
