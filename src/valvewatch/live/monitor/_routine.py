"""The monitor's routine-data judgement: the model's ``routine`` section, window by window.

When the valve's model file has a ``routine`` section (the healthy physical model's
detector, :mod:`valvewatch.pipeline._routine`) and the model's sample time is the
detector's, the monitor gives every window the verdict ``detect`` gives it on the same
samples (one of ``normal``, ``faulty``, ``not enough excitation``, ``outside the trained
envelope``, ``signal problem``): a :class:`~valvewatch.diagnosis.SegmentJudge` runs beside
the neural predictor's streaming detector on the same segment, carrying the physical
model's state from window to window, and restarts with it at every gap. Only a ``faulty``
verdict counts toward the alarm; the others are stored in the window's ``verdict`` and
give the NE 107 status its reason. A model without the section keeps the rule's two
verdicts, as before.

A monitor that resumes a segment after a restart starts the physical model again on the
samples it kept (its last two windows): the windows from there on are judged as ``detect``
judges a record that starts at those samples.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from ...detection import FAULTY
from ...diagnosis import PhysicalDetector, SegmentJudge, WindowJudgement
from ..config import ValveConfig

__all__ = ["FAULTY", "RoutineJudge", "routine_judge"]

logger = logging.getLogger(__name__)


class RoutineJudge:
    """The routine-data judgement of the monitor's current segment.

    Parameters
    ----------
    detector : PhysicalDetector
        The model's detector, with the monitor's window.
    first : int
        The segment index of the first sample it is given (0: the segment's start).
    """

    def __init__(self, detector: PhysicalDetector, first: int = 0) -> None:
        self.detector = detector
        self.first = int(first)
        self._judge = SegmentJudge(detector)

    def restarted(self, first: int = 0) -> RoutineJudge:
        """A judge of a new segment (or of one resumed at segment index ``first``)."""
        return RoutineJudge(self.detector, first)

    def add(self, u: NDArray[np.float64], y: NDArray[np.float64]) -> None:
        """The segment's next samples, normalised."""
        self._judge.add(u, y)

    def judge(self, start: int, end: int) -> WindowJudgement:
        """The verdict of the window ``[start, end)`` (segment indices)."""
        return self._judge.judge(start - self.first, end - self.first)


def routine_judge(cfg: ValveConfig) -> RoutineJudge | None:
    """The routine judgement of ``cfg``'s model, or None (no section; or one made at
    another sample time than the model's, which ``detect`` also leaves to the rule)."""
    model = cfg.model
    section = getattr(model, "routine", None)
    if section is None:
        return None
    from ...pipeline import routine_detector

    det = routine_detector(section, cfg.model_path)
    if abs(det.fit.dt - cfg.dt) > 1e-9 * det.fit.dt:
        logger.warning(
            "%s: the routine-data judgement was trained at %g s, the model runs at %g s; "
            "the rule's two verdicts are given",
            cfg.name,
            det.fit.dt,
            cfg.dt,
        )
        return None
    return RoutineJudge(replace(det, window=int(cfg.window)))
