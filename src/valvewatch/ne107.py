"""NAMUR NE 107 status, as the OPC UA DI ``DeviceHealthEnumeration``: the one type that
the monitor (:mod:`valvewatch.live`), the fleet's persistence rule
(:mod:`valvewatch.fleet`) and the dashboard (:mod:`valvewatch.web`) share.

=========================  ====  ========================
NE 107 label               code  member
=========================  ====  ========================
Good                       0     ``NORMAL``
Failure                    1     ``FAILURE``
Function check             2     ``CHECK_FUNCTION``
Out of specification       3     ``OFF_SPEC``
Maintenance required       4     ``MAINTENANCE_REQUIRED``
=========================  ====  ========================

>>> NE107.MAINTENANCE_REQUIRED.label, int(NE107.MAINTENANCE_REQUIRED)
('Maintenance required', 4)
>>> NE107.from_label("Good") is NE107.NORMAL
True
"""

from __future__ import annotations

import enum

from ._errors import ParameterError

__all__ = ["NE107"]


class NE107(enum.IntEnum):
    """NE 107 status with the codes of OPC UA DI ``DeviceHealthEnumeration``."""

    NORMAL = 0
    FAILURE = 1
    CHECK_FUNCTION = 2
    OFF_SPEC = 3
    MAINTENANCE_REQUIRED = 4

    @property
    def label(self) -> str:
        """NE 107's name for the status ("Good", "Failure", ...)."""
        return _LABELS[self]

    @property
    def key(self) -> str:
        """A lower-case name for files and JSON (``"maintenance_required"``)."""
        return self.name.lower()

    @classmethod
    def from_label(cls, label: str) -> NE107:
        """The status NE 107 calls ``label`` ("Good", "Maintenance required", ...)."""
        for status, text in _LABELS.items():
            if text == label:
                return status
        raise ParameterError(
            f"{label!r} is not an NE 107 status; expected one of "
            + ", ".join(repr(t) for t in _LABELS.values())
        )


_LABELS = {
    NE107.NORMAL: "Good",
    NE107.FAILURE: "Failure",
    NE107.CHECK_FUNCTION: "Function check",
    NE107.OFF_SPEC: "Out of specification",
    NE107.MAINTENANCE_REQUIRED: "Maintenance required",
}
