"""One monitored valve: samples in, window verdicts, alarm and NE 107 status out (no I/O).

:class:`ValveMonitor` takes each signal's samples as they arrive (source time stamp,
value, good or not), resamples them to the model's ``dt`` on one grid exactly as the
file path does (:func:`valvewatch.data._time.resample_one`: an exact sample, else
linear (or previous-value) bridging across steps of at most ``max_gap_s``, else a gap),
splits the stream at gaps into segments (the detector restarts at each, as ``detect``
with ``restart="segment"``), and runs the :class:`StreamingDetector`; with a model that
has a ``routine`` section, each window's verdict is the routine-data judgement's, the one
``detect`` gives that window (:mod:`._routine`: only ``faulty`` counts toward the alarm,
the verdicts that cannot tell go to the stored window and the NE 107 status). Verdicts wait in
the monitor until :meth:`ValveMonitor.commit` steps the valve's alarm (read from the
store, so that an operator's acknowledgement or shelving is never overwritten),
computes the NE 107 status, and writes windows, journal and resumable state in one
store transaction.

Samples with a Bad or Uncertain status are dropped (missing, as a bad-quality row of
a file); a sample whose source time is not later than the signal's previous one (a
clock step back, or a sample sent again after a reconnect) is dropped and counted.
Source time stamps within 2 µs of the grid count as on it (OPC UA time stamps reach
Python as whole microseconds).

**Time you can trust.** Given the monitor's own clock (``now``), a sample stamped more
than ``max_ahead_s`` ahead of it is refused: it never moves the signal's track forward
(so the samples after it are not taken for a clock step back), ``clock_ahead`` is
journaled (at most once a minute per signal, with the count), and the window that holds
its hole (the grid point after the signal's last accepted sample: a plant that stamps a
sample wrongly sends no other for that tick, which is then bridged as a missing sample)
carries the count in its evidence, which makes the status Function check ("N samples
refused: source time ahead of the monitor's clock"). That window's verdict cannot tell a
fault from the bridged hole: scored over the limit, it is kept with its score but not
counted as faulty (the alarm steps as for a healthy window, nothing is diagnosed;
"cannot tell" is among the reasons), so a refused sample never flags a healthy valve, and
a faulty one is flagged from the next window on. A valve all of whose samples are refused
is Failure (the service's ``clock_ahead`` signal problem). A stored last sample time
beyond the same limit (a bad stamp kept by an older run) is not resumed from.

**Memory bounded whatever the stamps.** :meth:`ValveMonitor.process` puts on its grid
only the stretches both signals' samples cover (:meth:`SignalTrack.coverage`); a hole
between them is a gap, passed over without a grid point made for it, so two samples a
year apart cost two samples, not a year of grid. A signal that runs ahead of the other
by more than a window (at least 60 s; the other one silent, or only Bad) is judged up
to that lag with the other one missing, so neither keeps more than that waiting.

A signal whose value repeats exactly, with advancing source time stamps, for longer than
its limit (``frozen_after_s`` for the position, ``input_frozen_after_s`` for the input)
is **frozen**: a transmitter or gateway that serves its last value. Its further
repeated samples are dropped as missing (so no window is judged on them), the valve is
stale (NE 107 Failure, :attr:`ValveMonitor.frozen`), and ``stale`` is journaled; the
first sample with another value ends it (``fresh`` is journaled, and the stream resumes
after a gap, the detector restarted). Windows judged before the limit was reached
stand.
"""

from __future__ import annotations

import collections
import logging
import math
from collections.abc import Generator
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...detection import FreeRunRequest, StreamingDetector, run_steps
from ...ne107 import NE107
from .._status import WindowEvidence
from ..alarms import AlarmStatus, ScoredWindow, Transition, initial_status
from ..config import ValveConfig
from ..store import Store, ValveState, WindowRecord, to_datetime
from ._commit import CommitJob, CommitResult, LateDiagnosis
from ._diagnosis import COMING, WindowDiagnosis, run_job
from ._judging import Judgement, PendingWindow, judge, pending_window, raises
from ._routine import FAULTY, routine_judge
from ._signal_track import SNAP_S, SignalTrack

__all__ = ["PendingWindow", "ValveMonitor"]

logger = logging.getLogger(__name__)

_STATE_VERSION = 1
#: Committed faulty windows whose diagnosis may wait in the queue, per valve; beyond it
#: the oldest that did not raise the alarm are given up (journaled).
MAX_QUEUED = 32
#: Judged windows kept for the onset estimate of a raise.
RECENT = 64

#: Refusals kept apart by the place of their hole; beyond, they count with the last one.
_MAX_HOLES = 1024

#: A detector step as a generator: the free runs it needs out, their predictions in,
#: the new windows at the end.
Steps = Generator[FreeRunRequest, NDArray[np.float64], int]


class ValveMonitor:
    """The live detector of one valve.

    Parameters
    ----------
    config : ValveConfig
        The valve's configuration with its loaded model and rule.
    state : ValveState, optional
        What the store kept from an earlier run; the window numbers, the alarm and
        (when the stream continues without a gap) the detector resume from it.
    now : float, optional
        The monitor's clock, Unix s: a stored last sample time more than
        ``config.max_ahead_s`` ahead of it is not resumed from.
    """

    def __init__(
        self, config: ValveConfig, state: ValveState | None = None, *, now: float | None = None
    ) -> None:
        self.cfg = config
        self.name = config.name
        self.dt = float(config.dt)
        self.det = StreamingDetector(config.predictor, config.rule, window=config.window)
        #: The model's routine-data judgement (None: the rule's two verdicts), restarted
        #: with the detector at every segment (see :mod:`._routine`).
        self.routine = routine_judge(config)
        self.alarm: AlarmStatus = initial_status() if state is None else state.alarm
        self.seq = 0 if state is None else state.window_seq
        self.last_time: float | None = None if state is None else state.last_sample_time
        self.status = NE107.CHECK_FUNCTION if state is None else state.status
        # a valve never judged says so, as a stored state and device_status() do
        self.reasons: tuple[str, ...] = (
            ("no window judged yet",) if state is None else state.reasons
        )
        self._signals = {
            "input": SignalTrack(frozen_after_s=config.input_frozen_after_s),
            "position": SignalTrack(frozen_after_s=config.frozen_after_s),
        }
        self._tracks = (self._signals["input"], self._signals["position"])
        self._due_at: float | None = None  # see due(); None: no segment open
        self._anchor: float | None = None  # grid time of index 0
        self._k = 0  # next grid index to resolve
        self._seg_t0: float | None = None  # time of the current segment's sample 0
        self._buf_u = np.zeros(0)
        self._buf_y = np.zeros(0)
        self._buf_p = np.zeros(0)  # the predicted position
        self._buf_start = 0  # segment index of _buf_u[0]
        self._fit_cache: dict[str, Any] = {}
        #: The diagnosis of the last committed faulty window, in words ("" before one).
        self.diagnosis_text = ""
        self._pending: list[PendingWindow] = []
        # committed faulty windows whose diagnosis is queued: (window, number, raised)
        self._queued: list[tuple[PendingWindow, int, bool]] = []
        self._late: list[LateDiagnosis] = []  # diagnoses of queued windows, to journal
        self._recent: collections.deque[ScoredWindow] = collections.deque(maxlen=RECENT)
        self._notes: list[tuple[float, str, str]] = []
        self._resume: dict[str, Any] | None = None
        self._first_segment = True
        self._last_problem: str | None = None
        self._committed_once = False
        self.in_flight = 0  # commits handed over and not yet written
        self.n_bad = 0
        self.n_backwards = 0
        self.last_evidence: WindowEvidence | None = None
        self._judged: tuple[tuple[Any, ...], tuple[int, str | None], Judgement] | None = None
        if state is not None and state.detector and state.detector.get("v") == _STATE_VERSION:
            self._resume = state.detector
        self.n_ahead = 0  # samples refused: stamped beyond max_ahead_s of the monitor's clock
        self.last_ahead: float | None = None  # the monitor's clock at the last refusal
        # refused samples not yet given to a window: [source time of the signal's last
        # accepted sample when refused (the hole is right after it), count]
        self._ahead_at: list[list[float]] = []
        self._ahead_noted: dict[str, tuple[float, int]] = {}  # signal -> (note time, count)
        self._lag_s = max(60.0, config.window * self.dt)
        if (
            self.last_time is not None
            and now is not None
            and self.last_time - now > config.max_ahead_s
        ):
            self.note(
                now,
                "clock_ahead",
                f"the stored last sample time {_when(self.last_time)} is "
                f"{self.last_time - now:.4g} s ahead of the monitor's clock: not resumed from",
            )
            self.last_time = None
            self._resume = None
        if self.last_time is not None:
            for s in self._signals.values():
                s.last_t = self.last_time

    # --- samples in --------------------------------------------------------------------

    def add(
        self,
        signal: str,
        t: float,
        value: float,
        good: bool = True,
        *,
        now: float | None = None,
    ) -> bool:
        """Add one sample of ``signal`` (``'input'`` or ``'position'``) at source time ``t``.

        ``now`` is the monitor's clock (Unix s): a sample stamped more than
        ``max_ahead_s`` ahead of it is refused (see the module's description); without
        it, stamps are taken as they are.

        Returns
        -------
        bool
            Whether the sample was new: good, with a source time after the signal's
            last one and not ahead of the clock (a frozen value's repeats are new,
            though dropped).
        """
        s = self._signals[signal]
        if not good or not math.isfinite(value) or not math.isfinite(t):
            self.n_bad += 1
            return False
        if now is not None and t - now > self.cfg.max_ahead_s:
            self._refuse_ahead(signal, t, now)
            return False
        if s.last_t is not None and t <= s.last_t:
            self.n_backwards += 1
            if s.last_t - t > self.dt and self.n_backwards == 1:
                self._notes.append(
                    (
                        t,
                        "clock_step",
                        f"{signal} source time went back by {s.last_t - t:.3g} s; samples "
                        "dropped until it passes the last one",
                    )
                )
            return False
        if s.repeated(signal, float(t), float(value), self._notes):
            return True
        s.t.append(float(t))
        s.v.append(float(value))
        s.last_t = float(t)
        return True

    def _refuse_ahead(self, signal: str, t: float, now: float) -> None:
        """Count a sample stamped too far ahead of the clock; journal it (once a minute)."""
        self.n_ahead += 1
        self.last_ahead = now
        last = self._signals[signal].last_t
        at = -math.inf if last is None else last
        if self._ahead_at and (self._ahead_at[-1][0] == at or len(self._ahead_at) >= _MAX_HOLES):
            self._ahead_at[-1][1] += 1  # bounded whatever floods in
        else:
            self._ahead_at.append([at, 1])
        noted, count = self._ahead_noted.get(signal, (-math.inf, 0))
        count += 1
        if now - noted < 60.0:
            self._ahead_noted[signal] = (noted, count)
            return
        self._ahead_noted[signal] = (now, 0)
        self._notes.append(
            (
                now,
                "clock_ahead",
                f"{signal} sample stamped {_when(t)}, {t - now:.4g} s ahead of the monitor's "
                f"clock (more than max_ahead_s = {self.cfg.max_ahead_s:g} s): refused"
                + ("" if count == 1 else f" ({count} refused since the last note)"),
            )
        )

    @property
    def frozen(self) -> tuple[str, ...]:
        """The signals whose value is frozen now (see the module's description)."""
        if not (self._tracks[0].frozen or self._tracks[1].frozen):
            return ()
        return tuple(name for name, s in self._signals.items() if s.frozen)

    def note(self, t: float, event: str, cause: str) -> None:
        """Journal something with the next commit (a lost connection, a restart)."""
        self._notes.append((float(t), event, cause))

    # --- resampling and detection --------------------------------------------------------

    def due(self) -> bool:
        """Whether :meth:`process` can complete a window now (else it may wait).

        True when both signals have reached the last sample of the next window, or no
        segment is open (after a gap, at the start). Calling :meth:`process` more
        often gives the same verdicts, no sooner; it costs time per call, so the
        service calls it when this says so (and every 30 s).
        """
        si, sp = self._tracks
        if not si.t or not sp.t:
            return False
        at = self._due_at
        return at is None or self._tmax() >= at

    def _tmax(self) -> float:
        """The source time up to which both signals are judged: the earlier one's last
        sample, or the later one's less the lag a signal may have on the other."""
        a, b = self._tracks[0].t[-1], self._tracks[1].t[-1]
        lo, hi = (a, b) if a <= b else (b, a)
        return lo if hi - lo <= self._lag_s else hi - self._lag_s

    def process(self) -> int:
        """Resample what has arrived and run the detector; return the new windows.

        Only the stretches both signals cover are put on the grid; each hole between
        them is a gap (journaled when it ends a segment), however long.
        """
        return run_steps(self.process_steps())

    def process_steps(self) -> Steps:
        """:meth:`process` as a generator: it yields each free run of the predictor it
        needs (:class:`~valvewatch.detection.FreeRunRequest`), takes the prediction sent
        back, and returns the new windows (see :func:`process_many`)."""
        si, sp = self._tracks
        if not si.t or not sp.t:
            for s in (si, sp):  # one signal only: keep at most the lag's worth
                if s.t and s.t[-1] - s.t[0] > self._lag_s:
                    s.drop_before(s.t[-1] - self._lag_s)
            return 0
        if self._anchor is None:
            self._anchor = max(si.t[0], sp.t[0])
            self._k = 0
        # the last grid point at or before tmax (within the snapping tolerance)
        k1 = math.floor((self._tmax() - self._anchor + SNAP_S) / self.dt) + 1
        n_new = 0
        while self._k < k1:
            ks, ke = self._next_stretch(k1)
            if ks > self._k:
                self._hole(ks)
            if ke > ks:
                n_new += yield from self._judge_stretch(ks, ke)
        # the source time by which both signals must have arrived for the next window
        self._due_at = (
            None
            if self._seg_t0 is None
            else self._seg_t0 + (self.det.next_window_end - 1) * self.dt - SNAP_S
        )
        return n_new

    def _next_stretch(self, k1: int) -> tuple[int, int]:
        """Grid points ``[ks, ke)``, from the next one to resolve and before ``k1``, that
        both signals cover, with ``ks`` the first (the points before it have no value);
        ``ke == ks`` when none up to ``ks`` does."""
        assert self._anchor is not None
        anchor, dt, k = self._anchor, self.dt, self._k
        t_k = anchor + k * dt
        ci, cp = (s.coverage(t_k, self.cfg.max_gap_s) for s in self._tracks)
        if ci is None or cp is None:  # one signal has nothing after the lag: all missing
            return k1, k1
        start, end = max(ci[0], cp[0]), min(ci[1], cp[1])
        k_end = min(k1, math.floor((end - anchor + SNAP_S) / dt) + 1)
        if start > end:  # the stretches do not meet: no value up to the earlier end
            k_end = min(k1, max(k + 1, k_end))
            return k_end, k_end
        ks = min(k1, max(k, math.ceil((start - anchor - SNAP_S) / dt)))
        return ks, max(ks, k_end)

    def _hole(self, k_to: int) -> None:
        """Grid points from the next one to resolve up to ``k_to`` have no value: a gap."""
        assert self._anchor is not None
        at = lambda k: self._anchor + float(k) * self.dt  # noqa: E731
        if self._seg_t0 is not None:
            self._notes.append(
                (
                    at(self._k),
                    "gap",
                    f"no usable samples from {to_datetime(at(self._k))} "
                    f"to {to_datetime(at(k_to - 1))}; detector restarted",
                )
            )
        self._end_segment()
        for s in self._tracks:
            s.drop_before(at(k_to))
        self._k = k_to

    def _judge_stretch(self, k0: int, k1: int) -> Steps:
        """Resample grid points ``[k0, k1)`` and feed them to the detector."""
        assert self._anchor is not None
        vals = [
            s.take(
                self._anchor,
                self.dt,
                k0,
                k1,
                max_gap=self.cfg.max_gap_s,
                policy=self.cfg.resample,
            )
            for s in self._tracks
        ]
        self._k = k1
        ok = ~(np.isnan(vals[0]) | np.isnan(vals[1]))
        lo_u, hi_u = self.cfg.input_range
        lo_y, hi_y = self.cfg.position_range
        u = (vals[0] - lo_u) / (hi_u - lo_u)
        y = (vals[1] - lo_y) / (hi_y - lo_y)
        n_new = 0
        i = 0
        n = k1 - k0
        anchor, dt = self._anchor, self.dt

        def at(i: int) -> float:  # the time of grid point k0 + i, as the grid has it
            return anchor + float(k0 + i) * dt

        while i < n:
            if not ok[i]:
                j = i
                while j < n and not ok[j]:
                    j += 1
                if self._seg_t0 is not None:
                    self._notes.append(
                        (
                            at(i),
                            "gap",
                            f"no usable samples from {to_datetime(at(i))} "
                            f"to {to_datetime(at(j - 1))}; detector restarted",
                        )
                    )
                self._end_segment()
                i = j
                continue
            j = i
            while j < n and ok[j]:
                j += 1
            n_new += yield from self._feed(at(i), u[i:j], y[i:j])
            self.last_time = at(j - 1)
            i = j
        return n_new

    def _end_segment(self) -> None:
        self.det.reset()
        self.routine = self.routine and self.routine.restarted()
        self._seg_t0 = None
        self._buf_u, self._buf_y, self._buf_start = np.zeros(0), np.zeros(0), 0
        self._buf_p = np.zeros(0)
        self._resume = None

    def _start_segment(self, t0: float) -> None:
        r = self._resume
        self._resume = None
        first, self._first_segment = self._first_segment, False
        if (
            r is not None
            and self.last_time is not None
            and abs(t0 - self.last_time - self.dt) < (1e-3 * self.dt)
        ):
            # the stream continues where the last run stopped: resume the detector
            try:
                self.det = StreamingDetector.from_state(
                    self.cfg.predictor, self.cfg.rule, r["detector"]
                )
                self._seg_t0 = float(r["segment_t0"])
                self._buf_u = np.asarray(r["buf_u"], dtype=np.float64)
                self._buf_y = np.asarray(r["buf_y"], dtype=np.float64)
                # a state written before traces were kept has no predictions
                self._buf_p = np.asarray(r.get("buf_p", [math.nan] * self._buf_y.size), float)
                self._buf_start = int(r["buf_start"])
                if self.routine is not None:  # the physical model starts again here
                    self.routine = self.routine.restarted(self._buf_start)
                    self.routine.add(self._buf_u, self._buf_y)
                return
            except (KeyError, TypeError, ValueError) as exc:
                logger.warning("%s: cannot resume the detector (%s); restarting", self.name, exc)
        elif self.last_time is not None and first:
            self._notes.append(
                (
                    t0,
                    "gap",
                    f"samples resume at {to_datetime(t0)} after the last one at "
                    f"{to_datetime(self.last_time)}; detector restarted",
                )
            )
        self.det.reset()
        self.routine = self.routine and self.routine.restarted()
        self._seg_t0 = t0
        self._buf_u, self._buf_y, self._buf_start = np.zeros(0), np.zeros(0), 0
        self._buf_p = np.zeros(0)

    def _feed(self, t0: float, u: NDArray[np.float64], y: NDArray[np.float64]) -> Steps:
        if self._seg_t0 is None:
            self._start_segment(t0)
        assert self._seg_t0 is not None
        before = self.det.n_seen
        self._buf_u = np.concatenate((self._buf_u, u))
        self._buf_y = np.concatenate((self._buf_y, y))
        verdicts = yield from self.det.update_steps(u, y)
        if self.routine is not None:
            self.routine.add(u, y)
        self._buf_p = np.concatenate((self._buf_p, self.det.last_prediction))
        w = self.cfg.window
        bufs = (self._buf_u, self._buf_y, self._buf_p)
        for v in verdicts:
            a = v.start - self._buf_start
            word = None
            if self.routine is not None:  # only a faulty verdict counts
                word = self.routine.judge(v.start, v.end).verdict
                v = replace(v, faulty=word == FAULTY)
            refused = self._refused_in(self._seg_t0 + v.end * self.dt)
            untold = refused > 0 and v.faulty
            if untold:  # its hole may be all the fault there is: not counted, not diagnosed
                v = replace(v, faulty=False)
            pw = pending_window(self.cfg, v, bufs, a, self._seg_t0, verdict=word)
            if refused:
                ev = replace(pw.evidence, refused_ahead=refused, cannot_tell=untold)
                pw = replace(pw, evidence=ev)
            self._pending.append(pw)
        # keep the last two windows' samples (the next window may start in them, and a
        # faulty one is diagnosed with the window before it)
        keep_from = max(0, before + u.size - 2 * w)
        drop = keep_from - self._buf_start
        if drop > 0:
            self._buf_u, self._buf_y = self._buf_u[drop:], self._buf_y[drop:]
            self._buf_p = self._buf_p[drop:]
            self._buf_start = keep_from
        return len(verdicts)

    def _refused_in(self, end_time: float) -> int:
        """Take the samples refused whose hole is in a window ending at ``end_time`` (or
        before it): the next grid point after the signal's last accepted sample lies at
        or before the window's last one."""
        n, keep = 0, []
        for at, count in self._ahead_at:
            if at < end_time - 1.5 * self.dt:
                n += int(count)
            else:
                keep.append([at, count])
        self._ahead_at = keep
        return n

    # --- diagnosis -----------------------------------------------------------------------

    def undiagnosed(self) -> list[PendingWindow]:
        """Faulty windows not yet diagnosed (their :attr:`PendingWindow.job`): pending
        ones, and committed ones whose diagnosis is queued, in the order they are to be
        diagnosed (see :meth:`diagnosis_order`)."""
        return [pw for _rank, pw in self.diagnosis_order()]

    def diagnosis_order(self) -> list[tuple[int, PendingWindow]]:
        """The undiagnosed windows with their rank, lowest first: 0 a queued window that
        raised the alarm, 1 a pending one while the alarm is not active (it may raise
        it), 2 the others; oldest first within a rank."""
        pend = [pw for pw in self._pending if pw.job is not None and pw.diagnosis is None]
        rank = 2 if self.alarm.active else 1
        out = [(0 if raised else 2, pw) for pw, _seq, raised in self._queued]
        out += [(rank, pw) for pw in pend]
        return sorted(out, key=lambda x: x[0])

    def diagnose(self, pw: PendingWindow) -> WindowDiagnosis:
        """Diagnose one pending window's job (thread-safe; never raises)."""
        assert pw.job is not None
        return run_job(self.cfg.model, self._fit_cache, pw.job, self.cfg.input_range)

    def set_diagnosis(self, pw: PendingWindow, d: WindowDiagnosis) -> None:
        """Attach ``d`` to the pending window ``pw``; for a committed one whose diagnosis
        was queued, journal it with the next commit (ignored if it was given up)."""
        for i, p in enumerate(self._pending):
            if p is pw:
                self._pending[i] = replace(p, diagnosis=d)
                return
        for i, (p, seq, raised) in enumerate(self._queued):
            if p is pw:
                del self._queued[i]
                t = self.last_time if self.last_time is not None else pw.end_time
                self._late.append(LateDiagnosis(seq, raised, d, t))
                if raised or self.diagnosis_text == COMING.text:
                    self.diagnosis_text = d.text
                return

    def diagnose_pending(self) -> int:
        """Diagnose every undiagnosed window (pending and queued) here and now; return
        how many."""
        todo = self.undiagnosed()
        for pw in todo:
            self.set_diagnosis(pw, self.diagnose(pw))
        return len(todo)

    def _queue_diagnoses(self, pending: tuple[PendingWindow, ...], j: Judgement) -> None:
        """Queue the committed faulty windows left undiagnosed; give up the oldest that
        did not raise the alarm beyond :data:`MAX_QUEUED` (journaled)."""
        raised_at = {t.time for t in j.transitions if raises(t)}
        for pw, r in zip(pending, j.records, strict=True):
            self._recent.append(ScoredWindow(r.start_time, r.end_time, r.score, r.faulty))
            raised = pw.end_time in raised_at
            if pw.job is not None and pw.diagnosis is None:
                self._queued.append((pw, r.seq, raised))
            d = pw.diagnosis
            if raised:
                self.diagnosis_text = COMING.text if d is None else d.text
            elif r.faulty and d is not None and d.diagnosed:
                if self.diagnosis_text != COMING.text:
                    self.diagnosis_text = d.text
        while len(self._queued) > MAX_QUEUED:
            i = next((k for k, q in enumerate(self._queued) if not q[2]), None)
            if i is None:
                break  # a raise is never given up
            pw, seq, _raised = self._queued.pop(i)
            self.note(
                pw.end_time,
                "diagnosis_given_up",
                f"window {seq} not diagnosed: more than {MAX_QUEUED} faulty windows waited "
                "for a diagnosis (the oldest that did not raise the alarm is given up)",
            )

    # --- commit --------------------------------------------------------------------------

    def _detector_state(self) -> dict[str, Any] | None:
        """The resumable state, its samples as array copies (the commit makes them lists)."""
        if self._seg_t0 is None:
            return None
        return {
            "v": _STATE_VERSION,
            "detector": self.det.state(lists=False),
            "segment_t0": self._seg_t0,
            "buf_u": self._buf_u.copy(),
            "buf_y": self._buf_y.copy(),
            "buf_p": self._buf_p.copy(),
            "buf_start": self._buf_start,
        }

    def commit(
        self,
        store: Store,
        *,
        signal_problem: str | None = None,
        now: float | None = None,
        force: bool = False,
    ) -> tuple[list[WindowRecord], list[Transition]]:
        """Step the alarm with the pending verdicts and write everything in one transaction.

        Parameters
        ----------
        store : Store
        signal_problem : {'bad', 'stale', 'missing', 'clock_ahead'} or None
            What the service knows is wrong with the signals now.
        now : float, optional
            Wall-clock time of the commit, Unix s (for the row's ``updated_at``).
        force : bool
            Write the state even when nothing changed (no verdict, no note, the same
            signal problem as at the last commit); otherwise such a commit is skipped.

        Returns
        -------
        records, transitions
            What was written.
        """
        prepared = self.prepare_commit(signal_problem=signal_problem, now=now, force=force)
        if prepared is None:
            return [], []
        result = prepared[0].run(store)
        self.committed(result)
        return result.records, result.transitions

    def prepare_commit(
        self,
        *,
        signal_problem: str | None = None,
        now: float | None = None,
        force: bool = False,
    ) -> tuple[CommitJob, WindowRecord | None] | None:
        """Hand what waits to be written over to a :class:`CommitJob` (None: nothing to).

        The monitor takes the job's outcome as judged from its own copy of the alarm
        (:meth:`preview`) until :meth:`committed` gives it the stored one, so it can
        go on with new samples while the job is written (on the store writer's
        thread). Returns the job and the last pending window's record (or None).
        """
        if not force and not self.needs_commit(signal_problem):
            return None
        job = CommitJob(
            cfg=self.cfg,
            pending=tuple(self._pending),
            notes=tuple(self._notes),
            last_time=self.last_time,
            detector=self._detector_state(),
            status=self.status,
            reasons=self.reasons,
            evidence=self.last_evidence,
            signal_problem=signal_problem,
            now=float(now if now is not None else 0.0),
            recent=tuple(self._recent),
            late=tuple(self._late),
        )
        j = self._judge(self.alarm, self.seq, signal_problem)
        self._pending.clear()
        self._late.clear()
        self._notes.clear()
        self._queue_diagnoses(job.pending, j)  # windows given up: noted for the next commit
        self._last_problem = signal_problem
        self._committed_once = True
        self.last_evidence = j.evidence
        self.alarm, self.status, self.reasons = j.alarm, j.status, j.reasons
        self.seq += len(job.pending)
        self.in_flight += 1
        return job, (j.records[-1] if j.records else None)

    def committed(self, result: CommitResult) -> None:
        """Take a written job's outcome (the alarm as stored) once no later job is pending."""
        self.in_flight -= 1
        if self.in_flight == 0:
            self.alarm, self.seq, self.status = result.alarm, result.seq, result.status
            self.reasons, self.last_evidence = result.reasons, result.evidence

    def preview(
        self, signal_problem: str | None = None
    ) -> tuple[AlarmStatus, NE107, tuple[str, ...], WindowRecord | None]:
        """What :meth:`commit` would make of the pending verdicts, without writing.

        Steps the monitor's own copy of the alarm (the last committed one, or one an
        operator changed through the monitor), so the status can be shown before the
        store has written it. Returns the alarm, the NE 107 status and reasons, and the
        last pending window's record (None when nothing is pending).
        """
        j = self._judge(self.alarm, self.seq, signal_problem)
        return j.alarm, j.status, j.reasons, (j.records[-1] if j.records else None)

    def _judge(self, alarm: AlarmStatus, seq: int, signal_problem: str | None) -> Judgement:
        """The pending verdicts judged from ``alarm``, numbered after ``seq``.

        The last judgement is kept and given again while its inputs are the same objects
        (a commit right after the status was shown judges nothing twice).
        """
        key = (alarm, self.status, self.reasons, self.last_evidence, *self._pending)
        c = self._judged
        if (
            c is not None
            and c[1] == (seq, signal_problem)
            and len(c[0]) == len(key)
            and all(a is b for a, b in zip(c[0], key, strict=True))
        ):
            return c[2]
        j = judge(
            self.cfg,
            self._pending,
            alarm=alarm,
            seq=seq,
            status=self.status,
            reasons=self.reasons,
            evidence=self.last_evidence,
            signal_problem=signal_problem,
            recent=tuple(self._recent),
        )
        self._judged = (key, (seq, signal_problem), j)
        return j

    def needs_commit(self, signal_problem: str | None = None) -> bool:
        """Whether :meth:`commit` would write: verdicts or notes wait, or the problem changed."""
        return bool(
            self._pending
            or self._late
            or self._notes
            or signal_problem != self._last_problem
            or not self._committed_once
        )

    @property
    def pending(self) -> list[PendingWindow]:
        """Verdicts not yet committed."""
        return list(self._pending)


def _when(t: float) -> str:
    """``t`` (Unix s) as ISO 8601, or as a number where no date-time can hold it."""
    try:
        return str(to_datetime(t))
    except (OverflowError, ValueError, OSError):
        return f"{t:.6g} (Unix s)"
