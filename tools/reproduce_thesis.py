#!/usr/bin/env python3
"""Reproduces the thesis' results (§5.1 Tables 2, 5, 6; §5.2 transitions) with brdfmix's public API and
writes docs/REPRODUCTION.md plus PNG figures under docs/reproduction/.

    python3 tools/reproduce_thesis.py                       # native 90x90 slices, into docs/
    python3 tools/reproduce_thesis.py --resolution 512 --out /tmp/docs512

Every number in the report is computed here from the MERL networks (random_state fixed, so runs are
identical); the thesis' values are transcribed from its text (THESIS_* below). Nothing is tuned to
match the thesis. Progress goes to stderr; files are written atomically (temp file + os.replace).
Over 600 lines because it is one self-contained report: the transcribed thesis values, each
experiment and the Markdown it writes read top to bottom in the order of the report.
"""

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent

import brdfmix  # noqa: E402
from brdfmix import _native  # noqa: E402
from brdfmix.core import pictures, plots  # noqa: E402

DEFAULT_DATA = REPO.parent / "shared" / "data" / "merl_nbrdf"
RANDOM_STATE = 0
K_MIN = 7  # the thesis' minimum number of clusters (7 MERL material categories)
METHODS = ("mds", "isomap", "lle")

# --- the thesis' values, transcribed from its text (Tables 2, 4, 5, 6) ------------------------------
THESIS_SILHOUETTE = {  # Table 2: k -> (k-means, k-medoids)
    2: (0.448572736, 0.446698545),
    3: (0.309010434, 0.272680036),
    4: (0.327319388, 0.206498359),
    5: (0.323049342, 0.225101604),
    6: (0.251137092, 0.235913846),
    7: (0.291510443, 0.239616988),
    8: (0.253385752, 0.243481323),
    9: (0.251719912, 0.176219841),
    10: (0.239240603, 0.218137527),
}
THESIS_CHOICE = {"kmeans": 7, "kmedoids": 8, "algorithm": "kmeans"}
THESIS_DISTANCE = {  # Table 5: (h, k) -> {method: error}; the minima are MDS (7, 30), Isomap (6, 29)
    (6, 29): {"mds": 0.150507464, "isomap": 0.075230255},
    (7, 30): {"mds": 0.065269723, "isomap": 0.077267744},
}
THESIS_BEST = {"mds": (7, 30, 0.065269723), "isomap": (6, 29, 0.075230255), "lle": (4, 10, 0.000969741)}
THESIS_LLE = [  # Table 6: the 10 smallest reconstruction errors, (h, k, error)
    (4, 10, 0.000969741),
    (4, 9, 0.001128518),
    (4, 8, 0.001361012),
    (5, 10, 0.001874382),
    (4, 7, 0.001995718),
    (5, 9, 0.002275230),
    (4, 6, 0.002653486),
    (4, 5, 0.003537047),
    (4, 4, 0.003581641),
    (6, 10, 0.003587819),
]
# Table 4 (k-medoids, 8 groups), names as the MERL files spell them (the thesis writes 'aventurine' and
# 'silicon-nitride'; the files are 'aventurnine' and 'silicon-nitrade'). Table 3 (k-means, 7 groups) is
# an image in the thesis and not in its text, so it cannot be compared.
THESIS_KMEDOIDS_8 = [
    [
        "dark-red-paint",
        "maroon-plastic",
        "pink-jasper",
        "purple-paint",
        "red-fabric",
        "red-phenolic",
        "red-specular-plastic",
        "specular-maroon-phenolic",
        "specular-orange-phenolic",
        "specular-red-phenolic",
        "specular-yellow-phenolic",
        "yellow-matte-plastic",
        "yellow-phenolic",
    ],
    [
        "alumina-oxide",
        "beige-fabric",
        "neoprene-rubber",
        "pearl-paint",
        "pink-fabric",
        "pure-rubber",
        "silver-paint",
        "specular-white-phenolic",
        "teflon",
        "white-acrylic",
        "white-diffuse-bball",
        "white-fabric",
        "white-marble",
        "white-paint",
    ],
    [
        "alum-bronze",
        "black-oxidized-steel",
        "blue-fabric",
        "blue-rubber",
        "cherry-235",
        "colonial-maple-223",
        "dark-blue-paint",
        "dark-specular-fabric",
        "fruitwood-241",
        "gray-plastic",
        "green-latex",
        "green-metallic-paint",
        "ipswich-pine-221",
        "light-brown-fabric",
        "natural-209",
        "pickled-oak-260",
        "pvc",
        "special-walnut-224",
    ],
    ["delrin", "nylon", "pink-felt", "polyethylene", "silver-metallic-paint2"],
    [
        "blue-metallic-paint",
        "gold-metallic-paint",
        "gold-metallic-paint2",
        "gold-metallic-paint3",
        "gold-paint",
        "nickel",
        "silver-metallic-paint",
        "two-layer-gold",
        "two-layer-silver",
    ],
    [
        "light-red-paint",
        "orange-paint",
        "pink-fabric2",
        "pink-plastic",
        "red-plastic",
        "yellow-paint",
        "yellow-plastic",
    ],
    [
        "aluminium",
        "aventurnine",
        "black-fabric",
        "black-obsidian",
        "black-phenolic",
        "black-soft-plastic",
        "blue-acrylic",
        "blue-metallic-paint2",
        "brass",
        "chrome-steel",
        "chrome",
        "color-changing-paint1",
        "color-changing-paint2",
        "color-changing-paint3",
        "grease-covered-steel",
        "green-acrylic",
        "green-metallic-paint2",
        "green-plastic",
        "hematite",
        "red-metallic-paint",
        "silicon-nitrade",
        "specular-black-phenolic",
        "specular-blue-phenolic",
        "specular-green-phenolic",
        "specular-violet-phenolic",
        "ss440",
        "steel",
        "tungsten-carbide",
        "violet-acrylic",
    ],
    ["green-fabric", "polyurethane-foam", "red-fabric2", "violet-rubber", "white-fabric2"],
]
# §5.2: the three transitions (a -> b), with the thesis' figure numbers and what it says of them.
TRANSITIONS = [
    {
        "key": "paints",
        "a": {"blue-metallic-paint2": 0.5, "green-metallic-paint2": 0.5},
        "b": "pearl-paint",
        "label": "mean(blue-metallic-paint2, green-metallic-paint2) -> pearl-paint",
        "figures": "21-26",
        "thesis": "MDS starts smoothly but does not approach pearl-paint's look; Isomap and LLE similar, "
        "approaching pearl-paint.",
    },
    {
        "key": "fabric_phenolic",
        "a": "light-brown-fabric",
        "b": "specular-black-phenolic",
        "label": "light-brown-fabric -> specular-black-phenolic",
        "figures": "27-32",
        "thesis": "same cluster; MDS smoothest; Isomap diverges for t in [0.02, 0.12].",
    },
    {
        "key": "plastics",
        "a": "black-soft-plastic",
        "b": "maroon-plastic",
        "label": "black-soft-plastic -> maroon-plastic",
        "figures": "33-38",
        "thesis": "different clusters; abrupt change at one end (MDS/Isomap near t = 0, LLE near t = 1), "
        "smooth in the middle.",
    },
]


# --------------------------------------------------------------------------------------------------
class Progress:
    """Timestamped progress lines on stderr."""

    def __init__(self, quiet=False):
        self.t0 = time.perf_counter()
        self.quiet = quiet

    def __call__(self, msg):
        if not self.quiet:
            print(f"[{time.perf_counter() - self.t0:6.1f} s] {msg}", file=sys.stderr, flush=True)


def write_text_atomically(path, text):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def adjusted_rand_index(a, b):
    """Hubert-Arabie ARI of two labelings (pair counting from the contingency table)."""
    _, ai = np.unique(a, return_inverse=True)
    _, bi = np.unique(b, return_inverse=True)
    table = np.zeros((ai.max() + 1, bi.max() + 1))
    np.add.at(table, (ai, bi), 1)
    comb = lambda x: x * (x - 1) / 2.0  # noqa: E731
    index, rows, cols = comb(table).sum(), comb(table.sum(1)).sum(), comb(table.sum(0)).sum()
    expected = rows * cols / comb(float(len(a)))
    top = 0.5 * (rows + cols)
    return float((index - expected) / (top - expected)) if top != expected else 1.0


# --------------------------------------------------------------------------------------------------
def compute(data_dir, resolution="native", steps=11, log=None):
    """Every number of the report -> dict (no files written). The slice base of `data_dir` at
    `resolution`, its clustering sweep, the reduction sweep and the §5.2 transitions whose
    materials are in the database."""
    log = log or Progress(quiet=True)
    db = brdfmix.open_database(os.fspath(data_dir))
    names = list(db.names)
    log(f"database: {len(names)} materials in {data_dir}; slices at resolution {resolution}")
    base = db.slices(resolution)
    mask = base.common_valid_features()
    X = np.ascontiguousarray(base.X[:, mask], dtype=np.float64)
    res = {
        "names": names,
        "n": len(names),
        "resolution": str(resolution),
        "rows": base.rows,
        "features": int(X.shape[1]),
        "features_total": int(base.X.shape[1]),
        "steps": int(steps),
        "value_range": [(float(base.X[:, c::3].min()), float(base.X[:, c::3].max())) for c in range(3)],
    }

    # §5.1.1 clustering: z-scored slices, k-means and k-medoids over k = 2..N-1.
    log("clustering sweep (k-means + k-medoids, k = 2..N-1)")
    Z = _native.normalize_features(X, method="zscore")
    sweep = _native.cluster_sweep(Z, k_min=K_MIN, random_state=RANDOM_STATE)
    ks = [int(k) for k in sweep["k"]]
    res["cluster"] = {
        "k": ks,
        "kmeans": [float(v) for v in sweep["kmeans_silhouette"]],
        "kmedoids": [float(v) for v in sweep["kmedoids_silhouette"]],
        "kmeans_best_k": int(sweep["kmeans_best_k"]),
        "kmedoids_best_k": int(sweep["kmedoids_best_k"]),
        "n_clusters": int(sweep["n_clusters"]),
        "algorithm": str(sweep["algorithm"]),
        "silhouette": float(sweep["silhouette"]),
        "labels": [int(v) for v in sweep["labels"]],
        "k_min_applied": bool(sweep["k_min_applied"]),
    }
    if 8 in ks:  # our k-medoids with 8 groups against the thesis' Table 4
        ours8 = np.asarray(sweep["kmedoids_labels"][ks.index(8)])
        thesis_of = {n: g for g, members in enumerate(THESIS_KMEDOIDS_8) for n in members}
        both = [i for i, n in enumerate(names) if n in thesis_of]
        res["cluster"]["kmedoids8_labels"] = [int(v) for v in ours8]
        res["cluster"]["ari_vs_table4"] = adjusted_rand_index(ours8[both], [thesis_of[names[i]] for i in both])
        res["cluster"]["ari_materials"] = len(both)

    # §5.1.2 dimensionality reduction: the thesis' grids (h 1..10, k 1..30; LLE h, k 4..10).
    n = len(names)
    comp = (1, min(10, n - 1))
    neigh = (1, min(30, n - 1))
    lle_range = (min(4, n - 1), min(10, n - 1))
    log(f"reduction sweep (PCA, MDS, Isomap over h {comp}, k {neigh}; LLE over h, k {lle_range})")
    # The reduction runs on the same z-scored features as the clustering (the Atlas default,
    # reduction_input="normalized"); raw slices are dominated by a few metals' specular peaks.
    red = _native.reduction_sweep(
        Z,
        methods=["pca", "mds", "isomap", "lle"],
        components=comp,
        neighbors=neigh,
        lle_components=lle_range,
        lle_neighbors=lle_range,
    )
    res["reduction"] = {}
    for m, g in red.items():
        res["reduction"][m] = {
            "components": [int(v) for v in g["components"]],
            "neighbors": [int(v) for v in g["neighbors"]],
            "error": np.asarray(g["error"], dtype=np.float64),
            "criterion": str(g["criterion"]),
            "best_components": int(g["best_components"]),
            "best_neighbors": int(g["best_neighbors"]),
            "best_error": float(g["best_error"]),
            "disconnected_neighbors": [int(v) for v in g["disconnected_neighbors"]],
        }
    pca_scores, _ = _native.pca(Z, n_components=comp[1])
    mds_scores = _native.classical_mds(Z, n_components=comp[1])
    res["pca_mds_max_abs_diff"] = float(np.max(np.abs(np.abs(pca_scores) - np.abs(mds_scores))))
    res["pca_mds_grid_max_diff"] = float(
        np.nanmax(np.abs(res["reduction"]["pca"]["error"] - res["reduction"]["mds"]["error"]))
    )

    # §5.2 transitions with each method's chosen parameters and the chosen clustering.
    res["transitions"] = []
    for m in METHODS:
        g = res["reduction"][m]
        log(
            f"{m}: Atlas fit (h = {g['best_components']}, k = {g['best_neighbors']}, {res['cluster']['n_clusters']} clusters)"
        )
        atlas = brdfmix.Atlas(
            method=m,
            auto=False,
            n_components=g["best_components"],
            n_neighbors=g["best_neighbors"],
            n_clusters=res["cluster"]["n_clusters"],
            k_min=K_MIN,
            resolution=resolution,
            random_state=RANDOM_STATE,
        ).fit(db)
        for tr in TRANSITIONS:
            needed = list(tr["a"]) if isinstance(tr["a"], dict) else [tr["a"]]
            needed.append(tr["b"])
            entry = {"method": m, "key": tr["key"], "label": tr["label"]}
            missing = [x for x in needed if x not in db]
            if missing:
                entry["skipped"] = f"materials not in the database: {', '.join(missing)}"
                res["transitions"].append(entry)
                continue
            log(f"{m}: transition {tr['label']} ({steps} steps)")
            try:
                space = atlas.creation_space(tr["a"], tr["b"])
                seq = atlas.sequence(tr["a"], tr["b"], steps=steps)
            except brdfmix.GeometryError as exc:
                entry["skipped"] = f"geometry: {exc}"
                res["transitions"].append(entry)
                continue
            entry.update(
                {
                    "creation_space": list(space.names),
                    "path": [atlas.names_[i] for i in space.path],
                    "steps": seq,
                    "slices": [_step_slice(base, atlas, s) for s in seq],
                }
            )
            res["transitions"].append(entry)
    log("computed")
    return res


def _step_slice(base, atlas, step):
    """The step's image slice: slices are linear in the table, so the blend of the vertices' slices
    (masks intersected) is the slice of the blended table."""
    idx = [atlas.names_.index(nm) for nm in step["weights"]]
    w = np.array(list(step["weights"].values()))
    rgb = sum(wi * base.image(i).astype(np.float64) for wi, i in zip(w, idx))
    valid = np.all([base.valid[i].reshape(base.rows, base.cols).astype(bool) for i in idx], axis=0)
    return rgb.astype(np.float32), valid


# --------------------------------------------------------------------------------------------------
def write_figures(res, out_dir, log=None):
    """PNG strips and RMSE plots under out_dir/reproduction/ -> {(method, key): (strip, plot)} relative paths."""
    log = log or Progress(quiet=True)
    fig_dir = Path(out_dir) / "reproduction"
    fig_dir.mkdir(parents=True, exist_ok=True)
    paths = {}
    for e in res["transitions"]:
        if "skipped" in e:
            continue
        stem = f"{e['method']}_{e['key']}"
        images = [pictures.tone_map_slice(rgb, valid) for rgb, valid in e["slices"]]
        labels = [f"t={s['t']:.2f}" for s in e["steps"]]
        strip = fig_dir / f"{stem}_strip.png"
        pictures.contact_sheet(images, labels, strip, columns=len(images), cell=64, label_height=16)
        plot = fig_dir / f"{stem}_rmse.png"
        plots.rmse_plot(e["steps"], plot, title=f"{e['method'].upper()}: {e['label']}")
        paths[(e["method"], e["key"])] = (f"reproduction/{strip.name}", f"reproduction/{plot.name}")
        log(f"figures {strip.name}, {plot.name}")
    return paths


def _f(x, digits=4):
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def _cell(g, h, k):
    """Error of grid g at (h, k), or None when outside the grid."""
    if h in g["components"] and k in g["neighbors"]:
        return float(g["error"][g["components"].index(h), g["neighbors"].index(k)])
    return None


def render_report(res, figures):
    c = res["cluster"]
    r = res["reduction"]
    L = []
    a = L.append
    a("# Reproduction of the thesis' results\n")
    a(
        f"Generated by `tools/reproduce_thesis.py --resolution {res['resolution']}` from the {res['n']} MERL NBRDF "
        f"networks; every number below is recomputed by that script with brdfmix's public API "
        f"(`open_database`, `Atlas`, `_native.cluster_sweep`, `_native.reduction_sweep`), random_state = "
        f"{RANDOM_STATE}. Thesis values are transcribed from its text. Nothing was tuned to match the thesis.\n"
    )
    a(
        f"Slice base: {res['n']} materials x {res['rows']}x{res['rows']} slices (phi_d = 90 deg), "
        f"{res['features']} of {res['features_total']} features valid in every material. Value range per channel "
        f"(1/sr): "
        + ", ".join(f"{ch} [{lo:.3g}, {hi:.4g}]" for ch, (lo, hi) in zip("RGB", res["value_range"]))
        + " (thesis, ALTA 512x512: R [0.000062, 2147.7], G [0.000021, 3729.9], B [0.000028, 4757.5]).\n"
    )

    # 1. silhouettes
    a("## 1. Clustering: mean silhouette (Table 2)\n")
    a(
        "Features z-scored per feature (population std), k-means (k-means++, 10 restarts) and k-medoids (PAM), "
        "Euclidean silhouette over all materials.\n"
    )
    a("| k | k-means (ours) | k-means (thesis) | k-medoids (ours) | k-medoids (thesis) |")
    a("|---|---|---|---|---|")
    for k in range(2, 11):
        if k not in c["k"]:
            continue
        row = c["k"].index(k)
        tk = THESIS_SILHOUETTE.get(k, (None, None))
        a(f"| {k} | {_f(c['kmeans'][row])} | {_f(tk[0])} | {_f(c['kmedoids'][row])} | {_f(tk[1])} |")
    a("")
    a(
        f"Best k >= {K_MIN}: ours k-means k = {c['kmeans_best_k']}, k-medoids k = {c['kmedoids_best_k']} "
        f"(thesis: k-means 7, k-medoids 8). **Chosen: {c['algorithm']} with k = {c['n_clusters']} "
        f"(silhouette {_f(c['silhouette'])})**; thesis: k-means with k = 7 (0.2915).\n"
    )
    if "ari_vs_table4" in c:
        a(
            f"Our k-medoids partition with k = 8 against the thesis' Table 4 (k-medoids, 8 groups): adjusted Rand "
            f"index {c['ari_vs_table4']:.3f} over {c['ari_materials']} materials (1 = identical, 0 = chance).\n"
        )

    # 2. reduction
    a("## 2. Dimensionality reduction (Tables 5 and 6)\n")
    a(
        "Distance-preservation error ||G - G~||_inf / ||G||_inf, G and G~ all-pairs shortest paths of the symmetric "
        f"kNN graph (k neighbours) in the original and reduced spaces; h in {r['mds']['components'][0]}.."
        f"{r['mds']['components'][-1]}, k in {r['mds']['neighbors'][0]}..{r['mds']['neighbors'][-1]}.\n"
    )
    a("| method | our minimum (h, k) | our error | thesis minimum (h, k) | thesis error |")
    a("|---|---|---|---|---|")
    for m in ("pca", "mds", "isomap"):
        g = r[m]
        th = THESIS_BEST.get(m)
        ttxt = f"({th[0]}, {th[1]})" if th else "none (all errors ~1.0)"
        a(
            f"| {m.upper()} | ({g['best_components']}, {g['best_neighbors']}) | {_f(g['best_error'])} | {ttxt} | "
            f"{_f(th[2]) if th else '~1.0'} |"
        )
    a("")
    a("Our errors at the two cells of Table 5:\n")
    a("| (h, k) | MDS ours | MDS thesis | Isomap ours | Isomap thesis |")
    a("|---|---|---|---|---|")
    for (h, k), tv in THESIS_DISTANCE.items():
        a(
            f"| ({h}, {k}) | {_f(_cell(r['mds'], h, k))} | {_f(tv['mds'])} | {_f(_cell(r['isomap'], h, k))} | "
            f"{_f(tv['isomap'])} |"
        )
    a("")
    a("Error along h at each method's chosen k (and at k = 30, the thesis' MDS choice):\n")
    hs = r["mds"]["components"]
    a("| method, k | " + " | ".join(f"h={h}" for h in hs) + " |")
    a("|---" * (len(hs) + 1) + "|")
    for m in ("mds", "isomap"):
        gm = r[m]
        for k in dict.fromkeys([gm["best_neighbors"], 30]):
            if k in gm["neighbors"]:
                col = gm["error"][:, gm["neighbors"].index(k)]
                a(f"| {m.upper()}, k={k} | " + " | ".join(_f(v) for v in col) + " |")
    a("")
    dis = r["isomap"]["disconnected_neighbors"]
    if dis:
        a(f"k values whose original-space kNN graph is disconnected (NaN cells, not patched): {dis}.\n")
    a(
        f"PCA vs MDS: largest |PCA score| - |MDS coordinate| difference {res['pca_mds_max_abs_diff']:.3g}; "
        f"largest difference between their error grids {res['pca_mds_grid_max_diff']:.3g}.\n"
    )

    g = r["lle"]
    a(
        f"LLE reconstruction error (sum of the h smallest non-zero eigenvalues of M = (I - W)^T (I - W), "
        f"reg = 1e-3) over h, k in {g['components'][0]}..{g['components'][-1]}; ours at the cells of Table 6 "
        "and our own ten smallest:\n"
    )
    a("| rank | (h, k) thesis | thesis error | ours at that cell | (h, k) ours | our error |")
    a("|---|---|---|---|---|---|")
    E = g["error"]
    flat = [
        (float(E[i, j]), g["components"][i], g["neighbors"][j])
        for i in range(E.shape[0])
        for j in range(E.shape[1])
        if np.isfinite(E[i, j])
    ]
    flat.sort()
    for rank in range(10):
        th = THESIS_LLE[rank]
        ours = flat[rank] if rank < len(flat) else None
        a(
            f"| {rank + 1} | ({th[0]}, {th[1]}) | {th[2]:.6f} | {_f(_cell(g, th[0], th[1]), 6)} | "
            + (f"({ours[1]}, {ours[2]}) | {ours[0]:.6f} |" if ours else "| |")
        )
    a("")
    a("Full LLE grid (rows h, columns k):\n")
    a("| h \\ k | " + " | ".join(str(k) for k in g["neighbors"]) + " |")
    a("|---" * (len(g["neighbors"]) + 1) + "|")
    for i, h in enumerate(g["components"]):
        a(f"| {h} | " + " | ".join(_f(E[i, j], 5) for j in range(E.shape[1])) + " |")
    a("")
    a(
        f"Chosen parameters: MDS h = {r['mds']['best_components']}, k = {r['mds']['best_neighbors']}; Isomap h = "
        f"{r['isomap']['best_components']}, k = {r['isomap']['best_neighbors']}; LLE h = {g['best_components']}, "
        f"k = {g['best_neighbors']} (thesis: MDS 7/30, Isomap 6/29, LLE 4/10).\n"
    )

    # 3. memberships
    a(f"## 3. Cluster memberships ({c['algorithm']}, k = {c['n_clusters']})\n")
    labels = np.asarray(c["labels"])
    for cl in range(int(labels.max()) + 1):
        members = [res["names"][i] for i in np.flatnonzero(labels == cl)]
        a(f"- **cluster {cl}** ({len(members)}): " + ", ".join(members))
    a("")

    # 4. transitions
    a("## 4. Transitions of §5.2\n")
    a(
        f"For each method with its chosen parameters and the clustering above: {res['steps']} uniform steps of t "
        "in [0, 1] (the thesis used 51, Delta t = 0.02), each step's image slice (Reinhard + sRGB, magenta = "
        "invalid), and the RMSE of each step to the previous one over the full tables with the thesis' mask "
        "(theta_i, theta_o <= 80 deg, >= 3 deg from retro-reflection, theta_d <= 70 deg), mean over RGB; "
        "bars coloured by the Delaunay simplex holding the step. Linear RMSE (the thesis plots log10).\n"
    )
    for tr in TRANSITIONS:
        a(f"### {tr['label']} (thesis Figures {tr['figures']})\n")
        a(f"Thesis: {tr['thesis']}\n")
        a(
            "| method | creation space | graph path | simplices | materials mixed | max RMSE (at t) | mean RMSE | "
            "RMSE spread (max/min) |"
        )
        a("|---|---|---|---|---|---|---|---|")
        entries = [e for e in res["transitions"] if e["key"] == tr["key"]]
        for e in entries:
            if "skipped" in e:
                a(f"| {e['method'].upper()} | skipped: {e['skipped']} | | | | | | |")
                continue
            rm = [(s["rmse"], s["t"]) for s in e["steps"][1:]]
            worst = max(rm)
            nsimp = len(dict.fromkeys(s["simplex"] for s in e["steps"]))
            mixed = sorted({nm for s in e["steps"] for nm in s["weights"]})
            spread = worst[0] / min(x for x, _ in rm) if min(x for x, _ in rm) > 0 else float("inf")
            a(
                f"| {e['method'].upper()} | {len(e['creation_space'])} materials | {len(e['path'])} nodes | {nsimp} | "
                f"{len(mixed)} | {worst[0]:.4g} (t = {worst[1]:.2f}) | {np.mean([x for x, _ in rm]):.4g} | "
                f"{spread:.3g} |"
            )
        a("")
        for e in entries:
            if "skipped" in e:
                continue
            strip, plot = figures[(e["method"], e["key"])]
            mixed = sorted({nm for s in e["steps"] for nm in s["weights"]})
            a(
                f"**{e['method'].upper()}** — materials mixed along t: {', '.join(mixed)}. Creation space: "
                f"{', '.join(e['creation_space'])}.\n"
            )
            a(f"![{e['method']} {tr['key']} slices]({strip})\n")
            a(f"![{e['method']} {tr['key']} RMSE]({plot})\n")
    a(_differences(res))
    return "\n".join(L) + "\n"


def _differences(res):
    c, r = res["cluster"], res["reduction"]
    t2 = THESIS_SILHOUETTE
    lle = r["lle"]
    E = lle["error"]
    grows_h = bool(np.all(np.diff(E, axis=0)[np.isfinite(np.diff(E, axis=0))] > 0))
    ratios = [
        tv[m] / _cell(r[m], h, k)
        for (h, k), tv in THESIS_DISTANCE.items()
        for m in ("mds", "isomap")
        if _cell(r[m], h, k) and np.isfinite(_cell(r[m], h, k))
    ]
    ratio_lo, ratio_hi = (min(ratios), max(ratios)) if ratios else (float("nan"), float("nan"))
    col = r["mds"]["error"][:, r["mds"]["neighbors"].index(r["mds"]["best_neighbors"])]
    mono = (
        "non-increasing in h at the chosen k, table above" if np.all(np.diff(col) <= 1e-12) else "mostly, table above"
    )
    txt = ["## 5. Differences and their explanations\n"]
    txt.append(
        "1. **Different slices.** We use the native 90x90 slice (phi_d = 90 deg on the MERL bins) decoded from "
        "the NBRDF neural networks (a lossy fit of each measured material); the thesis used 512x512 ALTA slices "
        "of the measured .binary files. The feature vectors differ in size "
        f"({res['features']} vs 786432), sampling (the MERL bins are quadratic in theta_h; a 512x512 slice is "
        "uniform in both angles, so it weights the specular peak differently) and values (network "
        "approximation error, clamping of negative outputs; our channel maxima are "
        f"{res['value_range'][0][1] / 2147.741455:.1f}x, {res['value_range'][1][1] / 3729.904541:.1f}x and "
        f"{res['value_range'][2][1] / 4757.463867:.1f}x the thesis'). "
        "`--resolution 512` gives the thesis' slice size, but interpolated from the same 90x90 bins, so it "
        "changes the sampling, not the information. Silhouettes, distances and reductions all depend on "
        "them, so no number is expected to match to the digit; only trends are comparable."
    )
    ours7 = c["kmeans"][c["k"].index(7)] if 7 in c["k"] else None
    txt.append(
        f"2. **Silhouettes.** Ours at k = 7: k-means {_f(ours7)} vs thesis {t2[7][0]:.4f}. Our chosen partition "
        f"is {c['algorithm']} with k = {c['n_clusters']} (thesis: k-means, 7); our best k-medoids k >= {K_MIN} is "
        f"{c['kmedoids_best_k']} (thesis 8), k-means {c['kmeans_best_k']} (thesis 7). Both k-means and PAM find local "
        "optima that depend on the seeding; the thesis does not give its seeds or restarts, and on another "
        "feature set the ranking of nearby k can change, since the curve is flat beyond k = 6 in both works."
    )
    txt.append(
        f"3. **PCA = MDS.** Classical MDS of Euclidean distances and PCA scores are the same configuration up to "
        f"the sign of each axis (largest difference here {res['pca_mds_max_abs_diff']:.2g}), so their error grids "
        f"coincide (largest difference {res['pca_mds_grid_max_diff']:.2g}). The thesis' PCA errors near 1.0 while "
        "its MDS reached 0.065 therefore cannot come from correctly scaled PCA scores; most likely it compared "
        "unscaled (whitened or unit-variance) components, or reconstructions, with the original distances."
    )
    txt.append(
        f"4. **Distance-error minima.** Ours: MDS ({r['mds']['best_components']}, {r['mds']['best_neighbors']}) "
        f"{_f(r['mds']['best_error'])}, Isomap ({r['isomap']['best_components']}, {r['isomap']['best_neighbors']}) "
        f"{_f(r['isomap']['best_error'])}; thesis MDS (7, 30) 0.0653, Isomap (6, 29) 0.0752. At the cells of Table 5 "
        f"the thesis' errors are {ratio_lo:.1f}-{ratio_hi:.1f}x ours. The MDS/PCA embedding keeps more variance "
        f"with every component, so its error falls with h ({mono}) and the minimum is at "
        f"h = {r['mds']['best_components']} (grid maximum {r['mds']['components'][-1]}); the thesis' MDS "
        "minimum at h = 7 inside its range is not what a correctly computed MDS error does on our data (its "
        "own Table 5 also falls from h = 6 to h = 7). The best k depends on where the kNN geodesics of the two "
        "spaces agree, i.e. on the slice features (point 1). Isomap's error is not monotone in h (its embedding "
        "is of the geodesics, not of the Euclidean distances), so its minimum can be at small h. The thesis only "
        "considered errors <= 0.15, which does not move a minimum."
    )
    txt.append(
        "5. **LLE reconstruction error grows with h.** It is the sum of the h smallest non-trivial eigenvalues of "
        "M; adding a component adds a non-negative eigenvalue, so for a fixed k it can only grow with h "
        f"({'strictly increasing along h in our whole grid' if grows_h else 'non-decreasing along h'}). The "
        f"minimum is therefore always at the smallest h of the grid (h = {lle['components'][0]}): the thesis' "
        "choice h = 4 is the lower bound of its range, not a property of the data. The k-dependence of the "
        f"values (ours best k = {lle['best_neighbors']}, thesis 10) reflects each dataset's local geometry and the "
        "size of the features (reg is relative to the local Gram trace)."
    )
    txt.append(
        "6. **Transitions.** Our sequences use fewer steps (the report keeps figures small) and show image slices, "
        "not PBRT renderings. The clusters, reduced spaces, creation spaces and therefore the simplices crossed "
        "follow from the points above, so the membership of each creation space and the places where the RMSE "
        "jumps differ from the thesis' figures; what is comparable is the qualitative behaviour: jumps where the "
        "segment changes simplex, and large steps near an end when an interest point is far from the other "
        "vertices of its simplices (the t of our largest step is in the tables of section 4)."
    )
    flat = [
        f"{e['method'].upper()} {e['key']}"
        for e in res["transitions"]
        if "skipped" not in e
        and len({nm for s in e["steps"] for nm in s["weights"]})
        <= len(e["steps"][0]["weights"]) + len(e["steps"][-1]["weights"])
    ]
    txt.append(
        "7. **Constant RMSE.** When the triangle (or segment) spanned by the interest points' materials is itself a "
        "face of the Delaunay triangulation, every step lies on that face: its barycentric weights are exactly "
        "(1 - t) a + t b over the interest materials only, whichever full-dimensional simplex id the locator "
        "reports, so consecutive steps differ by the same table difference and the RMSE is the same at every "
        f"step (spread 1): the sequence is then the plain linear blend of the two interest points. In "
        f"h = {r['mds']['best_components']} dimensions (MDS) with ~50 creation-space points such faces are "
        "common. Cases here "
        f"that mix only the interest materials: {', '.join(flat) if flat else 'none'}. The thesis' varying "
        "variations come from segments that cross simplices with other vertices."
    )
    txt.append(
        "8. **Table 3 not compared.** The thesis' k-means memberships (Table 3) are an image and not in its text; "
        "Table 4 (k-medoids, 8 groups) is compared with an adjusted Rand index in section 1."
    )
    return "\n".join(txt) + "\n"


def reproduce(data_dir=DEFAULT_DATA, out_dir=REPO / "docs", resolution="native", steps=11, log=None):
    """compute() + figures + REPRODUCTION.md in out_dir -> (results dict, report path)."""
    log = log or Progress(quiet=True)
    res = compute(data_dir, resolution=resolution, steps=steps, log=log)
    figures = write_figures(res, out_dir, log=log)
    path = Path(out_dir) / "REPRODUCTION.md"
    write_text_atomically(path, render_report(res, figures))
    log(f"wrote {path}")
    return res, path


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--resolution", default="native", help="'native' (90x90, default) or 512 (the thesis' size)")
    p.add_argument("--out", default=str(REPO / "docs"), help="output folder (REPRODUCTION.md + reproduction/*.png)")
    p.add_argument("--data", default=str(DEFAULT_DATA), help="MERL NBRDF folder")
    p.add_argument("--steps", type=int, default=11, help="steps of t per transition (default 11)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = p.parse_args(argv)
    if args.resolution not in ("native", "512"):
        p.error("--resolution must be 'native' or 512")
    resolution = "native" if args.resolution == "native" else 512
    reproduce(args.data, args.out, resolution=resolution, steps=args.steps, log=Progress(args.quiet))
    return 0


if __name__ == "__main__":
    sys.exit(main())
