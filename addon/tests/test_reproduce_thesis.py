"""tools/reproduce_thesis.py on 15 real MERL networks: the report has its sections and figures, and the
numbers it prints are those of independent recomputations (scikit-learn silhouettes and LLE, a SciPy
kNN-geodesic distance error of numpy PCA scores)."""

import importlib.util
import os
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path
from sklearn.manifold import LocallyLinearEmbedding
from sklearn.metrics import silhouette_score

import brdfmix
from brdfmix import _native
from conftest import numpy_geometric_mask

REPO = Path(__file__).resolve().parents[2]


def _load_tool(name):
    spec = importlib.util.spec_from_file_location(name, REPO / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# The thesis' transition materials and eight of other categories, as in the docs check's small inputs.
MERL15 = _load_tool("check_docs").MERL15


def load_script():
    return _load_tool("reproduce_thesis")


@pytest.fixture(scope="module")
def run(merl_nbrdf_dir, tmp_path_factory):
    """The script's reproduce() on a 15-material folder of symlinks to the real networks."""
    data = tmp_path_factory.mktemp("merl15")
    for name in MERL15:
        for ext in (".h5", ".json"):
            src = merl_nbrdf_dir / f"{name}{ext}"
            assert src.is_file(), f"missing data file {src}"
            os.symlink(src, data / f"{name}{ext}")
    out = tmp_path_factory.mktemp("docs")
    old = os.environ.get("BRDFMIX_CACHE_DIR")
    os.environ["BRDFMIX_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
    try:
        script = load_script()
        res, report = script.reproduce(data, out, resolution="native", steps=5)
    finally:
        if old is None:
            del os.environ["BRDFMIX_CACHE_DIR"]
        else:
            os.environ["BRDFMIX_CACHE_DIR"] = old
    return data, out, res, report.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def features(run):
    data = run[0]
    base = brdfmix.open_database(str(data)).slices("native")
    X = np.asarray(base.X[:, base.common_valid_features()], dtype=np.float64)
    return list(base.names), X


def printed_silhouettes(text):
    """{k: (kmeans, kmedoids)} parsed from the report's Table 2 rows."""
    rows = re.findall(r"^\| (\d+) \| ([0-9.\-]+) \| [0-9.na/]+ \| ([0-9.\-]+) \| [0-9.na/]+ \|$", text, re.M)
    return {int(k): (float(a), float(b)) for k, a, b in rows}


def test_report_has_every_section_and_its_figures(run):
    _, out, res, text = run
    for heading in (
        "## 1. Clustering",
        "## 2. Dimensionality reduction",
        "## 3. Cluster memberships",
        "## 4. Transitions",
        "## 5. Differences",
    ):
        assert heading in text
    for label in (
        "mean(blue-metallic-paint2, green-metallic-paint2) -> pearl-paint",
        "light-brown-fabric -> specular-black-phenolic",
        "black-soft-plastic -> maroon-plastic",
    ):
        assert f"### {label}" in text
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    done = [e for e in res["transitions"] if "skipped" not in e]
    assert len(images) == 2 * len(done) and done, "each computed transition has a strip and an RMSE plot"
    for rel in images:
        png = out / rel
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Every material of the subset is in exactly one printed cluster.
    listed = re.findall(r"^- \*\*cluster \d+\*\* \(\d+\): (.*)$", text, re.M)
    names = [n for line in listed for n in line.split(", ")]
    assert sorted(names) == sorted(MERL15)
    assert not list(out.rglob("*.tmp")), "no temporary files left behind"


def test_printed_silhouettes_equal_sklearn_on_numpy_zscores(run, features):
    text = run[3]
    names, X = features
    sd = X.std(axis=0)
    Z = np.where(sd > 0, (X - X.mean(axis=0)) / np.where(sd > 0, sd, 1.0), 0.0)
    np.testing.assert_allclose(_native.normalize_features(X, method="zscore"), Z, rtol=1e-9, atol=1e-9)
    sweep = _native.cluster_sweep(Z, k_min=7, random_state=0)
    ks = [int(k) for k in sweep["k"]]
    printed = printed_silhouettes(text)
    assert sorted(printed) == list(range(2, 11))
    for k, (km, kd) in printed.items():
        assert km == pytest.approx(sweep["kmeans_silhouette"][ks.index(k)], abs=5e-5)
        assert kd == pytest.approx(sweep["kmedoids_silhouette"][ks.index(k)], abs=5e-5)
    for k in (2, 5, 7):  # independent oracle: scikit-learn's silhouette of the sweep's partitions
        row = ks.index(k)
        assert printed[k][0] == pytest.approx(silhouette_score(Z, sweep["kmeans_labels"][row]), abs=5e-5)
        assert printed[k][1] == pytest.approx(silhouette_score(Z, sweep["kmedoids_labels"][row]), abs=5e-5)
    m = re.search(r"\*\*Chosen: (kmeans|kmedoids) with k = (\d+)", text)
    assert m and (m.group(1), int(m.group(2))) == (sweep["algorithm"], sweep["n_clusters"])


def scipy_distance_error(X, Y, k):
    """||G - G~||_inf / ||G||_inf with G, G~ the shortest paths of the symmetric kNN graphs (SciPy)."""

    def geodesics(P):
        D = np.sqrt(np.maximum(((P[:, None, :] - P[None, :, :]) ** 2).sum(-1), 0.0))
        A = np.zeros_like(D)
        for i in range(len(P)):
            nn = [j for j in np.argsort(D[i], kind="stable") if j != i][:k]
            A[i, nn] = D[i, nn]
        A = np.maximum(A, A.T)
        return shortest_path(csr_matrix(A), directed=False)

    G, Gt = geodesics(X), geodesics(Y)
    return np.abs(G - Gt).sum(1).max() / np.abs(G).sum(1).max()


def test_printed_reduction_minima_equal_independent_recomputations(run, features):
    text = run[3]
    _, raw = features
    sd = raw.std(axis=0)  # the report reduces z-scored features, like the Atlas' default
    X = np.where(sd > 0, (raw - raw.mean(axis=0)) / np.where(sd > 0, sd, 1.0), 0.0)
    rows = dict(re.findall(r"^\| (PCA|MDS|ISOMAP) \| (\(\d+, \d+\) \| [0-9.]+) \|", text, re.M))
    h, k, err = (float(v) for v in re.match(r"\((\d+), (\d+)\) \| ([0-9.]+)", rows["MDS"]).groups())
    h, k = int(h), int(k)
    Xc = X - X.mean(axis=0)
    U, S, _ = np.linalg.svd(Xc, full_matrices=False)
    scores = U[:, :h] * S[:h]  # numpy PCA scores = classical MDS configuration
    assert err == pytest.approx(scipy_distance_error(X, scores, k), abs=5e-5)
    assert rows["PCA"] == rows["MDS"], "PCA and MDS give the same configuration, hence the same minimum"

    m = re.search(r"LLE h = (\d+), k = (\d+)", text)
    lh, lk = int(m.group(1)), int(m.group(2))
    ours = re.search(rf"^\| 1 \| \(\d+, \d+\) \| [0-9.]+ \| [0-9.na/]+ \| \({lh}, {lk}\) \| ([0-9.]+) \|$", text, re.M)
    lle = LocallyLinearEmbedding(
        n_components=lh, n_neighbors=lk, reg=1e-3, eigen_solver="dense", method="standard"
    ).fit(X)
    assert float(ours.group(1)) == pytest.approx(lle.reconstruction_error_, rel=1e-3, abs=1e-6)
    assert lh == 4, "LLE's reconstruction error grows with h, so its minimum is at the smallest h"


def test_printed_creation_spaces_and_rmse_match_the_atlas(run):
    data, _, res, text = run
    db = brdfmix.open_database(str(data))
    lle = res["reduction"]["lle"]
    atlas = brdfmix.Atlas(
        method="lle",
        auto=False,
        n_components=lle["best_components"],
        n_neighbors=lle["best_neighbors"],
        n_clusters=res["cluster"]["n_clusters"],
    ).fit(db)
    row = re.search(
        r"^\| LLE \| (\d+) materials \| \d+ nodes \| (\d+) \| \d+ \| ([0-9.e+\-]+) \(t = ([0-9.]+)\)",
        text.split("### light-brown-fabric -> specular-black-phenolic")[1],
        re.M,
    )
    assert row, "the LLE row of the fabric -> phenolic transition is printed"
    space = atlas.creation_space("light-brown-fabric", "specular-black-phenolic")
    assert int(row.group(1)) == len(space.names)
    steps = atlas.sequence("light-brown-fabric", "specular-black-phenolic", steps=5)
    worst = max((s["rmse"], s["t"]) for s in steps[1:])
    assert float(row.group(3)) == pytest.approx(worst[0], rel=1e-3)
    assert float(row.group(4)) == pytest.approx(worst[1], abs=5e-3)
    assert int(row.group(2)) == len(dict.fromkeys(s["simplex"] for s in steps))
    # Independent oracle for the printed worst step: numpy blends of the full tables, numpy mask and RMSE.
    k = [s["t"] for s in steps].index(worst[1])
    mask = numpy_geometric_mask()

    def blended(step):
        tabs = [db.table(n) for n in step["weights"]]
        values = sum(w * t[0].astype(np.float64) for w, t in zip(step["weights"].values(), tabs))
        valid = np.all([t[1].astype(bool) for t in tabs], axis=0)
        return values, valid

    (av, am), (bv, bm) = blended(steps[k - 1]), blended(steps[k])
    sel = mask & am & bm
    rmse = np.mean([np.sqrt(np.mean((av[c][sel] - bv[c][sel]) ** 2)) for c in range(3)])
    assert float(row.group(3)) == pytest.approx(rmse, rel=2e-3)
