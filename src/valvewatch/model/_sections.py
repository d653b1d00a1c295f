"""Reading a model file's other sections, each field checked: the analysis table, the
size curve, the training summary, the detector and the estimator's parameters."""

from __future__ import annotations

import math
from typing import Any

from ._analysis import AnalysisResult, FamilyShare
from ._fields import _is_int, _is_number, _path, _Reader
from ._layout import LIMITS


def _read_analysis(r: _Reader, an: Any) -> AnalysisResult | None:
    if an is None:
        return None
    r.obj(an, "analysis")
    rows_d = r.get(an, "rows", "analysis")
    if not isinstance(rows_d, list) or len(rows_d) > 100:
        raise r.bad("analysis.rows", "a list of at most 100 family rows", rows_d)
    rows = []
    for i, row in enumerate(rows_d):
        w = f"analysis.rows[{i}]"
        r.obj(row, w)
        fam = r.get(row, "family", w)
        if not (isinstance(fam, str) and len(fam) <= 100):
            raise r.bad(f"{w}.family", "a family name", fam)
        share = r.number(row, "share", w)
        wshare = r.number(row, "weight_share", w)
        for key, v in (("share", share), ("weight_share", wshare)):
            if not 0 <= v <= 1:
                raise r.bad(f"{w}.{key}", "a fraction 0..1", v)
        rows.append(
            FamilyShare(
                family=fam,
                units=r.integer(row, "units", w),
                selected=r.integer(row, "selected", w),
                share=share,
                weight_share=wshare,
            )
        )
    dom = r.get(an, "dominant", "analysis")
    if not (isinstance(dom, list) and all(isinstance(x, str) and len(x) <= 100 for x in dom)):
        raise r.bad("analysis.dominant", "a list of family names", dom)
    measure = an.get("measure", AnalysisResult.measure)
    if not (isinstance(measure, str) and len(measure) <= 200):
        raise r.bad("analysis.measure", "a text", measure)
    return AnalysisResult(
        rows=tuple(rows),
        dominant=tuple(dom),
        explained=r.number(an, "explained", "analysis"),
        threshold=r.number(an, "threshold", "analysis"),
        measure=measure,
    )


def _read_curve(r: _Reader, curve: Any) -> list[tuple[int, float, float]]:
    if not isinstance(curve, list) or len(curve) > 10000:
        raise r.bad("cv_curve", "a list of [N, train_error, val_error]", curve)
    out = []
    for i, p in enumerate(curve):
        w = f"cv_curve[{i}]"
        if not (isinstance(p, list) and len(p) == 3):
            raise r.bad(w, "[N, train_error, val_error]", p)
        if not (_is_int(p[0]) and 0 <= p[0] <= LIMITS["n_sigmoids"]):
            raise r.bad(f"{w}[0]", "a number of sigmoid units", p[0])
        for j in (1, 2):
            if not (_is_number(p[j]) and p[j] >= 0):
                raise r.bad(f"{w}[{j}]", "a finite NRMSE >= 0", p[j])
        out.append((int(p[0]), float(p[1]), float(p[2])))
    return out


#: Types of the training summary's fields (``FitResult``); other keys are notes.
_TRAINING_FIELDS: dict[str, tuple[str, ...]] = {
    "n_train": ("count",),
    "n_train_offered": ("count", "null"),
    "n_val": ("count",),
    "train_segments": ("count",),
    "validation": ("text",),
    "seed": ("count", "null"),
    "train_nrmse": ("error",),
    "validation_nrmse": ("error",),
    "val_nrmse": ("error",),
    "validation_fit_pct": ("number",),
    "val_fit_pct": ("number",),
    "n_members": ("count",),
    "best_single_validation_nrmse": ("error",),
    "best_single_val_nrmse": ("error",),
    "stable": ("bool",),
    "max_abs_output_slope": ("error",),
    "lm_status": ("text",),
    "lm_iterations": ("count",),
    "chosen_start": ("count",),
    "n_starts": ("count",),
    "n_lm_fits": ("count",),
    "cv_tol": ("error",),
}
_KINDS = {
    "count": (lambda v: _is_int(v) and 0 <= v <= 10**12, "an integer >= 0"),
    "text": (lambda v: isinstance(v, str) and len(v) <= 10000, "a text"),
    "null": (lambda v: v is None, "null"),
    "error": (lambda v: _is_number(v) and v >= 0, "a finite number >= 0"),
    "number": (_is_number, "a finite number"),
    "bool": (lambda v: isinstance(v, bool), "true or false"),
}


def _check_kinds(r: _Reader, v: Any, kinds: tuple[str, ...], path: str) -> None:
    if not any(_KINDS[k][0](v) for k in kinds):
        raise r.bad(path, " or ".join(_KINDS[k][1] for k in kinds), v)


def _read_training(r: _Reader, tr: Any) -> dict[str, Any]:
    if tr is None:
        return {}
    r.obj(tr, "training")
    for key, kinds in _TRAINING_FIELDS.items():
        if key in tr:
            _check_kinds(r, tr[key], kinds, f"training.{key}")
    if "seconds" in tr:
        sec = r.obj(tr["seconds"], "training.seconds")
        for key in ("analysis", "sweep", "final", "total"):
            if key in sec:
                _check_kinds(r, sec[key], ("error",), f"training.seconds.{key}")
        fits = sec.get("lm_fits", [])
        if not isinstance(fits, list):
            raise r.bad("training.seconds.lm_fits", "a list of times", fits)
        for i, t in enumerate(fits):
            _check_kinds(r, t, ("error",), f"training.seconds.lm_fits[{i}]")
    _finite(r, tr, "training")
    return tr


#: Fields of a stored detector, when present: check and what it wants.
_DETECTOR_FIELDS: dict[str, tuple[Any, str]] = {
    "rule": (lambda v: isinstance(v, str) and 0 < len(v) <= 100, "a rule name"),
    "threshold": (lambda v: _is_number(v) and 0 < v <= 1e12, "a positive finite number"),
    "false_alarm_rate": (lambda v: _is_number(v) and 0 < v < 1, "a fraction in (0, 1)"),
    "expected_false_alarm_rate": (lambda v: _is_number(v) and 0 <= v <= 1, "a fraction 0..1"),
    "confidence": (lambda v: v is None or (_is_number(v) and 0 < v < 1), "null or a fraction"),
    "calibration_windows": (lambda v: _is_int(v) and v >= 1, "an integer >= 1"),
    "rank": (lambda v: _is_int(v) and v >= 1, "an integer >= 1"),
    "window": (lambda v: _is_int(v) and 2 <= v <= 10**8, "an integer 2..1e8"),
    "restart": (lambda v: v in ("segment", "window"), "'segment' or 'window'"),
    "calibration_step": (lambda v: v is None or (_is_int(v) and v >= 1), "null or an integer >= 1"),
    "calibration_samples": (lambda v: v is None or (_is_int(v) and v >= 0), "null or a count"),
    "dt": (lambda v: v is None or (_is_number(v) and 1e-9 <= v <= 1e9), "null or seconds > 0"),
    "statistic": (lambda v: isinstance(v, str) and len(v) <= 100, "a statistic name"),
    "n_hidden": (lambda v: _is_int(v) and 0 <= v <= 1000, "an integer 0..1000"),
    "alpha": (lambda v: _is_number(v) and v >= 0, "a finite number >= 0"),
}


def _read_detector(r: _Reader, det: Any) -> dict[str, Any] | None:
    if det is None:
        return None
    r.obj(det, "detector")
    for key, (ok, wants) in _DETECTOR_FIELDS.items():
        if key in det and not ok(det[key]):
            raise r.bad(f"detector.{key}", wants, det[key])
    iv = det.get("false_alarm_rate_interval")
    if iv is not None and not (
        isinstance(iv, list) and len(iv) == 2 and all(_is_number(x) and 0 <= x <= 1 for x in iv)
    ):
        raise r.bad("detector.false_alarm_rate_interval", "two fractions [lo, hi]", iv)
    if det.get("rule") == "one-class":
        sc = det.get("scale", [1.0, 0.0])
        if not (isinstance(sc, list) and len(sc) == 2 and all(_is_number(x) for x in sc)):
            raise r.bad("detector.scale", "two finite numbers [a, b]", sc)
        if not 1e-300 < sc[0] <= 1e300:
            raise r.bad("detector.scale[0]", "a positive normal number", sc[0])
        for key in ("threshold", "false_alarm_rate", "calibration_windows", "rank"):
            if key not in det:
                raise r.fail(f"missing field 'detector.{key}'")
        if det["rank"] > det["calibration_windows"]:
            raise r.bad("detector.rank", "at most 'detector.calibration_windows'", det["rank"])
    sig = det.get("predictor_signature")
    if sig is not None and not (isinstance(sig, list) and len(sig) <= 10**6):
        raise r.bad("detector.predictor_signature", "a list of numbers", sig)
    _finite(r, det, "detector")
    return det


def _finite(r: _Reader, v: Any, path: str) -> None:
    """Every number under ``v`` finite (the free-form parts: notes, a rule's weights)."""
    stack = [(v, path)]
    while stack:
        x, p = stack.pop()
        if isinstance(x, float) and not math.isfinite(x):
            raise r.bad(p, "a finite number", x)
        if isinstance(x, dict):
            stack += [(val, _path(p, str(k))) for k, val in x.items()]
        elif isinstance(x, list):
            stack += [(val, f"{p}[{i}]") for i, val in enumerate(x)]


def _read_estimator(r: _Reader, est: Any) -> dict[str, Any]:
    if est is None:
        return {}
    r.obj(est, "estimator")
    for k, v in est.items():
        ok = v is None or isinstance(v, bool | str) or _is_number(v)
        ok = ok or (isinstance(v, list) and len(v) <= 1000 and all(_is_int(x) for x in v))
        if not ok:
            raise r.bad(f"estimator.{k}", "a number, a text, true/false, null or integers", v)
    if isinstance(est.get("sigmoid_grid"), list):
        est = {**est, "sigmoid_grid": tuple(est["sigmoid_grid"])}
    return est


def _section_header(r: _Reader, sec: Any, name: str, kind: str, versions: tuple[int, ...]) -> None:
    """A section of its own format: an object whose ``kind`` is ``kind`` and whose
    ``version`` is one this release reads."""
    r.obj(sec, name)
    if sec.get("kind") != kind:
        raise r.bad(f"{name}.kind", f"'{kind}'", sec.get("kind"))
    ver = sec.get("version")
    if not (_is_int(ver) and ver in versions):
        raise r.bad(
            f"{name}.version",
            f"a version this release reads ({', '.join(map(str, versions))})",
            ver,
        )


def _positive(v: Any) -> bool:
    return _is_number(v) and 0 < v <= 1e9


def _interval(v: Any) -> bool:
    return isinstance(v, list) and len(v) == 2 and all(map(_is_number, v)) and v[0] <= v[1]


#: Versions of the ``physical`` section read (``PHYSICAL_FIT_VERSION`` of the diagnosis).
_PHYSICAL_VERSIONS = (1,)
#: Fields of the ``physical`` section (``PhysicalFit``): check and what it wants.
_PHYSICAL_FIELDS: dict[str, tuple[Any, str]] = {
    "friction": (lambda v: _is_number(v) and 0 <= v <= 0.5, "a fraction of stroke 0..0.5"),
    "stroke_time_s": (_positive, "a positive number of seconds"),
    "time_constant_s": (_positive, "a positive number of seconds"),
    "offset": (lambda v: _is_number(v) and abs(v) <= 1, "a fraction of the input span -1..1"),
    "friction_se": (lambda v: _is_number(v) and v >= 0, "a finite number >= 0"),
    "stroke_time_se_s": (lambda v: _is_number(v) and v >= 0, "a finite number >= 0"),
    "time_constant_se_s": (lambda v: _is_number(v) and v >= 0, "a finite number >= 0"),
    "offset_se": (lambda v: _is_number(v) and v >= 0, "a finite number >= 0"),
    "friction_interval": (_interval, "two finite numbers [low, high], low <= high"),
    "stroke_time_interval_s": (_interval, "two finite numbers [low, high], low <= high"),
    "time_constant_interval_s": (_interval, "two finite numbers [low, high], low <= high"),
    "offset_interval": (_interval, "two finite numbers [low, high], low <= high"),
    "residual_rms": (_positive, "a positive fraction of stroke"),
    "n_samples": (lambda v: _is_int(v) and 1 <= v <= 10**12, "an integer >= 1"),
    "n_effective": (_positive, "a positive number"),
    "dt": (lambda v: _is_number(v) and 1e-9 <= v <= 1e9, "a positive number of seconds"),
    "input_low_kpa": (lambda v: _is_number(v) and abs(v) <= 1e6, "a pressure in kPa"),
    "input_high_kpa": (lambda v: _is_number(v) and abs(v) <= 1e6, "a pressure in kPa"),
}


def _read_physical(r: _Reader, ph: Any) -> dict[str, Any] | None:
    """The healthy valve's physical fit: every field present, known and in its range."""
    if ph is None:
        return None
    _section_header(r, ph, "physical", "physical_fit", _PHYSICAL_VERSIONS)
    unknown = sorted(set(ph) - set(_PHYSICAL_FIELDS) - {"kind", "version"})
    if unknown:
        raise r.fail(f"unknown field 'physical.{unknown[0]}'")
    for key, (ok, wants) in _PHYSICAL_FIELDS.items():
        if not ok(r.get(ph, key, "physical")):
            raise r.bad(f"physical.{key}", wants, ph[key])
    if not ph["input_low_kpa"] < ph["input_high_kpa"]:
        raise r.fail("field 'physical.input_low_kpa' must be below 'physical.input_high_kpa'")
    return dict(ph)


#: Versions of the ``routine`` section read.
_ROUTINE_VERSIONS = (1,)


def _read_routine(r: _Reader, ro: Any) -> dict[str, Any] | None:
    """The routine-data section: an object of kind 'routine' in a known version with a
    ``detector`` and a ``report`` object (their parts are checked where they are used)."""
    if ro is None:
        return None
    _section_header(r, ro, "routine", "routine", _ROUTINE_VERSIONS)
    for key in ("detector", "report"):
        r.obj(r.get(ro, key, "routine"), f"routine.{key}")
    return dict(ro)
