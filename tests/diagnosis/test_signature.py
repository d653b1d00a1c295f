"""Signature features on residuals with known answers, the classifier and group merging."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch._errors import NotFittedError, ParameterError
from valvewatch.diagnosis._signature import (
    SignatureClassifier,
    cross_validated_confusion,
    feature_names,
    merge_groups,
    signature_features,
)

T = np.arange(400.0)
CV = 0.5 + 0.25 * np.sin(2 * np.pi * T / 100)
DCV = np.concatenate(([0.0], np.diff(CV)))
NAMES = feature_names(["a", "b"])


def col(f, name):
    return f[:, NAMES.index(name)]


def test_feature_names_and_shape():
    f = signature_features({"a": CV - 0.5, "b": DCV}, CV, 100)
    assert f.shape == (400, len(NAMES)) == (400, 13)
    assert np.all(np.isnan(f[:99])) and np.all(np.isfinite(f[99:]))


def test_known_answers():
    up = np.where(DCV > 0, 1.0, -1.0)
    f = signature_features({"a": CV - 0.5, "b": 2.0 * DCV}, CV, 100)
    k = slice(150, None)
    # a residual that is the input's level: correlated with CV, not a level of its own
    np.testing.assert_allclose(col(f, "a.corr_cv")[k], 1.0, atol=1e-9)
    np.testing.assert_allclose(col(f, "b.corr_dcv")[k], 1.0, atol=1e-9)
    # one CV period: sin and its derivative are uncorrelated
    np.testing.assert_allclose(col(f, "a.corr_dcv")[k], 0.0, atol=0.05)
    np.testing.assert_allclose(col(f, "a~b.corr")[k], 0.0, atol=0.05)
    # energy of 0.25 sin: mean square 0.03125
    np.testing.assert_allclose(col(f, "a.energy")[k], np.log10(0.03125), atol=1e-3)
    # a constant residual: sign +-1, energy its square, no correlations
    g = signature_features({"a": np.full(400, -3.0), "b": up}, CV, 100)
    np.testing.assert_allclose(col(g, "a.sign")[k], -1.0)
    np.testing.assert_allclose(col(g, "a.energy")[k], np.log10(9.0))
    np.testing.assert_allclose(col(g, "a.corr_cv")[k], 0.0)
    # +1 on opening steps, -1 on closing: asymmetry 2, no level
    np.testing.assert_allclose(col(g, "b.asym")[k], 2.0)
    assert np.all(np.abs(col(g, "b.sign")[k]) <= 0.03)


def test_where_along_the_travel():
    # a residual only near the top of the travel (a stem stopped short of closing)
    r = np.where(CV > 0.65, 1.0, 0.0)
    f = signature_features([r, np.zeros(400)], CV, 100)
    assert np.all(col(f, "a.where")[150:] > 0.7)
    assert np.all(col(f, "b.where")[150:] == 0.0)  # zero residual: correlations 0


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 60))
def test_window_matches_direct_computation(seed, w):
    g = np.random.default_rng(seed)
    a, b, cv = g.normal(size=80), g.normal(size=80), g.random(80)
    f = signature_features([a, b], cv, w)
    k = 79
    ra, c = a[k - w + 1 : k + 1], cv[k - w + 1 : k + 1]
    assert f[k, 0] == pytest.approx(np.log10(np.mean(ra**2)))
    assert f[k, 1] == pytest.approx(np.mean(ra) / np.sqrt(np.mean(ra**2)))
    assert f[k, 2] == pytest.approx(np.corrcoef(ra, c)[0, 1], abs=1e-7)
    assert f[k, 12] == pytest.approx(np.corrcoef(ra, b[k - w + 1 : k + 1])[0, 1], abs=1e-7)
    assert np.all(np.abs(f[w - 1 :, [1, 2, 3, 5, 12]]) <= 1.0)


def test_bad_input():
    with pytest.raises(ParameterError, match="window"):
        signature_features([CV], CV, 2)
    with pytest.raises(ParameterError, match="shape"):
        signature_features([CV[:10]], CV, 5)
    with pytest.raises(ParameterError, match="NaN"):
        signature_features([np.full(400, np.nan)], CV, 5)


def _blobs(seed, n=60):
    g = np.random.default_rng(seed)
    centers = {"a": (0, 0, 0), "b": (3, 0, 0), "c": (0, 3, 0)}
    x = np.vstack([g.normal(c, 1.0, size=(n, 3)) for c in centers.values()])
    y = [k for k in centers for _ in range(n)]
    return x, y


def test_classifier_separates_and_is_deterministic():
    x, y = _blobs(0)
    clf = SignatureClassifier().fit(x, y)
    assert clf.classes_ == ("a", "b", "c")
    assert clf.predict([[0, 0, 0], [3.2, 0, 0], [0, 3.1, 0]]) == ["a", "b", "c"]
    p = clf.predict_proba(x)
    np.testing.assert_allclose(p.sum(axis=1), 1.0)
    assert np.mean(np.array(clf.predict(x)) == np.array(y)) > 0.85
    again = SignatureClassifier().fit(x, y).predict_proba(x)
    np.testing.assert_array_equal(p, again)
    with pytest.raises(NotFittedError):
        SignatureClassifier().predict(x)
    with pytest.raises(ParameterError, match="two classes"):
        SignatureClassifier().fit(x[:10], ["a"] * 10)


def test_lda_matches_the_bayes_rule_of_two_gaussians():
    # equal covariance, equal priors: the boundary is the perpendicular bisector
    x, y = _blobs(1, n=400)
    clf = SignatureClassifier(shrinkage=0.0).fit(x[:800], y[:800])
    pts = np.array([[1.3, 0.1, 0.0], [1.7, -0.2, 0.0]])
    assert clf.predict(pts) == ["a", "b"]


def test_cross_validated_confusion_keeps_records_together_and_is_seeded():
    x, y = _blobs(2)
    ids = np.repeat(np.arange(18), 10)  # 6 records per class
    cls, c1 = cross_validated_confusion(x, y, ids, folds=3, rng=5)
    _, c2 = cross_validated_confusion(x, y, ids, folds=3, rng=5)
    np.testing.assert_array_equal(c1, c2)
    assert cls == ("a", "b", "c") and c1.sum() == 180
    assert np.trace(c1) / c1.sum() > 0.8
    # two classes with the same distribution: their mutual confusion is about 1
    g = np.random.default_rng(3)
    x2 = np.vstack([g.normal(0, 1, (100, 2)), g.normal(0, 1, (100, 2)), g.normal(6, 1, (100, 2))])
    y2 = ["p"] * 100 + ["q"] * 100 + ["r"] * 100
    cls2, c = cross_validated_confusion(x2, y2, np.repeat(np.arange(30), 10), rng=0)
    assert merge_groups(cls2, c, 0.3) == (("p", "q"), ("r",))


def test_merge_groups_known_matrix():
    classes = ["f1", "f2", "f3", "f4"]
    c = np.array(
        [
            [80, 20, 0, 0],  # f1 -> f2: 0.2
            [15, 85, 0, 0],  # f2 -> f1: 0.15, mutual 0.35
            [0, 0, 90, 10],  # f3 -> f4: 0.1
            [0, 0, 10, 90],  # mutual 0.2
        ]
    )
    assert merge_groups(classes, c, 0.3) == (("f1", "f2"), ("f3",), ("f4",))
    assert merge_groups(classes, c, 0.2) == (("f1", "f2"), ("f3", "f4"))
    assert merge_groups(classes, c, 0.5) == tuple((k,) for k in classes)
    # merging is transitive through the merged rows: f3 joins f1+f2 via its confusion
    c2 = np.array([[50, 50, 0], [50, 50, 0], [30, 0, 70]])
    assert merge_groups(["a", "b", "c"], c2, 0.3) == (("a", "b", "c"),)
    with pytest.raises(ParameterError, match="confusion"):
        merge_groups(classes, c[:3], 0.3)
    with pytest.raises(ParameterError, match="level"):
        merge_groups(classes, c, 0.0)
