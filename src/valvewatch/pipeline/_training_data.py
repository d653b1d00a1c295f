"""Is a record fit to train on, and did the training learn anything? Checks before and after.

Before fitting, :func:`training_minimum` says how many samples training needs and
:func:`check_training_data` refuses a record that has fewer, or whose input or output
does not move (no excitation: nothing to learn, and a residual of zero that calibrates a
threshold of zero). After fitting, :func:`check_fit` measures the free-run fit of the
model on the validation data and says, loudly, when the output seems unrelated to the
input (pure noise, the wrong column, a valve that does not follow its input).
:func:`fit_blocks` takes the blocks of a long record that a bounded fit learns from.

How the minimum is counted
--------------------------
* Fitting: at least :data:`SAMPLES_PER_PARAMETER` (10) samples per parameter of the
  largest network the training tries (``1 + d + N (2 + d)`` parameters for ``d``
  regressors and ``N`` sigmoid units, the largest ``N`` of the grid), and at least one
  window.
* Validation: the held-out part chooses the network and calibrates the detector. The
  tolerance rule (the default of ``train``) models the held-out residual's
  autocorrelation over a window's lags, which needs two windows of samples (320 for
  160-sample windows). The conformal one-class rule needs
  :func:`~valvewatch.detection.min_calibration_windows` healthy windows (99 for a 1 %
  false-alarm rate); sliding by one sample, a contiguous piece of ``window + k - 1``
  samples holds ``k`` windows: 258 samples for 99 windows of 160.
* Without a separate validation record the last ``val_fraction`` of the record is held
  out, so the record needs both parts: ``max(train / (1 - f), validation / f)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import DataError, ParameterError
from ..detection import DEFAULT_WINDOW, min_calibration_windows, residual, start_samples

if TYPE_CHECKING:
    from ..data import Dataset

__all__ = [
    "CONSTANT_SPAN",
    "MIN_FIT_PCT",
    "SAMPLES_PER_PARAMETER",
    "FitCheck",
    "TrainingMinimum",
    "check_fit",
    "check_training_data",
    "fit_blocks",
    "split_training_record",
    "training_minimum",
]

#: Samples of training data per network parameter, at least.
SAMPLES_PER_PARAMETER = 10
#: A signal whose values span less than this (normalised, fraction of its range) is constant.
CONSTANT_SPAN = 1e-6
#: Below this free-run validation fit (%), the model is said to have learnt little.
MIN_FIT_PCT = 20.0

Segments = Sequence[tuple[int, int]]


def _n_params(d: int, n_sigmoids: int) -> int:
    # the layout of valvewatch.model: one linear neuron (bias + d weights) and N sigmoid
    # units of d input weights, a bias and an output weight each
    return 1 + d + n_sigmoids * (2 + d)


@dataclass(frozen=True)
class TrainingMinimum:
    """The fewest samples with which a predictor can be fitted, validated and calibrated.

    Attributes
    ----------
    train_samples : int
        Training samples (over all segments).
    val_samples : int
        Contiguous validation samples in one segment (or, over several segments, the
        samples that hold ``calibration_windows`` sliding windows).
    calibration_windows : int
        Healthy windows the one-class rule needs for the false-alarm rate.
    window : int
        Samples per window.
    parameters : int
        Parameters of the largest network tried.
    false_alarm_rate : float
        The rate the rule is calibrated to.
    calibration : {'tolerance', 'conformal'}
        How the detector is calibrated (as :func:`~valvewatch.detection.calibrate_for_training`).
    """

    train_samples: int
    val_samples: int
    calibration_windows: int
    window: int
    parameters: int
    false_alarm_rate: float
    calibration: str = "conformal"

    def validation_suffices(self, segments: Segments) -> bool:
        """Whether held-out ``segments`` suffice to calibrate the detector."""
        if self.calibration == "tolerance":
            return _samples(segments, 3) >= self.val_samples
        return _sliding_windows(segments, self.window) >= self.calibration_windows

    def total(self, val_fraction: float) -> int:
        """Samples of one record of which the last ``val_fraction`` is held out."""
        f = float(val_fraction)
        return max(math.ceil(self.train_samples / (1 - f)), math.ceil(self.val_samples / f))

    def describe(self, val_fraction: float | None = None) -> str:
        """The minimum in words: samples and windows, for messages."""
        if self.calibration == "tolerance":
            why = f"two windows of {self.window} samples to model the healthy residual"
        else:
            why = (
                f"{self.calibration_windows} sliding windows of {self.window} samples to "
                f"calibrate a {100 * self.false_alarm_rate:g} % false-alarm rate"
            )
        text = (
            f"training needs at least {self.train_samples} samples "
            f"({SAMPLES_PER_PARAMETER} per parameter of the largest network tried, "
            f"{self.parameters} parameters) and validation {self.val_samples} contiguous "
            f"samples ({why})"
        )
        if val_fraction is not None:
            n = self.total(val_fraction)
            text += (
                f"; holding out the last {100 * val_fraction:g} %, a record of at least {n} "
                f"samples ({n / self.window:.1f} windows)"
            )
        return text


def training_minimum(
    *,
    na: int = 1,
    nb: int = 1,
    n_du: int = 0,
    n_sigmoids: int | str = "auto",
    sigmoid_grid: Sequence[int] = (0, 2, 4, 6, 8, 10, 12),
    window: int = DEFAULT_WINDOW,
    false_alarm_rate: float = 0.01,
    calibration: str = "tolerance",
    extra_lags: int = 0,
) -> TrainingMinimum:
    """The fewest samples a training with these settings can fit, validate and calibrate.

    Parameters
    ----------
    na, nb, n_du : int
        Orders of the predictor (lagged outputs, inputs and input increments).
    n_sigmoids : int or "auto"
        Sigmoid units, or ``"auto"``: the largest of ``sigmoid_grid`` is tried.
    sigmoid_grid : sequence of int
        Sizes tried by the cross-validation.
    window : int
        Samples per detection window.
    false_alarm_rate : float
        Rate the detector is calibrated to.
    calibration : {'tolerance', 'conformal'}
        How the detector is calibrated (default ``'tolerance'``, as ``train``).
    extra_lags : int
        Regressors of the extra measured inputs (their lags, summed; 0 for one input).

    Returns
    -------
    TrainingMinimum

    Examples
    --------
    >>> m = training_minimum()
    >>> m.train_samples, m.val_samples, m.total(0.25)
    (510, 320, 1280)
    >>> training_minimum(calibration="conformal").val_samples
    258
    """
    owner = "training_minimum"
    checks = (("na", na, 1), ("nb", nb, 1), ("n_du", n_du, 0), ("window", window, 1))
    for name, v, low in (*checks, ("extra_lags", extra_lags, 0)):
        if not (isinstance(v, int | np.integer) and not isinstance(v, bool) and v >= low):
            raise ParameterError(
                f"The '{name}' parameter of {owner} must be an integer >= {low}. Got {v!r}."
            )
    if calibration not in ("tolerance", "conformal"):
        raise ParameterError(
            f"The 'calibration' parameter of {owner} must be 'tolerance' or 'conformal'. "
            f"Got {calibration!r}."
        )
    largest = max(int(g) for g in sigmoid_grid) if n_sigmoids == "auto" else int(n_sigmoids)
    p = _n_params(int(na) + int(nb) + int(n_du) + int(extra_lags), largest)
    k = min_calibration_windows(false_alarm_rate)
    w = int(window)
    val = 2 * w if calibration == "tolerance" else w + k - 1
    return TrainingMinimum(
        train_samples=max(SAMPLES_PER_PARAMETER * p, w),
        val_samples=val,
        calibration_windows=val - w + 1,
        window=w,
        parameters=p,
        false_alarm_rate=float(false_alarm_rate),
        calibration=calibration,
    )


def _sliding_windows(segments: Segments, window: int) -> int:
    return sum(max(0, b - a - window + 1) for a, b in segments)


def _samples(segments: Segments, min_len: int = 1) -> int:
    return sum(b - a for a, b in segments if b - a >= min_len)


def _check_moves(
    x: NDArray[np.float64], segments: Segments, what: str, where: str, describe: Any
) -> None:
    vals = np.concatenate([x[a:b] for a, b in segments]) if segments else x
    if vals.size and float(np.ptp(vals)) < CONSTANT_SPAN:
        raise DataError(
            f"{where}: the {what} is constant ({describe(float(vals[0]))}) over the "
            f"{vals.size} samples: without excitation there is nothing to learn of how the "
            "valve moves (and a residual of zero would calibrate a threshold of zero); train "
            "on a record in which the input moves the valve across its range"
        )


def check_training_data(
    u: ArrayLike,
    y: ArrayLike,
    segments: Segments,
    u_val: ArrayLike,
    y_val: ArrayLike,
    segments_val: Segments,
    minimum: TrainingMinimum,
    *,
    source: str = "DATA",
    val_source: str | None = None,
    val_fraction: float | None = None,
    input_name: str = "input",
    output_name: str = "output",
    describe_input: Any = None,
    describe_output: Any = None,
) -> None:
    """Refuse training data that cannot give a useful predictor.

    Parameters
    ----------
    u, y : array_like of shape (n,)
        Training input and output, normalised.
    segments : sequence of (start, stop)
        Contiguous pieces of the training record.
    u_val, y_val, segments_val
        The same for the validation record.
    minimum : TrainingMinimum
        From :func:`training_minimum`.
    source, val_source : str
        Names for messages (the file; the validation file, or None when it is held out
        from ``source``).
    val_fraction : float, optional
        The fraction held out, when it is (for the total in the message).
    input_name, output_name : str
        Column names, for messages.
    describe_input, describe_output : callable, optional
        Map a normalised value to text in engineering units, for messages.

    Raises
    ------
    DataError
        Too few samples (the message says the minimum, in samples and in windows), or a
        constant input or output in the training or the validation part.
    """
    ua, ya, uv, yv = (np.asarray(a, dtype=np.float64) for a in (u, y, u_val, y_val))
    vname = val_source or f"the held-out part of {source}"
    n_tr = _samples(segments)
    n_win = _sliding_windows(segments_val, minimum.window)
    short = []
    if n_tr < minimum.train_samples:
        short.append(f"{n_tr} training samples")
    if not minimum.validation_suffices(segments_val):
        longest = max((b - a for a, b in segments_val), default=0)
        short.append(
            f"{_samples(segments_val)} validation samples in {vname} (longest contiguous "
            f"piece {longest}, {n_win} windows of {minimum.window})"
        )
    if short:
        fix = (
            "give a longer record or a separate --validation FILE"
            if val_source is None
            else "give longer records"
        )
        raise DataError(
            f"{source}: too few samples to train on: {' and '.join(short)}; "
            f"{minimum.describe(val_fraction if val_source is None else None)}; {fix}"
        )
    din = describe_input or (lambda v: f"{v:g}")
    dout = describe_output or (lambda v: f"{v:g}")
    for x, segs, what, where, d in (
        (ua, segments, f"input '{input_name}'", source, din),
        (ya, segments, f"output '{output_name}'", source, dout),
        (uv, segments_val, f"input '{input_name}'", vname, din),
        (yv, segments_val, f"output '{output_name}'", vname, dout),
    ):
        _check_moves(x, segs, what, where, d)


@dataclass(frozen=True)
class FitCheck:
    """How well a trained predictor runs free on the validation data.

    Attributes
    ----------
    fit_pct : float
        Free-run fit, ``100 (1 - ||y - yhat|| / ||y - mean(y)||)``, over the validation
        segments (the starting samples excluded).
    residual_ratio : float
        ``rms(y - yhat) / std(y)``: 1 means the residual is as large as the output's own
        variation (the model explains nothing).
    warning : str or None
        A message when ``fit_pct`` is below the level asked for.
    """

    fit_pct: float
    residual_ratio: float
    warning: str | None


def check_fit(
    predictor: Any,
    u_val: ArrayLike,
    y_val: ArrayLike,
    segments_val: Segments | None = None,
    *,
    min_fit_pct: float = MIN_FIT_PCT,
    extra: ArrayLike | None = None,
) -> FitCheck:
    """Free-run fit of ``predictor`` on validation data, and a warning when it is poor.

    Parameters
    ----------
    predictor : Predictor
        The trained model (``predict(u, y_init=..., mode="free-run")``).
    u_val, y_val : array_like of shape (n,)
        Validation input and output, normalised.
    segments_val : sequence of (start, stop), optional
        Contiguous pieces (default: all of it); each is run free from its measured start.
    min_fit_pct : float
        Level below which the fit warns (default :data:`MIN_FIT_PCT`, 20 %).
    extra : array_like of shape (n, n_extra), optional
        The validation record's extra measured inputs, for a multi-input predictor.

    Returns
    -------
    FitCheck
    """
    uv, yv = np.asarray(u_val, dtype=np.float64), np.asarray(y_val, dtype=np.float64)
    segs = list(segments_val) if segments_val is not None else [(0, uv.size)]
    ev = None if extra is None else np.asarray(extra, dtype=np.float64)
    rs, ys = [], []
    n0 = start_samples(predictor)
    for a, b in segs:
        if b - a <= n0:
            continue
        r, _ = residual(predictor, uv[a:b], yv[a:b], None if ev is None else ev[a:b])
        rs.append(r[n0:])
        ys.append(yv[a + n0 : b])
    if not rs:
        raise ParameterError(
            parameter="segments_val", expected="a segment longer than the model's lags",
            given=segments_val, owner="check_fit", shown="only shorter segments",
        )  # fmt: skip
    r, y = np.concatenate(rs), np.concatenate(ys)
    spread = float(np.linalg.norm(y - y.mean()))
    ratio = float(np.linalg.norm(r)) / spread if spread > 0 else math.inf
    fit = 100.0 * (1.0 - ratio)
    warning = None
    if not (math.isfinite(fit) and fit >= min_fit_pct):
        warning = (
            f"the model explains little of the validation output: free-run fit {fit:.1f} % "
            f"(below {min_fit_pct:g} %), rms residual {ratio:.2f} times the output's own "
            "variation; the output looks unrelated to the input (noise, the wrong column, a "
            "valve that does not follow its input, or a delay longer than --nk): do not "
            "trust detections made with this model"
        )
    return FitCheck(fit, ratio, warning)


def split_training_record(
    ds: Dataset,
    validation: Dataset | None = None,
    *,
    val_fraction: float,
    minimum: TrainingMinimum,
    min_len: int,
    source: str | None = None,
) -> tuple[Dataset, Dataset]:
    """The training and validation records: ``validation`` when given, else the last
    ``val_fraction`` of ``ds`` held out (:meth:`~valvewatch.data.Dataset.hold_out`).

    Parameters
    ----------
    ds : Dataset
        The training record (all of it trained on when ``validation`` is given).
    validation : Dataset or None
        A separate validation record.
    val_fraction : float
        Without ``validation``: the fraction at the end of ``ds`` held out.
    minimum : TrainingMinimum
        What training needs (:func:`training_minimum`); ``ds`` must hold its
        ``total(val_fraction)`` samples.
    min_len : int
        The shortest usable piece of a segment (``TrainingSettings.min_piece``).
    source : str or None
        The record's file(s), for messages (default: its source).

    Raises
    ------
    DataError
        ``ds`` is too short to hold out ``val_fraction`` of it.
    ParameterError
        The held-out part leaves no usable piece on either side.
    """
    if validation is not None:
        return ds, validation
    if ds.n_samples < minimum.total(val_fraction):
        raise DataError(
            f"{ds.source if source is None else source}: too few samples to train on: "
            f"{ds.n_samples} samples; {minimum.describe(val_fraction)}; give a longer record "
            "or a separate --validation FILE"
        )
    try:
        return ds.hold_out(val_fraction, min_len)
    except DataError as exc:
        raise ParameterError(f"{exc}; give --validation FILE") from None


def fit_blocks(ds: Dataset, max_samples: int, n_blocks: int = 10) -> Dataset:
    """At most ``max_samples`` samples of ``ds``'s segments, as the network's fit takes them.

    A record whose segments hold at most ``max_samples`` samples is returned as it is (the
    same object). A longer one gives ``n_blocks`` blocks of ``max_samples // n_blocks``
    consecutive samples spread evenly over its segments' samples (a block that spans two
    segments is cut at the boundary), joined into one record of their own whose segments
    are the blocks: what the physical identification fits when the record is long, so
    that its cost does not grow with the record (``max_fit_samples``).
    """
    segs = [(int(a), int(b)) for a, b in ds.segments]
    sizes = np.array([b - a for a, b in segs], dtype=np.int64)
    total = int(sizes.sum())
    if total <= max_samples:
        return ds
    block = max_samples // n_blocks
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    ranges: list[tuple[int, int]] = []
    for s in np.round(np.linspace(0, total - block, n_blocks)).astype(np.int64):
        for (a0, _), lo, hi in zip(segs, offsets[:-1], offsets[1:], strict=True):
            a, b = max(int(s), int(lo)), min(int(s) + block, int(hi))
            if b > a:
                ranges.append((a0 + a - int(lo), a0 + b - int(lo)))
    y = ds.require_output()
    ends = np.cumsum([b - a for a, b in ranges])
    assert ds.time_s is not None
    return replace(
        ds,
        u=np.concatenate([ds.u[a:b] for a, b in ranges]),
        y=np.concatenate([y[a:b] for a, b in ranges]),
        time_s=np.concatenate([ds.time_s[a:b] for a, b in ranges]),
        segments=tuple((int(e - (b - a)), int(e)) for e, (a, b) in zip(ends, ranges, strict=True)),
        extra={},
    )
