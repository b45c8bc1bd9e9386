"""PCA projection: known answer, deterministic signs, invariance; the embedding figure."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure

from datlan.plots.embedding import embedding_figure, principal_components
from datlan.rng import make_rng


def test_known_projection_on_a_line():
    # points on the line y = 2x: one principal axis (1, 2)/sqrt(5); second component zero
    x = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 4.0]])
    p = principal_components(x, 2)
    np.testing.assert_allclose(p[:, 0], [-np.sqrt(5), 0.0, np.sqrt(5)], atol=1e-12)
    np.testing.assert_allclose(p[:, 1], 0.0, atol=1e-12)


def test_fewer_samples_than_components_pads_with_zeros():
    p = principal_components(np.array([[1.0, 2.0, 3.0]]), 2)
    assert p.shape == (1, 2) and np.all(p == 0.0)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_sign_convention_and_rotation_invariance(seed):
    rng = make_rng(seed, "pca-test")
    x = rng.normal(size=(30, 4)) * np.array([5.0, 2.0, 0.5, 0.1])
    p = principal_components(x, 2)
    # a rotated, shifted copy of the data has the same projection up to each axis's sign,
    # and the sign convention fixes it by the loadings, so compare absolute values
    q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    p2 = principal_components(x @ q + 7.0, 2)
    np.testing.assert_allclose(np.abs(p2), np.abs(p), rtol=1e-6, atol=1e-8)
    # the axes' signs come from their loadings, not from the data's orientation: negating the data
    # negates the projection, and the first axis points along the dominant column (0)
    np.testing.assert_allclose(principal_components(-x, 2), -p, atol=1e-8)
    assert np.corrcoef(p[:, 0], x[:, 0])[0, 1] > 0
    # the columns are uncorrelated and their variances are the covariance's two largest eigenvalues
    top = np.linalg.eigvalsh(np.cov(x, rowvar=False))[::-1][:2]
    np.testing.assert_allclose(np.cov(p, rowvar=False), np.diag(top), rtol=1e-9, atol=1e-9)


def test_embedding_figure_panels_and_validation():
    rng = make_rng(0, "embedding-test")
    projection = rng.normal(size=(20, 2))
    figure = embedding_figure(projection, np.repeat([0, 1], 10), rng.integers(0, 3, 20), (3.0, 2.5), 72)
    assert isinstance(figure, Figure) and len(figure.axes) == 2
    with pytest.raises(ValueError, match="projection must be"):
        embedding_figure(projection[:, :1], np.zeros(20), np.zeros(20), (3.0, 2.5), 72)
