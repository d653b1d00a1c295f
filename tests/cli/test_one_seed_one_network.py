"""One seed, one network: ``reproduce --seed N`` and ``demo --seed N`` train the same predictor."""

from __future__ import annotations

import json

import pytest

from valvewatch.cli import main

#: The parts of a model file that are the network: what it computes from its input.
NETWORK = ("orders", "scaling", "n_sigmoids", "weights", "members")


def _network(path) -> dict:
    doc = json.loads(path.read_text())
    assert doc["weights"]["sigmoid_out"], "the network has sigmoid units"
    return {k: doc.get(k) for k in NETWORK}


@pytest.mark.slow  # trains the paper's predictor twice
def test_reproduce_and_demo_train_the_same_network_for_a_seed(tmp_path):
    saved = tmp_path / "reproduce.json"
    png = tmp_path / "fig5.png"
    argv = ["-q", "reproduce", "fig5", "--seed", "0", "--samples", "200", "--out", str(png)]
    assert main([*argv, "--save-model", str(saved)]) == 0
    demo = tmp_path / "demo"
    assert main(["-q", "demo", "--out", str(demo), "--seed", "0", "--trials", "2"]) == 0
    # bit for bit: the JSON floats are the shortest repr of the float64 weights
    assert _network(saved) == _network(demo / "model.json")
    # and another seed is another network, so the comparison can fail
    other = tmp_path / "seed1.json"
    argv[argv.index("--seed") + 1] = "1"
    assert main([*argv, "--force", "--save-model", str(other)]) == 0
    assert _network(other)["weights"] != _network(saved)["weights"]


def test_save_model_is_refused_with_a_model_file(tmp_path, capsys):
    model = tmp_path / "m.json"
    model.write_text("{}")
    argv = ["reproduce", "fig5", "--model", str(model), "--save-model", str(tmp_path / "o.json")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--save-model" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_save_model_onto_the_out_file_is_refused(tmp_path, capsys):
    same = str(tmp_path / "r.json")
    argv = ["reproduce", "table1", "--trials", "2", "--out", same, "--save-model", same]
    assert main(argv) == 2
    assert "--save-model" in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()
