"""Result tables the commands print: the reproduced Table 1 and the small-fault study, and
the order search and cross-validation curve of ``train``.

Shared by ``reproduce`` and ``demo``; like :mod:`._common`, a module that command
modules import, never another command's module.
"""

from __future__ import annotations

from typing import Any

from ..evaluation import SmallFaultsResult, Table1Result

__all__ = [
    "SETUP_TEXT",
    "format_curve",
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
