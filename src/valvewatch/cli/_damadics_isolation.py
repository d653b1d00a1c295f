"""``valvewatch benchmark damadics --isolation``: the isolation table of the 44 scenarios."""

from __future__ import annotations

import argparse

from ..evaluation.damadics import (
    DamadicsIsolationResult,
    IsolationRow,
    isolate_damadics,
)
from ..report import dumps
from ._common import info


def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def _phys(r: IsolationRow) -> str:
    p = r.physical
    assert p is not None
    k = next(i for i, f in enumerate(p.kinds) if f != "OK") if p.kinds[0] == "OK" else 0
    top = "OK" if k else f"{p.kinds[0]} at {p.strength[0]:.2f}"
    return f"{top} ({r.final_verdict})"


def _groups(res: DamadicsIsolationResult) -> list[str]:
    m = res.model
    lines = [
        f"elementary diagnoses ({len(m.diagnoses)}): signature classifier over "
        f"{m.window} s windows of the residuals, groups merged where the cross-validated "
        f"mutual confusion reaches {m.merge_level:g}",
        "  DGN0 = {" + ", ".join(m.dgn0) + "}",
    ]
    lines += [f"    {k}: {why}" for k, why in m.why_dgn0.items()]
    acc = m.cv_accuracy()
    for i, g in enumerate(m.groups, start=1):
        cv = ", ".join(f"{k} {acc[k]:.2f}" for k in g)
        lines.append(f"  DGN{i} = {m.name(g)}  (cross-validated windows in the group: {cv})")
    return lines


def _physical(res: DamadicsIsolationResult) -> list[str]:
    v = res.physical
    if v is None:
        return []
    lines = [
        f"physical ranking inside each group (validated on training faults, "
        f"{v.seconds_per_fit:.1f} s per fit): correct first / records"
    ]
    for name, (ok, n) in v.per_group.items():
        use = "used" if name in v.helps else "not used"
        lines.append(f"  {name}: {ok} / {n} ({use})")
    c = res.counts()
    lines.append(f"with it: {c['final_correct']} scenarios isolated as the fault alone")
    return lines


def _summary(res: DamadicsIsolationResult) -> list[str]:
    lines = ["per fault: scenarios, isolated at t_hor, mean r_ti"]
    for k, e in res.per_fault().items():
        lines.append(
            f"  {k:<5}{e['group']:<22}{e['scenarios']:>3}{e['isolated']:>4}  "
            f"rate {e['isolation_rate']:.2f}  r_ti {e['r_ti']:.3f}"
        )
    names, c = res.confusion()
    w = max(len(f"DGN{i} {n}") for i, n in enumerate(names)) + 2
    lines.append(
        "confusion (scenarios; rows: the fault's diagnosis, columns: the decision at t_hor)"
    )
    lines.append(" " * w + "".join(f"{f'DGN{i}':>6}" for i in range(len(names))))
    for i, n in enumerate(names):
        cells = "".join(f"{(str(v) if v else '.'):>6}" for v in c[i])
        lines.append(f"{f'DGN{i} ' + n:<{w}}" + cells)
    return lines


def format_isolation(res: DamadicsIsolationResult) -> str:
    """The 44-row isolation table, the groups and the summary."""
    lines = [
        f"DAMADICS Step I isolation on actuator {res.actuator} (simulated), seed {res.seed}, "
        f"false-alarm rate {res.false_alarm_rate:g}, off-delay {res.hold} s, "
        f"posteriors pooled over {res.memory} s",
        f"{'fault':<6}{'mode':<10}{'strength':>8}  {'det':<4}{'isolated as':<22}"
        f"{'verdict':<10}{'t_it s':>7}{'r_fi':>7}{'r_ti':>7}{'r_mi':>7}{'f_si':>7}",
    ]
    for r in res.rows:
        s, ix = r.detection.scenario, r.isolation
        lines.append(
            f"{s.fault:<6}{s.mode:<10}{s.strength:>8g}  "
            f"{'yes' if r.detection.indices.detected else 'no':<4}{r.isolated_as:<22}"
            f"{r.verdict:<10}{_fmt(ix.t_it, '.0f'):>7}{ix.r_fi:>7.3f}{ix.r_ti:>7.3f}"
            f"{_fmt(ix.r_mi, '.3f'):>7}{_fmt(ix.f_si, '.3f'):>7}"
            + (f"  physical: {_phys(r)}" if r.physical is not None else "")
        )
    c = res.counts()
    lines.append(
        f"{c['detected']} of {c['scenarios']} detected; isolated (true at t_hor) "
        f"{c['isolated']}: {c['correct']} as the fault alone, {c['in_group']} in its group; "
        f"{c['wrong']} wrong; {c['in_dgn0']} of a fault in DGN0; r_fi = 0 in "
        f"{c['r_fi_zero']} of {c['scenarios'] - c['in_dgn0']}; {res.seconds:.1f} s"
    )
    return "\n".join([*lines, *_groups(res), *_physical(res), *_summary(res)])


def run_isolation(args: argparse.Namespace) -> int:
    """Run the isolation and print its table (or JSON)."""

    def progress(i: int, n: int, label: str) -> None:
        if label == "training":
            info(args, f"training the detector on healthy simulated {args.actuator} data")
        elif label.startswith("training fault"):
            if i == 0:
                info(args, f"simulating {n} training faults for the signature classifier")
        elif label == "physical validation":
            info(args, "validating the physical ranking on training faults of each group")
        elif i < n:
            info(args, f"[{i + 1}/{n}] {label}")

    res = isolate_damadics(
        args.actuator,
        seed=args.seed,
        false_alarm_rate=args.false_alarm_rate,
        progress=progress,
        hold=args.hold,
        physical=args.physical,
    )
    print(dumps(res.to_dict()) if args.json else format_isolation(res))
    return 0
