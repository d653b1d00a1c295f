"""The monitor's TOML configuration: a good file loads, every problem is named in one line."""

from __future__ import annotations

import os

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
    assert "'stale_after_s' must be a finite number" in msg  # inf only where it means never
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


# --- a configuration that cannot lie: every finding of the issue, one line each ---------

SERVER = '\n[server]\nendpoint = "opc.tcp://127.0.0.1:4841"\n'


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        # input and position on the same node
        (
            lambda s: s.replace(
                'position = "ns=2;s=Plant/V001/Position"', 'position = "Plant/V001/Input"'
            ),
            "[[valve]] 1 (V001): 'input' and 'position' are the same node 'Plant/V001/Input'",
        ),
        # two valves on the same node
        (
            lambda s: s.replace(
                'input = "Objects/2:Plant/2:V002/2:Input"', 'input = "Plant/V001/Input"'
            ),
            "[[valve]] 2 (FV-101): 'input' 'Plant/V001/Input' is [[valve]] 1 (V001)'s input too",
        ),
        # [server] endpoint equal to [source]
        (
            lambda s: s + SERVER.replace("4841", "4840"),
            "[server]: 'endpoint' opc.tcp://127.0.0.1:4840 is [source]'s endpoint",
        ),
        (
            lambda s: s + SERVER.replace("127.0.0.1:4841", "0.0.0.0:4840"),
            "is [source]'s endpoint: the monitor would subscribe to itself",
        ),
        # dt different from the model's
        (
            lambda s: s.replace("max_gap_s = 0.5", "max_gap_s = 0.5\ndt = 0.2"),
            "[[valve]] 2 (FV-101): 'dt' 0.2 s is not the model's sample time 0.1 s",
        ),
        # endpoints with a NUL or a blank host
        (
            lambda s: s.replace("opc.tcp://127.0.0.1:4840", "opc.tcp://127.0.0.1\\u0000:4840"),
            "[source]: 'endpoint' must not hold control characters",
        ),
        (
            lambda s: s.replace("opc.tcp://127.0.0.1:4840", "opc.tcp:// :4840"),
            "'endpoint' must be opc.tcp://HOST:PORT",
        ),
        (
            lambda s: s.replace("opc.tcp://127.0.0.1:4840", "opc.tcp://:4840"),
            "'endpoint' must be opc.tcp://HOST:PORT",
        ),
        (
            lambda s: s.replace("127.0.0.1:4840", "127.0.0.1:0"),
            "'endpoint' needs a port 1..65535",
        ),
        # a node id ns=2;s=
        (
            lambda s: s.replace('"ns=2;s=Plant/V001/Position"', '"ns=2;s="'),
            "[[valve]] 1 (V001): 'position' is not a node id",
        ),
        (
            lambda s: s.replace('"ns=2;s=Plant/V001/Position"', '"ns=99999;i=5"'),
            "namespace index above 65535",
        ),
        # ranges of +-1e308
        (
            lambda s: s.replace("input_range = [20.0, 100.0]", "input_range = [-1e308, 1e308]"),
            "[[valve]] 1 (V001): 'input_range' must be engineering values within +-1e+09",
        ),
        # reconnect_min_s greater than reconnect_max_s
        (
            lambda s: s.replace("[store]", "reconnect_min_s = 40.0\n\n[store]"),
            "[source]: 'reconnect_min_s' (40) is greater than 'reconnect_max_s' (5)",
        ),
        # a NUL in the store path
        (
            lambda s: s.replace('path = "store"', 'path = "st\\u0000ore"'),
            "[store]: 'path' must not hold control",
        ),
        # numbers where they make no sense
        (
            lambda s: s.replace("[store]", "timeout_s = 1e300\n\n[store]"),
            "'timeout_s' must be at most 3600",
        ),
        (
            lambda s: s.replace("[store]", "max_ahead_s = nan\n\n[store]"),
            "'max_ahead_s' must be positive, got nan",
        ),
        (
            lambda s: s.replace("max_gap_s = 0.5", "max_gap_s = 0.05"),
            "'max_gap_s' 0.05 s is shorter than dt",
        ),
        (
            lambda s: s.replace("max_gap_s = 0.5", "max_gap_s = '0.5'"),
            "'max_gap_s' must be a number, got '0.5'",
        ),
        (
            lambda s: s.replace("max_gap_s = 0.5", "resample = 'cubic'"),
            "'resample' must be 'linear' or 'previous'",
        ),
        # security asked without its files
        (
            lambda s: s.replace("[store]", 'security = "Basic256Sha256,SignAndEncrypt"\n\n[store]'),
            "security 'Basic256Sha256,SignAndEncrypt' needs 'certificate', 'private_key', "
            "'server_certificate'",
        ),
        (
            lambda s: s.replace("[store]", 'security = "Basic128Rsa15,Sign"\n\n[store]'),
            "'security' must be 'POLICY,MODE'",
        ),
        (
            lambda s: s.replace("[store]", 'user = "ana"\n\n[store]'),
            "'user' needs exactly one of 'password'",
        ),
        # a [server] others can reach, without security and users
        (
            lambda s: s + SERVER.replace("127.0.0.1", "0.0.0.0"),
            "[server]: 'endpoint' opc.tcp://0.0.0.0:4841 is reachable from other machines: it "
            "needs 'security'",
        ),
        (
            lambda s: (
                s
                + SERVER
                + 'security = ["None", "Basic256Sha256,Sign"]\n'
                + 'certificate = "c"\nprivate_key = "k"\n'
            ),
            "'security' offers 'None' beside secure policies",
        ),
        (
            lambda s: s + SERVER + '[[server.user]]\nname = "ana"\nrole = "boss"\npassword = "x"\n',
            "[server]: user[0].role: must be 'operator' or 'viewer'",
        ),
    ],
)
def test_every_finding_is_one_line_naming_the_table_and_key(tmp_path, model_file, edit, message):
    with pytest.raises(ConfigError) as info:
        load_config(_write(tmp_path, edit(GOOD)))
    text = str(info.value)
    assert message in text and "\n" not in text and text.startswith(str(tmp_path)), text


def test_tilde_in_the_store_path_is_the_home_folder(tmp_path, model_file, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    cfg = load_config(_write(tmp_path, GOOD.replace('path = "store"', 'path = "~/plant-store"')))
    assert cfg.store_path == tmp_path / "home" / "plant-store"


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda p: p.mkdir(), "is a folder, not a configuration file"),
        (lambda p: os.mkfifo(p), "is not a regular file (a device, FIFO or socket)"),
        (lambda p: _sparse(p, 3 * 2**30), "is larger than the 4 MiB a configuration file may have"),
        (lambda p: p.write_bytes(b"\xff\xfe\x00garbage"), "not UTF-8 text"),
        (lambda p: p.write_text("a = " + "[" * 100_000 + "]" * 100_000), "nested more than 8 deep"),
        (lambda p: p.write_text("a = " + "[" * 20 + "]" * 20), "nested more than 8 deep"),
        (lambda p: p.write_text("a = " + "{b = " * 50 + "1" + "}" * 50), "nested more than 8 deep"),
    ],
)
def test_what_is_not_a_configuration_is_refused_before_it_is_read(tmp_path, make, message):
    path = tmp_path / "monitor.toml"
    make(path)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert message in str(info.value) and "\n" not in str(info.value), str(info.value)


def test_dev_zero_is_refused_without_reading_it():
    with pytest.raises(ConfigError, match="is not a regular file"):
        load_config("/dev/zero")


def _sparse(path, size):
    with open(path, "wb") as fh:
        fh.truncate(size)


def test_warnings_where_it_may_be_legitimate(tmp_path, model_file):
    text = GOOD.replace("[store]", "max_ahead_s = inf\n\n[store]") + SERVER
    cfg = load_config(_write(tmp_path, text))
    assert any("'max_ahead_s' is inf" in w for w in cfg.warnings)
    assert any("Acknowledge, Shelve and Unshelve are refused" in w for w in cfg.warnings)
    assert all(w.startswith(str(tmp_path)) and "\n" not in w for w in cfg.warnings)
    assert cfg.server is not None and cfg.server.endpoint == "opc.tcp://127.0.0.1:4841"


def test_tag_metadata_is_read_with_each_valve_and_checked(tmp_path, model_file):
    tagged = GOOD.replace(
        'name = "V001"\n',
        'name = "V001"\ndescription = "Feed water control"\narea = "Boiler house"\nunit = "%"\n',
    )
    a, b = load_config(_write(tmp_path, tagged)).valves
    assert a.tags == {"description": "Feed water control", "area": "Boiler house", "unit": "%"}
    assert b.tags == {}
    for value, words in (
        (f'"{"x" * 201}"', "'description' must be at most 200 characters, got 201"),
        ('"two\\nlines"', "'description' must not hold control characters"),
        ("3", "'description' must be a string, got 3"),
    ):
        bad = GOOD.replace('name = "V001"\n', f'name = "V001"\ndescription = {value}\n')
        with pytest.raises(ConfigError) as e:
            load_config(_write(tmp_path, bad))
        assert "[[valve]] 1 (V001): " + words in str(e.value) and "\n" not in str(e.value)


def test_the_web_table_is_kept_for_the_dashboard(tmp_path, model_file):
    cfg = load_config(_write(tmp_path, GOOD + '[web]\nport = 8123\nhost = "127.0.0.1"\n'))
    assert cfg.web == {"port": 8123, "host": "127.0.0.1"}
    assert load_config(_write(tmp_path, GOOD)).web is None
    with pytest.raises(ConfigError, match=r"monitor\.toml: \[web\]: must be a table"):
        load_config(_write(tmp_path, "web = 3\n" + GOOD))
