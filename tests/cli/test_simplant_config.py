"""``sim-plant --example-config`` and ``--config``: a commented plant file, valid as written."""

from __future__ import annotations

import tomllib

import pytest

from valvewatch.cli import build_parser, main
from valvewatch.cli._simplant import settings_of
from valvewatch.live import PlantFault
from valvewatch.live.config import (
    EXAMPLE_CONFIG,
    PLANT_EXAMPLE_CONFIG,
    ConfigError,
    load_plant_config,
)


def _args(*argv: str):
    return build_parser().parse_args(["sim-plant", *argv])


def test_example_config_is_written_once_and_replaced_only_with_force(tmp_path, capsys) -> None:
    out = tmp_path / "plant-sim.toml"
    assert main(["sim-plant", "--example-config", str(out)]) == 0
    assert out.read_text("utf-8") == PLANT_EXAMPLE_CONFIG
    out.write_text("# mine\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["sim-plant", "--example-config", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "already exists" in err and "--force" in err
    assert out.read_text("utf-8") == "# mine\n"
    assert main(["sim-plant", "--example-config", str(out), "--force"]) == 0
    assert out.read_text("utf-8") == PLANT_EXAMPLE_CONFIG


def test_the_example_is_commented_valid_and_the_plant_the_monitor_example_watches(
    tmp_path,
) -> None:
    path = tmp_path / "p.toml"
    path.write_text(PLANT_EXAMPLE_CONFIG, encoding="utf-8")
    assert sum(ln.lstrip().startswith("#") for ln in PLANT_EXAMPLE_CONFIG.splitlines()) >= 8
    cfg = load_plant_config(path)
    assert cfg.plant["valves"] == 3 and cfg.plant["dt"] == 0.1
    assert cfg.faults == (
        PlantFault("V002", "friction", 0.10, 120.0, 300.0),
        PlantFault("V003", "offset", -5.0, 120.0),
    )
    monitor = tomllib.loads(EXAMPLE_CONFIG)
    assert monitor["source"]["endpoint"] == cfg.plant["endpoint"]
    assert [v["name"] for v in monitor["valve"]] == ["V001", "V002", "V003"]


def test_options_given_win_over_the_file_and_defaults_fill_the_rest(tmp_path) -> None:
    path = tmp_path / "p.toml"
    path.write_text(PLANT_EXAMPLE_CONFIG, encoding="utf-8")
    args = _args("--config", str(path), "--speed", "5", "--fault", "V001:offset:-2:10")
    faults = settings_of(args)
    assert args.speed == 5.0 and args.valves == 3 and args.noise_std == 0.002
    assert args.endpoint == "opc.tcp://127.0.0.1:4840" and args.duration is None
    assert [f.valve for f in faults] == ["V002", "V003", "V001"]
    plain = _args("--endpoint", "opc.tcp://127.0.0.1:0", "--valves", "2")
    assert settings_of(plain) == []
    assert (plain.dt, plain.speed, plain.noise_std, plain.seed) == (0.1, 1.0, 0.0, 0)


def test_every_problem_of_a_file_is_named_with_its_table_and_key(tmp_path, capsys) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(
        '[plant]\nvalves = 2\ndt = -1\ncolour = "red"\n'
        '[[fault]]\nvalve = "V007"\nkind = "friction"\nsize = 0.1\nstart_s = 5\n'
        '[[fault]]\nvalve = "V001"\nkind = "friction"\n',
        encoding="utf-8",
    )
    with pytest.raises(ConfigError) as exc:
        load_plant_config(path)
    text = str(exc.value)
    assert text.startswith(f"{path}: 5 problems: ")
    for part in (
        "[plant] dt: expected a sample time > 0",
        "unknown key 'colour'",
        "[[fault]] #1 valve: 'V007' is not one of V001..V002",
        "[[fault]] #2: missing key 'size'",
        "[[fault]] #2: missing key 'start_s'",
    ):
        assert part in text
    assert main(["sim-plant", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_without_endpoint_nor_config_the_error_names_the_option(capsys) -> None:
    assert main(["sim-plant", "--valves", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--endpoint is required" in err


@pytest.mark.slow
def test_sim_plant_serves_the_example_configuration(tmp_path, capsys) -> None:
    pytest.importorskip("asyncua")
    path = tmp_path / "p.toml"
    assert main(["-q", "sim-plant", "--example-config", str(path)]) == 0
    argv = ["sim-plant", "--config", str(path), "--endpoint", "opc.tcp://127.0.0.1:0",
            "--speed", "20", "--duration", "10"]  # fmt: skip
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "3 valves (V001..V003)" in err and "speed x20" in err
    assert "fault: V002 friction 0.1 from 120 s over 300 s" in err
    assert "published 100 samples per valve" in err
