"""Atlas reduction input: the normalised features (default) or the raw slices, checked against
scikit-learn's StandardScaler + PCA on the same slice base."""

import numpy as np
import pytest
from sklearn.decomposition import PCA
from sklearn.preprocessing import StandardScaler

import brdfmix


@pytest.mark.parametrize("reduction_input", ["normalized", "raw"])
def test_reduction_input_matches_sklearn_pca(nielsen_nbrdf_dir, tmp_path, reduction_input):
    db = brdfmix.open_database(nielsen_nbrdf_dir, cache_dir=tmp_path)
    atlas = brdfmix.Atlas(
        method="pca", auto=False, n_components=3, n_neighbors=3, n_clusters=2, reduction_input=reduction_input
    ).fit(db)
    base = db.slices("native")
    X = base.X[:, base.common_valid_features()].astype(np.float64)
    if reduction_input == "normalized":
        X = StandardScaler().fit_transform(X)
    ref = PCA(n_components=3, svd_solver="full").fit_transform(X)
    ours = atlas.embedding_
    for c in range(3):  # up to the sign of each component
        sign = np.sign(np.dot(ours[:, c], ref[:, c]))
        np.testing.assert_allclose(ours[:, c] * sign, ref[:, c], atol=1e-6 * np.abs(ref).max())


def test_bad_reduction_input_is_refused(nielsen_nbrdf_dir):
    with pytest.raises(brdfmix.InvalidArgument, match="reduction_input"):
        brdfmix.Atlas(reduction_input="whitened").fit(brdfmix.open_database(nielsen_nbrdf_dir))
