"""The monitor's TOML configuration: a good file loads, every problem is named in one line."""

from __future__ import annotations

import pytest

from valvewatch.live.config import ConfigError, load_config
from valvewatch.model import ValveModel

GOOD = """
[source]
endpoint = "opc.tcp://127.0.0.1:4840"
namespace = "urn:valvewatch:sim-plant"

[store]
path = "store"

[alarm]
on_count = 2
on_window = 4

[[valve]]
name = "V001"
model = "v.json"
input = "Plant/V001/Input"
position = "ns=2;s=Plant/V001/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]

[[valve]]
name = "FV-101"
model = "v.json"
input = "Objects/2:Plant/2:V002/2:Input"
position = "Plant/V002/Position"
input_range = [20, 100]
position_range = [0, 100]
max_gap_s = 0.5
alarm = { off_delay = 5 }
"""


def _write(tmp_path, text):
    p = tmp_path / "monitor.toml"
    p.write_text(text)
    return p


def test_good_config(tmp_path, model_file):
    cfg = load_config(_write(tmp_path, GOOD))
    assert cfg.source.endpoint == "opc.tcp://127.0.0.1:4840"
    assert cfg.store_path == (tmp_path / "store").resolve()
    a, b = cfg.valves
    assert (a.name, a.input, a.position) == (
        "V001",
        "Plant/V001/Input",
        "ns=2;s=Plant/V001/Position",
    )
    assert b.input == "2:Plant/2:V002/2:Input"
    assert a.dt == 0.1 and a.window == 160 and a.max_gap_s == pytest.approx(0.3)
    assert b.max_gap_s == 0.5
    assert a.alarm.on_window == 4 and a.alarm.off_delay == 3
    assert b.alarm.on_window == 4 and b.alarm.off_delay == 5
    assert a.rule.threshold_ == pytest.approx(0.05)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda s: s.replace('[source]\nendpoint = "opc.tcp://127.0.0.1:4840"', "[source]"),
            "[source]: 'endpoint' is missing",
        ),
        (lambda s: s.replace("opc.tcp://127.0.0.1:4840", "http://x"), "opc.tcp://HOST:PORT"),
        (lambda s: s.replace('path = "store"', "path = 3"), "[store]: 'path' must be"),
        (lambda s: s.replace("on_window = 4", "on_window = 1"), "[alarm]"),
        (
            lambda s: s.replace('model = "v.json"', 'model = "nope.json"', 1),
            "[[valve]] 1 (V001): 'model': ",
        ),
        (lambda s: s.replace("input_range = [20.0, 100.0]", ""), "'input_range' is missing"),
        (
            lambda s: s.replace("position_range = [0.0, 100.0]", "position_range = [1, 1]"),
            "'position_range' must be two different numbers",
        ),
        (lambda s: s.replace('name = "FV-101"', 'name = "V001"'), "used twice"),
        (lambda s: s.replace('name = "FV-101"', 'name = "bad name"'), "'name'"),
        (
            lambda s: s.replace('namespace = "urn:valvewatch:sim-plant"', ""),
            "needs [source] namespace",
        ),
        (lambda s: s.replace("max_gap_s = 0.5", "max_gap_s = -1"), "'max_gap_s' must be positive"),
        (lambda s: s + "\n[extra]\n", "unknown key 'extra'"),
        (lambda s: s.replace("[[valve]]", "[[valv]]"), "no valve is configured"),
        (lambda s: s.replace("[store]", "[store"), "not valid TOML"),
    ],
)
def test_bad_config_is_one_line(tmp_path, model_file, edit, message):
    with pytest.raises(ConfigError) as info:
        load_config(_write(tmp_path, edit(GOOD)))
    text = str(info.value)
    assert message in text and "\n" not in text and text.startswith(str(tmp_path))


def test_all_problems_reported_together(tmp_path, model_file):
    bad = GOOD.replace('path = "store"', "").replace("input_range = [20.0, 100.0]", "")
    with pytest.raises(ConfigError, match=r"2 problems: .*'path' is missing.*'input_range'"):
        load_config(_write(tmp_path, bad))


def test_missing_file_and_model_without_rule(tmp_path, small_model):
    with pytest.raises(ConfigError, match="no such configuration file"):
        load_config(tmp_path / "none.toml")
    small_model[0].save(tmp_path / "v.json")  # the predictor alone: no rule
    with pytest.raises(ConfigError, match="has no calibrated rule"):
        load_config(_write(tmp_path, GOOD))


def test_frozen_limits_and_publishing_interval(tmp_path, model_file):
    import math

    cfg = load_config(_write(tmp_path, GOOD))
    a = cfg.valves[0]
    # defaults: the longer of 60 s and one window for the position, off for the input
    assert a.frozen_after_s == 60.0 and math.isinf(a.input_frozen_after_s)
    assert cfg.source.publishing_interval_s is None
    text = GOOD.replace(
        'namespace = "urn:valvewatch:sim-plant"',
        'namespace = "urn:valvewatch:sim-plant"\npublishing_interval_s = 0.5',
    ).replace("max_gap_s = 0.5", "max_gap_s = 0.5\nfrozen_after_s = inf\ninput_frozen_after_s = 30")
    cfg = load_config(_write(tmp_path, text))
    assert cfg.source.publishing_interval_s == 0.5
    b = cfg.valves[1]
    assert math.isinf(b.frozen_after_s) and b.input_frozen_after_s == 30.0
    bad = GOOD.replace("max_gap_s = 0.5", "frozen_after_s = -1\nstale_after_s = inf")
    with pytest.raises(ConfigError) as e:
        load_config(_write(tmp_path, bad))
    msg = str(e.value)
    assert "'frozen_after_s' must be positive" in msg
    assert "'stale_after_s' must be a number" in msg  # inf only where it means "never"
    assert "\n" not in msg


def _with_mapping(model_path, input_range, output_range, output_unit="%"):
    """The model file at ``model_path`` with a data mapping recording these ranges."""
    from valvewatch.model import DataMapping

    opts = {
        "input_col": "p", "output_col": "x", "time_col": "t", "input_range": input_range,
        "output_range": output_range, "input_unit": "kPa", "output_unit": output_unit,
        "dt": 0.1, "layout": "wide", "tag_col": None, "value_col": None, "quality_col": None,
        "delimiter": None, "decimal": None, "mat_var": None, "mat_channels": "auto",
        "max_gap": None, "resample": "linear", "duplicates": "error", "missing_values": [],
        "time_format": None,
    }  # fmt: skip
    model = ValveModel.load(model_path)
    model = model.replace(data_mapping=DataMapping(opts, "p", "x", "kPa", output_unit))
    model_path.unlink()
    model.save(model_path)


def test_ranges_left_out_come_from_the_model_file_and_given_ones_override(tmp_path, model_file):
    _with_mapping(model_file, (30.0, 90.0), (-1.0, 101.0))
    text = GOOD.replace("input_range = [20.0, 100.0]\n", "").replace(
        "position_range = [0.0, 100.0]\n", ""
    )
    a, b = load_config(_write(tmp_path, text)).valves
    assert (a.input_range, a.position_range) == ((30.0, 90.0), (-1.0, 101.0))
    assert (b.input_range, b.position_range) == ((20.0, 100.0), (0.0, 100.0))


def test_a_left_out_range_the_model_does_not_record_is_named(tmp_path, model_file):
    text = GOOD.replace("position_range = [0.0, 100.0]\n", "")
    with pytest.raises(ConfigError, match="'position_range' is missing and the model records none"):
        load_config(_write(tmp_path, text))
