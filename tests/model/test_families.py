"""Basis families: known answers for each family, and the protocol they share."""

from __future__ import annotations

import numpy as np
import pytest

from valvewatch.model.families import (
    FAMILIES,
    FAMILY_CLASSES,
    BasisFamily,
    Gaussian,
    Linear,
    Polynomial,
    Sigmoid,
    Sinusoid,
    Wavelet,
    family_blocks,
)


def test_linear_is_the_regressors() -> None:
    xs = np.array([[1.0, -2.0], [0.5, 3.0]])
    out = Linear().fit_transform(xs, np.random.default_rng(0))
    np.testing.assert_array_equal(out, xs)
    out[0, 0] = 99.0  # a copy, not a view
    assert xs[0, 0] == 1.0


def test_polynomial_monomials_of_degree_two_and_three() -> None:
    xs = np.array([[2.0, 3.0]])
    p = Polynomial().fit(xs, np.random.default_rng(0))
    assert p.terms_ == [(0, 0), (0, 1), (1, 1), (0, 0, 0), (0, 0, 1), (0, 1, 1), (1, 1, 1)]
    np.testing.assert_array_equal(p.transform(xs), [[4.0, 6.0, 9.0, 8.0, 12.0, 18.0, 27.0]])


def test_polynomial_stops_at_max_terms() -> None:
    xs = np.ones((3, 4))
    p = Polynomial(max_terms=5).fit(xs, np.random.default_rng(0))
    assert p.transform(xs).shape == (3, 5)
    assert p.terms_[-1] == (1, 1)  # lexicographic, degree 2 first


def test_sinusoid_known_parameters() -> None:
    s = Sinusoid(2).fit(np.zeros((4, 2)), np.random.default_rng(0))
    s.directions_ = np.array([[1.0, 0.0], [0.0, 1.0]])
    s.omega_ = np.array([np.pi / 2, 1.0])
    s.phase_ = np.array([0.0, np.pi / 2])
    out = s.transform(np.array([[1.0, 0.0], [-1.0, np.pi / 2]]))
    np.testing.assert_allclose(out, [[1.0, 1.0], [-1.0, 0.0]], atol=1e-15)


def test_sinusoid_draws_unit_directions_and_ranges() -> None:
    s = Sinusoid(50).fit(np.zeros((10, 3)), np.random.default_rng(1))
    np.testing.assert_allclose(np.linalg.norm(s.directions_, axis=1), 1.0)
    assert np.all((s.omega_ >= 0.5) & (s.omega_ <= 3.0))
    assert np.all((s.phase_ >= 0.0) & (s.phase_ <= 2 * np.pi))


def test_gaussian_is_one_at_its_centre_and_exp_minus_half_at_one_width() -> None:
    xs = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, -1.0]])
    g = Gaussian(1).fit(xs, np.random.default_rng(0))
    g.centres_ = np.array([[1.0, 1.0]])
    assert g.width_ == pytest.approx(0.5 * np.sqrt(2))
    w = g.width_
    out = g.transform(np.array([[1.0, 1.0], [1.0 + w, 1.0]]))
    np.testing.assert_allclose(out[:, 0], [1.0, np.exp(-0.5)])


def test_wavelet_mexican_hat_values() -> None:
    wv = Wavelet(1).fit(np.zeros((2, 1)), np.random.default_rng(0))
    assert wv.width_ == 0.5
    wv.centres_ = np.array([[0.0]])
    # r = |x| / 0.5: 1 at the centre, 0 at r = 1, -2 exp(-1.5) at r = sqrt(3)
    out = wv.transform(np.array([[0.0], [0.5], [0.5 * np.sqrt(3.0)]]))[:, 0]
    np.testing.assert_allclose(out, [1.0, 0.0, -2.0 * np.exp(-1.5)], atol=1e-15)


def test_radial_centres_are_data_rows() -> None:
    xs = np.arange(20.0).reshape(10, 2)
    g = Gaussian(4).fit(xs, np.random.default_rng(3))
    assert all(any(np.array_equal(c, row) for row in xs) for c in g.centres_)


def test_sigmoid_known_parameters() -> None:
    s = Sigmoid(2).fit(np.zeros((3, 2)), np.random.default_rng(0))
    s.weights_ = np.array([[1.0, 0.0], [2.0, -1.0]])
    s.offsets_ = np.array([0.0, 0.5])
    out = s.transform(np.array([[0.0, 0.0], [1.0, 3.0]]))
    np.testing.assert_allclose(out, np.tanh([[0.0, 0.5], [1.0, -0.5]]))


def test_sigmoid_slopes_in_range() -> None:
    s = Sigmoid(40).fit(np.zeros((5, 3)), np.random.default_rng(2))
    slopes = np.linalg.norm(s.weights_, axis=1)
    assert np.all((slopes >= 1.0) & (slopes <= 5.0))


def test_every_family_follows_the_protocol() -> None:
    assert FAMILIES == ("linear", "polynomial", "sinusoid", "gaussian", "wavelet", "sigmoid")
    xs = np.random.default_rng(0).normal(size=(30, 3))
    for name, cls in FAMILY_CLASSES.items():
        fam = cls(7)
        assert isinstance(fam, BasisFamily) and fam.name == name
        out = fam.fit_transform(xs, np.random.default_rng(1))
        assert out.shape[0] == 30 and np.all(np.isfinite(out))
        # fit fixes the parameters: transform is a pure function of xs afterwards
        np.testing.assert_array_equal(fam.transform(xs), out)


def test_family_blocks_sizes_and_determinism() -> None:
    xs = np.random.default_rng(0).normal(size=(50, 2))
    a = family_blocks(xs, np.random.default_rng(5), units_per_family=6)
    b = family_blocks(xs, np.random.default_rng(5), units_per_family=6)
    assert list(a) == list(FAMILIES)
    assert {k: v.shape[1] for k, v in a.items()} == {
        "linear": 2,
        "polynomial": 7,
        "sinusoid": 6,
        "gaussian": 6,
        "wavelet": 6,
        "sigmoid": 6,
    }
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


class _Constant(BasisFamily):
    """A family for the test: one unit, 1 everywhere."""

    name = "constant"

    def fit(self, xs: np.ndarray, rng: np.random.Generator) -> _Constant:
        return self

    def transform(self, xs: np.ndarray) -> np.ndarray:
        return np.ones((xs.shape[0], 1))


def test_a_new_family_is_one_class_and_one_table_entry(monkeypatch) -> None:
    from valvewatch.model import analyse

    monkeypatch.setitem(FAMILY_CLASSES, "constant", _Constant)
    xs = np.random.default_rng(0).normal(size=(200, 2))
    res = analyse(xs, xs[:, 0] + 0.1 * xs[:, 1], np.random.default_rng(1))
    names = [r.family for r in res.rows]
    assert sorted(names) == sorted([*FAMILIES, "constant"])
    row = next(r for r in res.rows if r.family == "constant")
    assert row.units == 1 and row.selected == 0  # a constant explains no centred variance
    assert res.rows[0].family == "linear" and res.share("linear") > 0.99
