"""Result tables the commands print: the reproduced Table 1, the small-fault study and the
diagnosis trials, and the order search and cross-validation curve of ``train``.

Shared by ``reproduce`` and ``demo``; like :mod:`._common`, a module that command
modules import, never another command's module.
"""

from __future__ import annotations

from typing import Any

from ..diagnosis import DiagnosisTrials, kind_confusion, kind_table
from ..evaluation import SmallFaultsResult, Table1Result

__all__ = [
    "SETUP_TEXT",
    "format_curve",
    "format_diagnosis_trials",
    "format_orders",
    "format_small_faults",
    "format_table1",
]


#: The paper's simulated valve, as the reproduced tables describe it.
SETUP_TEXT = (
    "the paper's valve (Ts 2 s, Tc 1 s, Coulomb friction 5 %, 20..100 kPa, dt 0.1 s, "
    "position noise std 0.002)"
)


def _pct(r: Any) -> str:
    return f"{100 * r.value:5.1f} % ({100 * r.low:5.1f}-{100 * r.high:5.1f})"


def format_table1(res: Table1Result) -> str:
    """The reproduced Table 1 as text."""
    far = res.one_class["false_alarm_rate"]
    head = (
        f"{'fault':<22}{'trials':>7}  {'sigmoid classifier':<24}{'common threshold':<24}"
        f"{f'one-class ({100 * far:g} % FA)':<24}{'paper':>6}"
    )
    lines = [
        f"Table 1: success rate of fault detection on {SETUP_TEXT}; seed {res.seed}",
        "",
        head,
        "-" * len(head),
    ]
    for r in res.rows:
        paper = f"{100 * r.paper:.0f} %" if r.paper == r.paper else "-"
        lines.append(
            f"{r.label:<22}{r.trials:>7}  {_pct(r.classifier):<24}{_pct(r.threshold):<24}"
            f"{_pct(r.one_class):<24}{paper:>6}"
        )
    p = res.predictor
    nrmse = p.get("validation_nrmse")
    lines += [
        "",
        "success rate = correct verdicts / trials (half normal, half faulty), 95 % Wilson "
        "interval in brackets",
        f"classifier and common threshold trained on {res.train_trials} separate trials per "
        f"fault; one-class rule calibrated on {res.one_class['calibration_windows']} healthy "
        f"trials only (threshold E_r > {res.one_class['threshold']:.4g})",
        f"predictor: {p.get('n_sigmoids')} sigmoid units"
        + (f", validation free-run NRMSE {nrmse:.4f}" if nrmse is not None else "")
        + (f", trained in {p['train_time_s']:.1f} s" if "train_time_s" in p else "")
        + (f" (seed {p['seed']})" if "seed" in p else ""),
    ]
    return "\n".join(lines)


def format_small_faults(res: SmallFaultsResult) -> str:
    """The small-fault table as text."""
    oc = res.one_class
    head = f"{'fault':<22}{'faulty trials':>14}  {'detection rate':<21}"
    how = (
        f"at most {100 * oc['false_alarm_rate']:g} % false alarms with "
        f"{100 * oc['confidence']:g} % confidence"
        if oc.get("confidence")
        else f"{100 * oc['false_alarm_rate']:g} % false alarms on average"
    )
    lines = [
        f"Small faults, one-class rule calibrated to {how} (statistic: {oc['statistic']}); "
        f"{SETUP_TEXT}; seed {res.seed}",
        "",
        head,
        "-" * len(head),
    ]
    for r in res.rows:
        lines.append(f"{r.label:<22}{r.detection.n:>14}  {_pct(r.detection)}")
    fa = res.false_alarm
    lo, hi = oc["false_alarm_rate_interval"]
    lines += [
        "",
        f"false-alarm check: {fa.successes} of {fa.n} fresh healthy windows flagged = "
        f"{_pct(fa)} (target {100 * oc['false_alarm_rate']:g} %)",
        f"calibration: {oc['calibration_windows']} healthy trials, threshold rank "
        f"{oc['rank']}, E_r > {oc['threshold']:.4g}; this threshold's false-alarm rate lies "
        f"in {100 * lo:.2f}-{100 * hi:.2f} % with 95 % probability",
    ]
    return "\n".join(lines)


def format_orders(search: Any, chosen: Any) -> str:
    """The order search as a table, best first (the five best and the chosen)."""
    ranked = sorted(search, key=lambda t: t.validation_nrmse)
    lines = [
        f"order search ({len(search)} candidates, cheap fits; free-run validation NRMSE):",
        f"{'na':>4}{'nb':>4}{'nk':>4}{'n_du':>6}{'val NRMSE':>12}",
    ]
    pick = (chosen.na, chosen.nb, chosen.nk, chosen.n_du)
    for i, t in enumerate(ranked):
        if i >= 5 and t.orders != pick:
            continue
        mark = "  <- chosen" if t.orders == pick else ""
        lines.append(f"{t.na:>4}{t.nb:>4}{t.nk:>4}{t.n_du:>6}{t.validation_nrmse:>12.5f}{mark}")
    return "\n".join(lines)


def format_curve(curve: list[tuple[int, float, float]], chosen: int) -> str:
    """The cross-validation curve as a table, the chosen size marked."""
    lines = [f"{'N':>4}{'train NRMSE':>14}{'val NRMSE':>12}"]
    for n, a, b in curve:
        mark = "  <- chosen" if n == chosen else ""
        lines.append(f"{n:>4}{a:>14.5f}{b:>12.5f}{mark}")
    return "\n".join(lines)


_PROTOCOLS = {
    "onset": "the valve healthy at first, the fault beginning at a random sample of the "
    "first 160 diagnosed, its onset fitted",
    "throughout": "the fault acting from the first sample diagnosed",
    "ramp": "the fault ramping from the healthy valve at the record's first sample to full "
    "size at its last (100 samples of warm-up, then the diagnosed ones), onsets fitted as "
    "detect does; size scored at the last sample",
}


def _worst_p90(rows: list[dict[str, Any]], kind: str) -> str:
    p90 = [r["error"]["p90"] for r in rows if r["kind"] == kind and r["error"]["p90"] is not None]
    return f"{max(p90):.3f}" if p90 else "-"


def _valve_lines(res: DiagnosisTrials) -> list[str]:
    head = (
        f"{'valve':<14}{'Ts s':>6}{'Tc s':>6}{'F %':>6}{'noise %':>8}{'faulty trials':>15}"
        f"{'correct first':>15}{'in group':>10}{'friction p90 %':>16}{'offset p90 kPa':>16}"
        f"{'median s':>10}"
    )
    lines = [head, "-" * len(head)]
    for v in res.valves:
        h, rows, p = res.headline(v.name), res.table(v.name), v.params
        lines.append(
            f"{v.name:<14}{p.stroke_time_s:>6g}{p.time_constant_s:>6g}{100 * p.friction:>6g}"
            f"{100 * v.noise_std:>8g}{h['faulty_trials']:>15}{h['isolated']:>15.3f}"
            f"{h['isolated_in_group']:>10.3f}{_worst_p90(rows, 'friction'):>16}"
            f"{_worst_p90(rows, 'pressure_offset'):>16}{h['seconds_median']:>10.3f}"
        )
    h = res.headline()
    lines.append(
        f"{'all':<40}{h['faulty_trials']:>15}{h['isolated']:>15.3f}"
        f"{h['isolated_in_group']:>10.3f}{'':>32}{h['seconds_median']:>10.3f}"
    )
    return lines


def _kind_lines(res: DiagnosisTrials) -> list[str]:
    head = (
        f"{'fault kind':<17}{'trials':>7}{'correct first':>15}{'in group':>10}{'unknown':>9}"
        f"{'error median':>14}{'p90':>9}  {'unit':<13}{'95 % covered':>12}"
    )
    lines = [head, "-" * len(head)]
    for r in kind_table(res):
        med = "-" if r["error_median"] is None else f"{r['error_median']:.4f}"
        p90 = "-" if r["error_p90"] is None else f"{r['error_p90']:.4f}"
        cov = "-" if r["covered"] is None else f"{r['covered']:.2f}"
        lines.append(
            f"{r['kind']:<17}{r['trials']:>7}{r['isolated']:>15.3f}"
            f"{r['isolated_in_group']:>10.3f}{r['unknown']:>9.3f}{med:>14}{p90:>9}  "
            f"{r['unit'] or '':<13}{cov:>12}"
        )
    return lines


def _case_lines(res: DiagnosisTrials, valve: str) -> list[str]:
    head = (
        f"{'case':<26}{'trials':>7}{'correct first':>15}{'in group':>10}{'unknown':>9}"
        f"{'error median':>14}{'p90':>9}  {'unit':<13}{'95 % covered':>12}{'ramp':>7}"
    )
    lines = [head, "-" * len(head)]
    for r in res.table(valve):
        e = r["error"]
        med = "-" if e["median"] is None else f"{e['median']:.4f}"
        p90 = "-" if e["p90"] is None else f"{e['p90']:.4f}"
        cov = "-" if r["covered"] is None else f"{r['covered']:.2f}"
        ramp = "-" if r["kind"] == "healthy" else f"{r['ramp_chosen']:.2f}"
        lines.append(
            f"{r['case']:<26}{r['trials']:>7}{r['isolated']:>15.3f}"
            f"{r['isolated_in_group']:>10.3f}{r['unknown']:>9.3f}{med:>14}{p90:>9}  "
            f"{r['unit'] or '':<13}{cov:>12}{ramp:>7}"
        )
    return lines


def _ramp_lines(res: DiagnosisTrials) -> list[str]:
    head = (
        f"{'valve':<14}{'case':<28}{'trials':>7}{'correct first':>15}{'unknown':>9}"
        f"{'ramp':>6}{'size error median':>19}{'p90':>8}  {'unit':<12}"
        f"{'rate true':>10}{'rate error median':>19}{'p90':>8}  unit"
    )
    lines = [head, "-" * len(head)]
    rates = {(r.valve, r.case): r.rate_true for r in res.rows}
    for v in res.valves:
        for r in res.table(v.name):
            e, q = r["error"], r["rate_error"]
            lines.append(
                f"{v.name:<14}{r['case']:<28}{r['trials']:>7}{r['isolated']:>15.3f}"
                f"{r['unknown']:>9.3f}{r['ramp_chosen']:>6.2f}{e['median']:>19.4f}"
                f"{e['p90']:>8.4f}  {r['unit']:<12}{rates[(v.name, r['case'])]:>10.4g}"
                f"{q['median']:>19.4g}{q['p90']:>8.4g}  {r['unit']}/h"
            )
    return lines


def _confusion_lines(res: DiagnosisTrials) -> list[str]:
    c = kind_confusion(res)
    short = {"pressure_offset": "offset", "stroke_time": "stroke_t", "time_constant": "time_c",
             "sensor_bias": "bias", "sensor_gain": "gain"}  # fmt: skip
    cols = [short.get(k, k) for k in c["columns"]]
    lines = [f"{'true kind':<17}" + "".join(f"{k:>10}" for k in cols)]
    for kind, counts in zip(c["rows"], c["counts"], strict=True):
        cells = "".join(f"{n if n else '.':>10}" for n in counts)
        lines.append(f"{kind:<17}{cells}")
    return lines


def format_diagnosis_trials(res: DiagnosisTrials, protocol: str) -> str:
    """The diagnosis trials as text: per valve, per fault kind, and the confusion matrix."""
    st = res.settings
    if protocol == "ramp":
        return _format_ramp_trials(res)
    lines = [
        f"Diagnosis trials: {st['trials']} per valve of every fault case, seed {st['seed']}; "
        f"{st['segment']} samples diagnosed at {st['dt']:g} s per faulty record, "
        f"{_PROTOCOLS[protocol]}; the healthy valve identified on a fresh "
        f"{st['train']}-sample record per trial",
        "",
        "per valve (the eight headline faulty cases: friction x2 and x1.5, offsets -8, -5, "
        "-2.5, +5 kPa, stroke time x1.5, sensor bias +2 %):",
        *_valve_lines(res),
        "",
        f"{res.valves[0].name} valve, per case:",
        *_case_lines(res, res.valves[0].name),
        "",
        "per fault kind, all valves and sizes (size error |estimate - truth| of the correct "
        "kind's hypothesis, in its unit):",
        *_kind_lines(res),
        "",
        "confusion (trials; rows: true kind, columns: top-ranked kind, or unknown):",
        *_confusion_lines(res),
        "",
        "correct first: the correct kind ranked first and not 'unknown fault'; in group: the "
        "correct kind among those the record cannot tell from the best (probability at least "
        "1/20 of the best's); ramp: share of trials in which the correct kind's hypothesis is "
        "the ramp (a fault changing in time) rather than a constant fault",
    ]
    return "\n".join(lines)


def _format_ramp_trials(res: DiagnosisTrials) -> str:
    st = res.settings
    lines = [
        f"Ramping-fault trials: {st['trials']} per valve of every ramp case, seed {st['seed']}; "
        f"{st['segment']} samples diagnosed at {st['dt']:g} s per faulty record, "
        f"{_PROTOCOLS['ramp']}; the healthy valve identified on a fresh {st['train']}-sample "
        "record per trial",
        "",
        "per valve (friction x2, offsets -5 and +5 kPa, stroke time x1.5, each ramped):",
        *_valve_lines(res),
        "",
        "per case (size error |estimate - truth| at the last sample; rate error "
        "|estimate - truth|, a constant fault's rate counted as 0):",
        *_ramp_lines(res),
        "",
        "per fault kind, all valves:",
        *_kind_lines(res),
        "",
        "correct first: the correct kind ranked first and not 'unknown fault'; ramp: share of "
        "trials in which the correct kind's hypothesis is the ramp",
    ]
    return "\n".join(lines)
