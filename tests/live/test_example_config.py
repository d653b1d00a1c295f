"""``valvewatch monitor --example-config FILE``: a commented configuration that loads."""

from __future__ import annotations

import shutil

from valvewatch.cli import main
from valvewatch.live.config import EXAMPLE_CONFIG, load_config


def test_the_example_loads_once_its_model_exists(tmp_path, model_file, capsys) -> None:
    cfg = tmp_path / "plant.toml"
    assert main(["monitor", "--example-config", str(cfg)]) == 0
    said = capsys.readouterr().err  # what it wrote and what to do next, as progress
    assert f"wrote {cfg}" in said and "valvewatch sim-plant" in said
    assert cfg.read_text(encoding="utf-8") == EXAMPLE_CONFIG
    assert sum(line.lstrip().startswith("#") for line in EXAMPLE_CONFIG.splitlines()) >= 10
    shutil.copy(model_file, tmp_path / "valve.json")
    loaded = load_config(cfg)
    assert [v.name for v in loaded.valves] == ["V001", "V002", "V003"]
    assert loaded.source.endpoint == "opc.tcp://127.0.0.1:4840"
    assert loaded.store_path == tmp_path / "plant-store"
    assert loaded.valves[0].tags == {"description": "feed valve V001"}


def test_an_existing_file_is_kept_without_force(tmp_path, capsys) -> None:
    cfg = tmp_path / "plant.toml"
    cfg.write_text("mine", encoding="utf-8")
    assert main(["monitor", "--example-config", str(cfg)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "already exists" in err and str(cfg) in err
    assert cfg.read_text(encoding="utf-8") == "mine"
    assert main(["-q", "monitor", "--example-config", str(cfg), "--force"]) == 0
    assert cfg.read_text(encoding="utf-8") == EXAMPLE_CONFIG


def test_config_or_example_but_one_of_them(tmp_path, capsys) -> None:
    assert main(["monitor"]) == 2
    assert "needs CONFIG.toml" in capsys.readouterr().err
    both = ["monitor", str(tmp_path / "a.toml"), "--example-config", str(tmp_path / "b.toml")]
    assert main(both) == 2
    assert "not both" in capsys.readouterr().err
    assert not (tmp_path / "b.toml").exists()
