"""The one table of recommended actions, and the valve's condition in words."""

from __future__ import annotations

import pytest

from valvewatch._advice import ADVICE, advice, condition_words, signals_lost_words
from valvewatch.diagnosis import hypothesis_kinds


def test_every_fault_kind_a_diagnosis_names_has_an_action():
    kinds = set(hypothesis_kinds()) | {"unknown", "signals_lost"}
    assert kinds == set(ADVICE)
    assert all(advice(k) and advice(k) == ADVICE[k].action for k in kinds)
    assert advice(None) == "" and advice("no such kind") == ""


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (
            ("friction", 9.96, "% of stroke", 5.0),
            "friction rose from 5.0 % to about 10 % of stroke",
        ),
        (
            ("friction", 3.2, "% of stroke", 5.0),
            "friction fell from 5.0 % to about 3.2 % of stroke",
        ),
        (("pressure_offset", -5.2, "kPa", 0.0), "input pressure about 5.2 kPa low"),
        (("pressure_offset", 7.8, "kPa", 0.0), "input pressure about 7.8 kPa high"),
        (("pressure_offset", 4.0, "%", 0.0), "input about 4 % high"),
        (("stroke_time", 3.04, "s", 2.0), "stroke time rose from 2.0 s to about 3 s"),
        (("time_constant", 0.61, "s", 0.3), "time constant rose from 0.3 s to about 0.61 s"),
        (
            ("sensor_bias", -3.0, "% of stroke", 0.0),
            "position transmitter reads about 3 % of stroke low",
        ),
        (
            ("sensor_gain", 1.05, "ratio", 1.0),
            "position transmitter reads about 5 % more travel than the stem makes",
        ),
    ],
)
def test_condition_words(args, words):
    assert condition_words(*args) == words


def test_condition_words_without_a_size_or_fault():
    assert condition_words(None, None, None) == ""
    assert condition_words("friction", None, "% of stroke") == "friction (size not estimated)"
    assert condition_words("unknown", None, None).startswith("a fault no single cause explains")
    assert signals_lost_words("14:02 UTC") == "signals lost since 14:02 UTC"
    assert signals_lost_words(None) == "signals lost"
