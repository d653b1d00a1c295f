"""The valve page's alarm configuration in words, not the configuration's keys."""

from __future__ import annotations

from valvewatch.live import AlarmConfig
from valvewatch.web._facts import alarm_rules


def test_the_default_alarm_configuration_in_words():
    assert alarm_rules(AlarmConfig()) == [
        ("priority", "low"),
        ("raised", "when 2 of the last 3 windows are faulty"),
        ("cleared", "after 3 normal windows in a row"),
        ("latching", "yes: held after its condition clears, until acknowledged"),
        ("chattering", "at 3 activations within 10 min"),
        ("longest shelve", "7 d"),
    ]


def test_other_settings_read_as_set():
    cfg = AlarmConfig(on_count=1, on_window=1, off_delay=1, latching=False,
                      chatter_span_s=90.0, max_shelve_s=7200.0, priority="high")  # fmt: skip
    words = dict(alarm_rules(cfg))
    assert words["raised"] == "when 1 of the last 1 windows are faulty"
    assert words["cleared"] == "after 1 normal window in a row"
    assert words["latching"] == "no"
    assert words["chattering"] == "at 3 activations within 90 s"
    assert words["longest shelve"] == "2 h" and words["priority"] == "high"
