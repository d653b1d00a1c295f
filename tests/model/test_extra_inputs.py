"""Extra measured inputs: a multi-input NARX predictor, with known answers and round trips."""

from __future__ import annotations

import json

import numpy as np
import pytest

from valvewatch._errors import ModelFileError, ParameterError
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import (
    FORMAT_VERSION,
    DataMapping,
    ExtraInput,
    NarxPredictor,
    Orders,
    ValveModel,
    load_model,
    select_orders,
)

NOISE = 0.002


def plant(
    u: np.ndarray, v: np.ndarray, rng: np.random.Generator, noise: float = NOISE
) -> tuple[np.ndarray, np.ndarray]:
    """``x_k = 0.5 + 0.4 tanh(2.5 (0.7 (x_{k-1} - .5) + 0.6 (u_{k-1} - .5) + 0.6 (v_{k-1} - .5)))``:
    a saturating first-order plant driven by two inputs; returns (x, x + white noise)."""
    x = np.empty(u.size)
    x[0] = 0.5
    for k in range(1, u.size):
        z = 0.7 * (x[k - 1] - 0.5) + 0.6 * (u[k - 1] - 0.5) + 0.6 * (v[k - 1] - 0.5)
        x[k] = 0.5 + 0.4 * np.tanh(2.5 * z)
    return x, x + noise * rng.standard_normal(u.size)


@pytest.fixture(scope="module")
def records() -> dict[str, np.ndarray]:
    g = np.random.default_rng(3)
    u, v = band_limited_uniform(3000, rng=1), band_limited_uniform(3000, rng=2)
    _, y = plant(u, v, g)
    ut, vt = band_limited_uniform(2000, rng=11), band_limited_uniform(2000, rng=12)
    xt, yt = plant(ut, vt, g)
    return {"u": u, "v": v, "y": y, "ut": ut, "vt": vt, "yt": yt, "xt": xt}


KW = {"na": 1, "nb": 1, "nk": 1, "n_sigmoids": 4, "n_starts": 2, "selection_starts": 0, "rng": 0}


@pytest.fixture(scope="module")
def multi(records: dict[str, np.ndarray]) -> NarxPredictor:
    r = records
    return NarxPredictor(**KW).fit(r["u"], r["y"], extra=r["v"][:, None])


def test_two_input_plant_fits_to_noise_and_one_input_cannot(
    records: dict[str, np.ndarray], multi: NarxPredictor
) -> None:
    r = records
    single = NarxPredictor(**KW).fit(r["u"], r["y"])
    r1 = r["yt"][1:] - single.predict(r["ut"], y_init=r["yt"][0])[1:]
    r2 = r["yt"][1:] - multi.predict(r["ut"], y_init=r["yt"][0], extra=r["vt"][:, None])[1:]
    rms1, rms2 = float(np.sqrt(np.mean(r1**2))), float(np.sqrt(np.mean(r2**2)))
    # the residual of the right model is the measurement noise; without v it is 50x that
    assert rms2 < 1.15 * NOISE
    assert rms1 > 30 * NOISE
    assert multi.orders_.extra == ((1, 1),)
    assert multi.n_extra_inputs_ == 1
    assert multi.orders_.names() == ["u[k-1]", "y[k-1]", "u2[k-1]"]


def test_extra_inputs_lags_follow_the_outputs_and_count_in_max_lag() -> None:
    o = Orders(na=2, nb=2, nk=0, n_du=1, extra=((3, 1), (1, 0)))
    assert o.n_regressors == 2 + 1 + 2 + 3 + 1
    assert o.max_lag == 3  # u2[k-3]
    assert o.names()[5:] == ["u2[k-1]", "u2[k-2]", "u2[k-3]", "u3[k]"]
    assert Orders(na=1, nb=1, nk=1).n_regressors == 2  # no extra inputs: as before
    for bad in (((0, 1),), ((1, -1),), ((1,),), [(1, 1)], ((1, 1),) * 17):
        with pytest.raises(ParameterError, match="extra"):
            Orders(extra=bad)  # type: ignore[arg-type]


def test_predict_needs_the_extra_inputs_of_a_multi_input_model(
    records: dict[str, np.ndarray], multi: NarxPredictor
) -> None:
    r = records
    with pytest.raises(ParameterError, match="extra measured input"):
        multi.predict(r["ut"])
    with pytest.raises(ParameterError, match="shape"):
        multi.predict(r["ut"], extra=np.zeros((r["ut"].size, 2)))
    with pytest.raises(ParameterError, match="NaN"):
        multi.predict(r["ut"], extra=np.full((r["ut"].size, 1), np.nan))
    single = NarxPredictor(**KW).fit(r["u"][:1500], r["y"][:1500])
    with pytest.raises(ParameterError, match="has none"):
        single.predict(r["ut"], extra=r["vt"][:, None])
    # a 1-D extra is the one extra input's column
    a = multi.predict(r["ut"], extra=r["vt"])
    b = multi.predict(r["ut"], extra=r["vt"][:, None])
    assert np.array_equal(a, b)


def test_batch_and_one_step_prediction_with_extra_inputs(
    records: dict[str, np.ndarray], multi: NarxPredictor
) -> None:
    r = records
    ub = np.vstack([r["ut"][:500], r["ut"][500:1000]])
    vb = np.stack([r["vt"][:500, None], r["vt"][500:1000, None]])
    yb = np.vstack([r["yt"][:500], r["yt"][500:1000]])
    batch = multi.predict(ub, y_init=yb[:, :1], extra=vb)
    for i in range(2):
        one = multi.predict(ub[i], y_init=yb[i, :1], extra=vb[i])
        assert np.array_equal(batch[i], one)
    os_pred = multi.predict(r["ut"], r["yt"], mode="one-step", extra=r["vt"][:, None])
    # one-step from the measured output: within the noise plus its propagation
    assert float(np.sqrt(np.mean((os_pred[1:] - r["yt"][1:]) ** 2))) < 2 * NOISE


def test_multi_input_model_file_round_trip(
    records: dict[str, np.ndarray], multi: NarxPredictor, tmp_path: object
) -> None:
    r = records
    path = tmp_path / "m.json"  # type: ignore[operator]
    multi.save(path)
    doc = json.loads(path.read_text())
    assert doc["format_version"] == 4 == FORMAT_VERSION
    assert doc["orders"]["extra_inputs"] == [{"nb": 1, "nk": 1}]
    assert doc["data"] is None  # fitted from arrays: no mapping
    back = load_model(path)
    assert back.orders_ == multi.orders_
    v = r["vt"][:, None]
    assert np.array_equal(
        back.predict(r["ut"], y_init=r["yt"][0], extra=v),
        multi.predict(r["ut"], y_init=r["yt"][0], extra=v),
    )
    # field by field: a bad lag, a missing list, a data mapping naming another count
    bad = json.loads(path.read_text())
    bad["orders"]["extra_inputs"][0]["nb"] = 0
    path.write_text(json.dumps(bad))
    with pytest.raises(ModelFileError, match=r"orders\.extra_inputs\[0\]\.nb"):
        load_model(path)
    bad = json.loads(json.dumps(doc))
    del bad["orders"]["extra_inputs"]
    path.write_text(json.dumps(bad))
    with pytest.raises(ModelFileError, match=r"orders\.extra_inputs"):
        load_model(path)


def test_data_mapping_keeps_the_extra_inputs(multi: NarxPredictor, tmp_path: object) -> None:
    opts = {
        "input_col": "cv",
        "output_col": "x",
        "time_col": None,
        "input_range": (0.0, 100.0),
        "output_range": (0.0, 100.0),
        "input_unit": None,
        "output_unit": None,
        "dt": 1.0,
        "layout": "auto",
        "tag_col": None,
        "value_col": None,
        "quality_col": None,
        "delimiter": None,
        "decimal": None,
        "mat_var": None,
        "mat_channels": "auto",
        "max_gap": None,
        "resample": "linear",
        "duplicates": "last",
        "missing_values": (),
        "time_format": None,
    }
    extra = (ExtraInput("P1", "P1_kPa", "kPa", (3400.0, 3700.0), False),)
    m = DataMapping(opts, "cv", "x", "%", "%", extra_inputs=extra)
    assert DataMapping.from_dict(m.to_dict()) == m
    old = DataMapping(opts, "cv", "x", "%", "%")
    assert "extra_inputs" not in old.to_dict()  # a single-input mapping: as in version 3
    path = tmp_path / "m.json"  # type: ignore[operator]
    ValveModel(multi, data_mapping=m).save(path)
    back = ValveModel.load(path)
    assert back.data_mapping is not None
    assert back.data_mapping.extra_inputs == extra
    doc = json.loads(path.read_text())
    doc["data"]["extra_inputs"][0]["range"] = [1.0, 1.0]
    path.write_text(json.dumps(doc))
    with pytest.raises(ModelFileError, match=r"data\.extra_inputs\[0\]\.range"):
        load_model(path)
    doc["data"]["extra_inputs"] = [extra[0].to_dict()] * 2
    path.write_text(json.dumps(doc))
    with pytest.raises(ModelFileError, match="names 2 extra inputs"):
        load_model(path)


def test_order_search_varies_the_extra_inputs_with_the_input(
    records: dict[str, np.ndarray],
) -> None:
    r = records
    pieces = [np.column_stack([r["u"][:2000], r["v"][:2000]])]
    orders, trials = select_orders(
        pieces, [r["y"][:2000]], na=1, nb="auto", nk="auto", n_du=0, rng=np.random.default_rng(0)
    )
    assert len(trials) == 8
    assert orders.n_extra == 1 and orders.extra == ((1, orders.nk),)
    same, _ = select_orders(
        pieces, [r["y"][:2000]], na=1, nb=2, nk=1, n_du=0, extra_nb="same",
        rng=np.random.default_rng(0),
    )  # fmt: skip
    assert same.extra == ((2, 1),)
    # the plant's delay is one sample: the search finds it
    assert orders.nk == 1


def test_fit_refuses_extra_inputs_that_do_not_match(records: dict[str, np.ndarray]) -> None:
    r = records
    m = NarxPredictor(**KW)
    with pytest.raises(ParameterError, match="as many samples"):
        m.fit(r["u"], r["y"], extra=r["v"][:-5, None])
    with pytest.raises(ParameterError, match="extra_val"):
        m.fit(r["u"], r["y"], r["ut"], r["yt"], extra=r["v"][:, None])
    with pytest.raises(ParameterError, match="without 'extra'"):
        m.fit(r["u"], r["y"], r["ut"], r["yt"], extra_val=r["vt"][:, None])
