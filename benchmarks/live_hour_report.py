"""Read a monitor's store after a sim-plant run and print, as JSON, what each valve did.

For each faulty valve (``--fault VALVE:START_S``, simulated seconds from the plant's
sample 0, whose time ``--plant-start`` sim-plant prints at its start): when its alarm
was raised after the fault started, in seconds and in windows, and its faulty windows
before and after; for the healthy valves: alarms raised (journal rows that enter
``unacknowledged``), faulty windows, and the most faulty windows in any 3 in a row.

    python benchmarks/live_hour_report.py plant-store \\
        --plant-start 2026-12-15T20:29:12.667073+00:00 --fault V002:600 --fault V003:1200
"""

from __future__ import annotations

import argparse
import datetime as dt
import json

import numpy as np

from valvewatch.live import Store


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("store")
    p.add_argument("--plant-start", required=True, help="the time of the plant's sample 0")
    p.add_argument("--fault", action="append", default=[], metavar="VALVE:START_S")
    a = p.parse_args()
    t0 = dt.datetime.fromisoformat(a.plant_start).timestamp()
    faults = {f.split(":")[0]: float(f.split(":")[1]) for f in a.fault}
    out: dict[str, object] = {}
    healthy = {"valves": 0, "windows": 0, "faulty_windows": 0, "alarms_raised": 0}
    worst3 = 0
    with Store(a.store) as s:
        h = s.history()
        first_s = last_s = None
        for v in s.valves():
            w = h[h["valve"] == v].sort_values("seq")
            start = w["start_time"].map(lambda x: x.timestamp()).to_numpy() - t0
            end = w["end_time"].map(lambda x: x.timestamp()).to_numpy() - t0
            faulty = w["faulty"].to_numpy(bool)
            first_s = start[0] if first_s is None else min(first_s, start[0])
            last_s = end[-1] if last_s is None else max(last_s, end[-1])
            raised = [
                e.time - t0
                for e in s.journal(v)
                if e.to_state == "unacknowledged" and e.from_state != e.to_state
            ]
            if v in faults:
                f0 = faults[v]
                onset = int(np.searchsorted(end, f0, side="right"))  # window holding f0
                r = raised[0] if raised else None
                k = None if r is None else int(np.searchsorted(end, r - 1e-6)) - onset + 1
                out[v] = {
                    "fault_start_s": f0,
                    "alarm_raised_s_after_fault": None if r is None else round(r - f0, 1),
                    "alarm_at_window_after_onset": k,
                    "alarms_before_fault": sum(1 for x in raised if x < f0),
                    "faulty_windows_before_fault": int(faulty[end <= f0].sum()),
                    "windows_before_fault": int((end <= f0).sum()),
                    "faulty_windows_from_onset": int(faulty[onset:].sum()),
                    "windows_from_onset": int(faulty.size - onset),
                }
            else:
                healthy["valves"] += 1
                healthy["windows"] += int(faulty.size)
                healthy["faulty_windows"] += int(faulty.sum())
                healthy["alarms_raised"] += len(raised)
                if faulty.size >= 3:
                    worst3 = max(worst3, int(np.convolve(faulty, np.ones(3), "valid").max()))
        gaps = [e for e in s.journal() if e.event in ("gap", "source_lost")]
    healthy["most_faulty_in_3_consecutive"] = worst3
    print(
        json.dumps(
            {
                "judged_from_s": round(float(first_s), 1),
                "judged_to_s": round(float(last_s), 1),
                "judged_minutes": round((last_s - first_s) / 60, 1),
                "faulty_valves": out,
                "healthy": healthy,
                "gaps_or_losses": len(gaps),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
