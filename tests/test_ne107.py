"""The one NE 107 type: codes and labels of DESIGN.md, shared by live, fleet and web."""

from __future__ import annotations

import pytest

from valvewatch import ParameterError, fleet, live
from valvewatch.ne107 import NE107


def test_codes_and_labels_are_those_of_the_device_health_enumeration():
    assert [(s.name, int(s), s.label) for s in NE107] == [
        ("NORMAL", 0, "Good"),
        ("FAILURE", 1, "Failure"),
        ("CHECK_FUNCTION", 2, "Function check"),
        ("OFF_SPEC", 3, "Out of specification"),
        ("MAINTENANCE_REQUIRED", 4, "Maintenance required"),
    ]
    assert NE107.OFF_SPEC.key == "off_spec"


def test_a_label_gives_its_status_back():
    assert all(NE107.from_label(s.label) is s for s in NE107)
    with pytest.raises(ParameterError, match="'Fine' is not an NE 107 status"):
        NE107.from_label("Fine")


def test_live_and_fleet_export_the_same_type():
    assert live.NE107 is NE107 and fleet.NE107 is NE107
