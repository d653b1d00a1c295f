"""``valvewatch model-info``: what a model file holds, in the form of ``inspect``."""

from __future__ import annotations

import argparse
import json
import textwrap
from typing import Any

from .._words import plural
from ..model import ValveModel, model_facts

__all__ = ["add_parser", "model_facts", "run"]


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "model-info",
        help="show what a model file holds: data mapping, training record, network, detector",
        description=textwrap.dedent(
            """\
            Read MODEL (checked field by field, as every command does) and print its
            facts: the data mapping that 'detect' and 'predict' read new records with
            (columns, units, ranges, time column, sample time, resampling), the records
            it was trained and validated on, the regressor orders and the number of
            sigmoid units, the training and validation errors, the calibrated detector
            (rule, threshold, window, false-alarm rate), the healthy valve's physical
            parameters identified at training (friction, stroke time, time constant,
            input offset, with 95 %% intervals) and the release that wrote it."""
        ),
        epilog=textwrap.dedent(
            """\
            examples:
              valvewatch model-info valve.json
              valvewatch model-info valve.json --json"""
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "model",
        metavar="MODEL",
        help="model file written by 'valvewatch train', or a residual bank file (train "
        "--residual): the bank's rule and each member's facts",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return ",".join(_fmt(x) for x in v)
    return "(none)" if v is None else str(v)


def _mapping_lines(m: dict[str, Any] | None) -> list[str]:
    """The data mapping: columns, ranges, reading options and the records."""
    lines: list[str] = []
    if m is None:
        lines.append("data mapping: none stored (an older file, or a model fitted from arrays);")
        lines.append("  records are read with the command's options and their defaults")
    else:
        ro = m["read_options"]
        lo, hi = ro["input_range"]
        lines.append("data mapping (used by detect and predict unless an option overrides it):")
        lines.append(
            f"  input   column {m['input_name']!r} (option {_fmt(ro['input_col'])}), "
            f"{lo:g}..{hi:g} {m['input_unit']} = 0..1"
        )
        olo, ohi = ro["output_range"] or (0.0, 1.0)
        lines.append(
            f"  output  column {m['output_name']!r} (option {_fmt(ro['output_col'])}), "
            f"{olo:g}..{ohi:g} {m['output_unit']} = 0..1 of stroke"
        )
        for i, e in enumerate(m.get("extra_inputs", ())):
            lo_e, hi_e = e["range"]
            how = "given" if e["range_given"] else "the training record's span"
            lines.append(
                f"  input {i + 2} column {e['name']!r} (option {_fmt(e['column'])}), "
                f"{lo_e:g}..{hi_e:g} {e['unit']} = 0..1 ({how}); an extra measured input"
            )
        lines.append(f"  time    column {_fmt(ro['time_col'])}, sample time {ro['dt']:g} s")
        others = {
            k: v
            for k, v in ro.items()
            if k not in ("input_col", "output_col", "time_col", "input_range", "output_range")
            and k != "dt"
            and v not in (None, (), [])
        }
        lines.append("  reading " + ", ".join(f"{k} {_fmt(v)}" for k, v in others.items()))
        for role in ("train", "validation"):
            r = m[role]
            if r is not None:
                when = f", {r['start_time']} .. {r['end_time']}" if r["start_time"] else ""
                lines.append(
                    f"  {role:<11}{r['samples']} samples of {r['file']}, "
                    f"{r['start_s']:g}..{r['end_s']:g} s{when}"
                )
    return lines


def _network_lines(n: dict[str, Any]) -> list[str]:
    """The network: orders, regressors, size."""
    extra = "".join(
        f", u{i + 2} nb={e['nb']} nk={e['nk']}" for i, e in enumerate(n["extra_inputs"])
    )
    return [
        f"network: na={n['na']} nb={n['nb']} nk={n['nk']} n_du={n['n_du']}{extra} (max lag "
        f"{n['max_lag']}; regressors {', '.join(n['regressors'])}), N = {n['n_sigmoids']} "
        f"sigmoid units, {plural(n['members'], 'member')}, {n['parameters']} parameters"
    ]


def _fit_lines(f: dict[str, Any]) -> list[str]:
    """The training summary."""
    lines: list[str] = []
    fit = f["fit"]
    if fit is None:
        lines.append("fit: no complete training summary in the file")
    else:
        lines.append(
            f"fit: {fit.get('n_train')} training samples in {fit.get('train_segments')} "
            f"segment(s), {fit.get('n_val')} validation samples ({fit.get('validation')}); "
            f"seed {_fmt(fit.get('seed'))}"
        )
        lines.append(
            f"  free-run NRMSE train {fit['train_nrmse']:.5f}, validation "
            f"{fit['validation_nrmse']:.5f} (fit {fit['validation_fit_pct']:.2f} %); "
            f"{'stable' if fit.get('stable') else 'did not pass the stability check'}; "
            f"trained in {f['fit_seconds']:.2f} s"
        )
    return lines


def _detector_lines(d: dict[str, Any] | None) -> list[str]:
    """The calibrated detector, if any."""
    lines: list[str] = []
    if d is None:
        lines.append("detector: none calibrated")
    else:
        far = d.get("false_alarm_rate")
        rate = "" if far is None else f", calibrated to {100 * far:g} % false alarms"
        on = d.get("calibration_windows")
        if d.get("rule") == "tolerance" and d.get("method") == "model":
            basis = (
                f" from a model of {d.get('held_out_samples')} held-out samples and "
                f"{d.get('references')} reference fits"
            )
        else:
            basis = f" on {on} healthy windows" if on else ""
        lines.append(
            f"detector: {d.get('rule')} rule, {d.get('statistic') or 'score'} above "
            f"{_fmt(d.get('threshold'))} over {_fmt(d.get('window'))}-sample windows{rate}"
            + basis
            + (f" at dt {d['dt']:g} s" if d.get("dt") else "")
        )
    return lines


def _physical_lines(f: dict[str, Any]) -> list[str]:
    """The healthy valve's physical fit, or why there is none."""
    if f["physical"] is None:
        why = f["physical_note"] or "not stored (a model trained before diagnosis existed)"
        return [f"healthy valve (physical model): {why}"]
    from ..diagnosis import PhysicalFit  # scipy and numba: only for a model that has a fit

    return [f"healthy valve (physical model): {PhysicalFit.from_dict(f['physical']).describe()}"]


def _text(f: dict[str, Any]) -> str:
    lines = [
        f"{f['model']}: valvewatch model, format {f['format_version']}, written by "
        f"valvewatch {f['package_version'] or '(unknown)'}"
    ]
    lines += _mapping_lines(f["data_mapping"])
    lines += _network_lines(f["network"])
    lines += _fit_lines(f)
    lines += _detector_lines(f["detector"])
    lines += _physical_lines(f)
    return "\n".join(lines)


def _bank_facts(valve: ValveModel, path: str) -> dict[str, Any]:
    """A residual bank's facts: the bank's rule and each member's model facts."""
    bank = valve.bank
    assert bank is not None
    return {
        "bank": {
            "file": path,
            "residuals": list(bank.names),
            "false_alarm_rate": bank.false_alarm_rate,
            "false_alarm_rate_each": bank.rate_each,
            "combination": bank.combination,
            "window": bank.window,
        },
        "members": [
            {"name": m.name, "inputs": list(m.inputs), "facts": model_facts(m.model, path)}
            for m in bank.members
        ],
    }


def _bank_text(f: dict[str, Any]) -> str:
    b = f["bank"]
    lines = [
        f"residual bank {b['file']}: {len(b['residuals'])} residuals "
        f"({', '.join(b['residuals'])}); a window of {b['window']} samples is faulty when any "
        f"fires; each rule at {100 * b['false_alarm_rate_each']:g} % false alarms, the bank "
        f"at most {100 * b['false_alarm_rate']:g} % (Bonferroni)",
    ]
    for m in f["members"]:
        lines += ["", f"residual {m['name']} from {', '.join(m['inputs'])}:"]
        lines += ["  " + line if line else line for line in _text(m["facts"]).splitlines()]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    valve = ValveModel.load(args.model)
    if valve.is_bank:
        bank = _bank_facts(valve, args.model)
        print(json.dumps(bank, indent=1) if args.json else _bank_text(bank))
        return 0
    facts = model_facts(valve, args.model)
    print(json.dumps(facts, indent=1) if args.json else _text(facts))
    return 0
