"""`valvewatch train A.csv B.csv ...`: several recordings, each its own segment."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from valvewatch.cli import main
from valvewatch.excitation import band_limited_uniform
from valvewatch.valve import simulate

FAST = ["--sigmoids", "2", "--starts", "1", "--na", "1", "--nb", "1", "--nk", "1",
        "--n-du", "0", "--selection", "nrmse", "--references", "0", "--seed", "3"]  # fmt: skip


def _piece(seed: int, n: int, t0: float) -> pd.DataFrame:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    y = simulate(u, dt=0.1, noise_std=0.002, rng=g)
    return pd.DataFrame(
        {"time_s": t0 + 0.1 * np.arange(n), "pressure_kpa": 20 + 80 * u, "position": y}
    )


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("pieces")
    a, b = _piece(1, 1400, 0.0), _piece(2, 600, 0.0)
    va, vb = _piece(3, 400, 0.0), _piece(4, 400, 0.0)
    out = {}
    for name, df in (("a", a), ("b", b), ("va", va), ("vb", vb)):
        out[name] = d / f"{name}.csv"
        df.to_csv(out[name], index=False)
    # the same two pieces in one file, the second after a gap of 100 s
    joined = pd.concat([a, b.assign(time_s=b["time_s"] + 70.0 + 100.0)])
    out["ab"] = d / "ab.csv"
    joined.to_csv(out["ab"], index=False)
    vjoined = pd.concat([va, vb.assign(time_s=vb["time_s"] + 40.0 + 100.0)])
    out["vab"] = d / "vab.csv"
    vjoined.to_csv(out["vab"], index=False)
    return out


def _train(tmp_path: Path, name: str, *argv: str) -> dict:
    model = tmp_path / f"{name}.json"
    assert main(["-q", "train", *argv, "--out", str(model), *FAST]) == 0
    return json.loads(model.read_text())


def _same_network(m1: dict, m2: dict) -> None:
    assert m1["weights"] == m2["weights"]
    assert m1["scaling"] == m2["scaling"]
    assert m1["training"]["train_segments"] == m2["training"]["train_segments"]


def test_two_files_train_as_one_file_with_a_gap(files, tmp_path) -> None:
    two = _train(tmp_path, "two", str(files["a"]), str(files["b"]))
    one = _train(tmp_path, "one", str(files["ab"]))
    _same_network(two, one)
    assert two["training"]["n_train"] == one["training"]["n_train"]
    assert two["training"]["data"] == [str(files["a"]), str(files["b"])]


def test_held_out_part_is_the_tail_of_the_last_file(files, tmp_path) -> None:
    two = _train(tmp_path, "two", str(files["a"]), str(files["b"]))
    # 25 % of 2000 samples = 500, all from the end of b: both files train (2 segments)
    assert two["training"]["train_segments"] == 2
    assert two["training"]["n_train"] == 2000 - 500 and two["training"]["n_val"] == 500


def test_several_validation_files(files, tmp_path) -> None:
    two = _train(
        tmp_path, "v2", str(files["a"]), str(files["b"]),
        "--validation", str(files["va"]), str(files["vb"]),
    )  # fmt: skip
    one = _train(tmp_path, "v1", str(files["ab"]), "--validation", str(files["vab"]))
    _same_network(two, one)
    assert two["training"]["n_val"] == 800 and two["training"]["train_segments"] == 2
    # the single file would give a different model: the files are not ignored
    only_a = _train(tmp_path, "a", str(files["a"]), "--validation", str(files["va"]))
    assert only_a["weights"] != two["weights"]


def test_files_of_different_sample_times_are_refused(files, tmp_path, capsys) -> None:
    slow = _piece(5, 500, 0.0)
    slow["time_s"] = 0.2 * np.arange(500)
    p = tmp_path / "slow.csv"
    slow.to_csv(p, index=False)
    rc = main(["-q", "train", str(files["a"]), str(p), "--out", str(tmp_path / "m.json"), *FAST])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sample time" in err[0]


def test_orders_not_given_are_searched_and_printed(files, tmp_path, capsys) -> None:
    model = tmp_path / "auto.json"
    argv = ["train", str(files["a"]), "--out", str(model), "--sigmoids", "2", "--starts", "1",
            "--nb", "1", "--n-du", "0", "--selection", "nrmse", "--references", "0"]  # fmt: skip
    capsys.readouterr()
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "order search (4 candidates" in out and "<- chosen" in out
    doc = json.loads(model.read_text())
    search = doc["training"]["order_search"]
    assert len(search) == 4 and {t["nb"] for t in search} == {1}
    best = min(search, key=lambda t: t["validation_nrmse"])
    assert (doc["orders"]["na"], doc["orders"]["nk"]) == (best["na"], best["nk"])
    # the file's estimator parameters are the chosen orders (refits use them)
    assert doc["estimator"]["na"] == best["na"] and doc["estimator"]["nk"] == best["nk"]


def test_given_orders_are_not_searched(files, tmp_path, capsys) -> None:
    capsys.readouterr()
    _train(tmp_path, "fixed", str(files["a"]))
    assert "order search" not in capsys.readouterr().out
