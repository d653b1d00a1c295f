"""How much of ``src/valvewatch/cli/`` is logic the Python API cannot reach.

Usage: python benchmarks/cli_logic.py [--json]

Every function of the command-line package (module-level functions and the methods of
its classes; a function defined inside another counts as part of it) is parsed with
``ast``, its lines counted without its docstring (as ``tests/test_architecture.py``
counts them), and given one of four categories by :data:`CATEGORIES`, a table written
by reading each function:

- ``parser``: argument-parser tables (``add_parser``, ``add_argument`` lists) and the
  argparse value types;
- ``formatting``: text, JSON, CSV or files built from the library's results, printing;
- ``glue``: turning the options into a typed library call, checking output paths,
  translating errors;
- ``LOGIC``: computation or decisions the Python API has no function for (joining
  records, choosing a rule, deriving time axes, sizing, numeric work, validation rules
  not in ``valvewatch._validation``): what a Python user would have to re-implement
  to get the command's answer.

The script fails (exit status 1, naming them) when a function is in the source but not
in the table, or in the table but no longer in the source, so the table cannot go
stale. ``tests/test_cli_logic.py`` runs that check.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = ROOT / "src" / "valvewatch" / "cli"
KINDS = ("parser", "formatting", "glue", "LOGIC")

P, F, G, L = KINDS

#: ``module.function`` (``module.Class.method``) -> its category. A LOGIC function's
#: entry says why it is logic (and, for one that stays, why it stays).
CATEGORIES: dict[str, str] = {
    # __init__: the lazy command table, main's error translation
    "__init__._Commands.__init__": P,
    "__init__._Commands.add_command": P,
    "__init__._Commands.add_parser": P,
    "__init__._Commands.load": P,
    "__init__._Commands.__call__": P,
    "__init__.build_parser": P,
    "__init__._Version.__init__": P,
    "__init__._Version.__call__": P,
    "__init__._accept_quiet": P,
    "__init__.main": G,
    "__init__._sigterm_as_interrupt": G,
    "__init__.one_blas_thread": G,
    "__init__.run": G,
    # alarms
    "_alarms.add_parser": P,
    "_alarms._parse": G,
    "_alarms.run": G,
    "_alarms._details": F,
    "_alarms._all": F,
    # option value types
    "_args.VWArgumentParser.format_help": P,
    "_args.VWArgumentParser.error": P,
    "_args.positive_int": P,
    "_args.nonneg_int": P,
    "_args.finite_float": P,
    "_args.positive_float": P,
    "_args.nonneg_float": P,
    "_args.fraction": P,
    "_args.even_int": P,
    "_args.open_fraction": P,
    "_args.value_range": P,
    "_args.delimiter_text": P,
    "_args.text_list": P,
    # benchmark damadics
    "_benchmark.add_parser": P,
    "_benchmark._fmt": F,
    "_benchmark.format_damadics": F,
    "_benchmark._write_record": F,
    "_benchmark.run_damadics": G,
    "_certificate.add_parser": P,
    "_certificate.run": G,
    "_common.ne107_label": F,
    "_damadics_isolation._fmt": F,
    "_damadics_isolation._phys": F,
    "_damadics_isolation._groups": F,
    "_damadics_isolation._physical": F,
    "_damadics_isolation._summary": F,
    "_damadics_isolation.format_isolation": F,
    "_damadics_isolation.run_isolation": G,
    # data options
    "_data_options.GivenStore.__call__": P,
    "_data_options.add_data_options": P,
    "_data_options.read_options": G,
    "_data_options._shown": F,
    "_data_options.mapped_options": G,
    "_data_options.load_record": G,
    # demo
    "_demo.add_parser": P,
    "_demo._check_out_dir": G,
    "_demo._write_record": F,
    "_demo._write_files": F,
    "_demo.run_live": G,
    "_demo.run": G,
    # detect
    "_detect.add_parser": P,
    "_detect._choose_rule": G,
    "_detect.rms_basis": F,
    "_detect._when": F,
    "_detect._report": F,
    "_detect.routine_lines": F,
    "_detect.write_windows": F,
    "_detect._json_output": F,
    "_detect.run": G,
    # detect with a residual bank
    "_detect_bank._check_options": G,
    "_detect_bank.bank_results": G,
    "_detect_bank._summary": F,
    "_detect_bank._when": F,
    "_detect_bank._table": F,
    "_detect_bank.run_bank": G,
    # docs
    "_docs.add_parser": P,
    "_docs.docs_folder": G,
    "_docs.pages": G,
    "_docs.title_of": F,
    "_docs.run": F,
    # extra inputs
    "_extra_inputs._columns": P,
    "_extra_inputs._lags": P,
    "_extra_inputs.add_extra_input_options": P,
    "_extra_inputs._note_outside": F,
    "_extra_inputs.extra_for_model": G,
    # error messages said as options
    "_flags.flag_of": G,
    "_flags.command_flags": G,
    "_flags.flag_message": G,
    # fleet
    "_fleet._run_options": P,
    "_fleet.add_parser": P,
    "_fleet._info": F,
    "_fleet._manifest": G,
    "_fleet._fmt_time": F,
    "_fleet.format_summary": F,
    "_fleet._nat": F,
    "_fleet._secs": F,
    "_fleet._simulate": G,
    "_fleet._report": G,
    "_fleet.run": G,
    "_fleet._loop_check": G,
    "_fleet._summary": F,
    "_fleet.format_loops": F,
    # history
    "_history.add_parser": P,
    "_history._compact": G,
    "_history._iso": F,
    "_history._diagnosis": F,
    "_history.run": F,
    # inspect
    "_inspect.add_parser": P,
    "_inspect._signal_line": F,
    "_inspect.run": F,
    "_limit_option.limit_arg": P,
    "_limit_option.add_limit_option": P,
    # loop-check
    "_loop_check.add_parser": P,
    "_loop_check._read": G,
    "_loop_check._lines": F,
    "_loop_check.run": G,
    # simulate --loop
    "_loop_simulate._pair": P,
    "_loop_simulate._time_size": P,
    "_loop_simulate._amp_period": P,
    "_loop_simulate._stretch": P,
    "_loop_simulate._integral_time": P,
    "_loop_simulate._loop_types": P,
    "_loop_simulate.add_loop_options": P,
    "_loop_simulate._add_process_options": P,
    "_loop_simulate._add_schedule_options": P,
    "_loop_simulate._add_historian_options": P,
    "_loop_simulate._process": G,
    "_loop_simulate._controller": G,
    "_loop_simulate._valve": G,
    "_loop_simulate._specs": G,
    "_loop_simulate.run_loop": G,
    # model-info
    "_model_info.add_parser": P,
    "_model_info._fmt": F,
    "_model_info._mapping_lines": F,
    "_model_info._network_lines": F,
    "_model_info._fit_lines": F,
    "_model_info._detector_lines": F,
    "_model_info._physical_lines": F,
    "_model_info._text": F,
    "_model_info._bank_facts": F,
    "_model_info._bank_text": F,
    "_model_info.run": G,
    # monitor
    "_monitor.add_parser": P,
    "_monitor._dashboard": G,
    "_monitor._write_example": F,
    "_monitor.status_lines": F,
    "_monitor._watch_status": F,
    "_monitor.run": G,
    # output files, progress
    "_output.check_output_path": G,
    "_output._same_file": G,
    "_output.info": F,
    "_output.progress": F,
    # predict
    "_predict.add_parser": P,
    "_predict._old_file_ranges": G,
    "_predict.run": G,
    # reproduce
    "_reproduce._warmup": P,
    "_reproduce._common": P,
    "_reproduce.add_parser": P,
    "_reproduce.get_predictor": G,
    "_reproduce._json_out": G,
    "_reproduce._write_json": F,
    "_reproduce._check_counts": G,
    "_reproduce.run_table1": G,
    "_reproduce.run_small_faults": G,
    "_reproduce._png": G,
    "_reproduce.run_fig3": G,
    "_reproduce.run_fig5": G,
    "_reproduce.run_diagnosis": G,
    # serve
    "_serve.add_parser": P,
    "_serve._shift_report": G,
    "_serve._local_zone": G,
    "_serve.run": G,
    # sim-plant
    "_simplant.add_parser": P,
    "_simplant._users": P,
    "_simplant._clock_steps": P,
    "_simplant._write_example": F,
    "_simplant.settings_of": G,
    "_simplant.run": G,
    # simulate
    "_simulate.add_parser": P,
    "_simulate._fault_arg": P,
    "_simulate._input_signal": G,
    # the three fault options in one list; valve.simulate refuses a kind twice itself,
    # this says it in the options' words
    "_simulate._faults": G,
    # ValveParams from the options, simulate, the file (the input as pressure: one line
    # of the valve's own input_low_kpa and input_span_kpa), what it wrote
    "_simulate.run": G,
    # tables of reproduce and demo
    "_tables._pct": F,
    "_tables.format_table1": F,
    "_tables.format_small_faults": F,
    "_tables.format_orders": F,
    "_tables.format_curve": F,
    "_tables._worst_p90": F,
    "_tables._valve_lines": F,
    "_tables._kind_lines": F,
    "_tables._case_lines": F,
    "_tables._ramp_lines": F,
    "_tables._confusion_lines": F,
    "_tables.format_diagnosis_trials": F,
    "_tables._format_ramp_trials": F,
    # train
    "_train.order_arg": P,
    "_train.sigmoids_arg": P,
    "_train.grid_arg": P,
    "_train.add_parser": P,
    "_train.settings_of": G,
    "_train._progress": G,
    "_train._validation": G,
    "_train.fit_from_args": G,
    "_train._describe": F,
    "_train.run": F,
    # train --residual
    "_train_bank.residual_arg": P,
    "_train_bank.column_range_arg": P,
    "_train_bank.add_bank_options": P,
    "_train_bank.bank_spec": G,
    "_train_bank._member_line": F,
    "_train_bank.run_bank": G,
    # training records
    # user
    "_user.add_parser": P,
    "_user._read_secret": G,
    "_user.run": G,
}


def code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of a function without its docstring."""
    n = (node.end_lineno or node.lineno) - node.lineno + 1
    first = node.body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
        if isinstance(first.value.value, str):
            n -= (first.end_lineno or first.lineno) - first.lineno + 1
    return n


def functions(folder: Path = CLI) -> dict[str, int]:
    """``module.function`` (``module.Class.method``) -> its lines, for every module."""
    found: dict[str, int] = {}
    for path in sorted(folder.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                found[f"{path.stem}.{node.name}"] = code_lines(node)
            elif isinstance(node, ast.ClassDef):
                for item in node.body:
                    if isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef):
                        found[f"{path.stem}.{node.name}.{item.name}"] = code_lines(item)
    return found


def mismatch(found: dict[str, int], table: dict[str, str] = CATEGORIES) -> list[str]:
    """What the table and the source disagree on: unclassified and vanished functions."""
    return [f"not classified: {k}" for k in sorted(set(found) - set(table))] + [
        f"classified but not in the source: {k}" for k in sorted(set(table) - set(found))
    ]


def measure(found: dict[str, int], table: dict[str, str] = CATEGORIES) -> dict[str, object]:
    """Functions and lines per category, and the LOGIC functions by size."""
    lines: dict[str, int] = defaultdict(int)
    count: dict[str, int] = defaultdict(int)
    for name, n in found.items():
        lines[table[name]] += n
        count[table[name]] += 1
    logic = sorted(((k, n) for k, n in found.items() if table[k] == L), key=lambda t: -t[1])
    return {
        "files": len(list(CLI.glob("*.py"))),
        "file_lines": sum(len(p.read_text().splitlines()) for p in CLI.glob("*.py")),
        "functions": len(found),
        "per_category": {k: {"functions": count[k], "lines": lines[k]} for k in KINDS},
        "logic": [{"function": k, "lines": n} for k, n in logic],
    }


def format_table(m: dict[str, object]) -> str:
    per = m["per_category"]
    assert isinstance(per, dict)
    total = sum(v["lines"] for v in per.values())
    out = [
        f"src/valvewatch/cli: {m['files']} modules, {m['file_lines']} lines, "
        f"{m['functions']} functions ({total} lines without docstrings)",
        f"{'category':<12}{'functions':>10}{'lines':>8}{'share':>8}",
    ]
    for k in KINDS:
        v = per[k]
        out.append(f"{k:<12}{v['functions']:>10}{v['lines']:>8}{100 * v['lines'] / total:>7.1f}%")
    out.append("LOGIC functions:")
    logic = m["logic"]
    assert isinstance(logic, list)
    out += [f"  {e['lines']:>4}  {e['function']}" for e in logic]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    found = functions()
    bad = mismatch(found)
    if bad:
        print("\n".join(bad), file=sys.stderr)
        return 1
    m = measure(found)
    print(json.dumps(m, indent=1) if args.json else format_table(m))
    return 0


if __name__ == "__main__":
    sys.exit(main())
