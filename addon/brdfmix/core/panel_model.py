"""What the add-on's panel shows and asks, without Blender: interest points from the list entries,
the search filter, cluster colour tags and the read-out lines. bpy-free and native-free, so the
panel's logic is tested with plain pytest and the panel itself only lays these values out."""

from collections import OrderedDict

N_COLOR_TAGS = 20  # Blender's COLORSET_01_VEC .. COLORSET_20_VEC icons (3.4 through 5.0)


class InterestError(ValueError):
    """An interest point the user has not finished (the message says what to do)."""


def shares(entries):
    """[(name, weight), ...] -> [share, ...]: each weight over their sum (what the panel displays
    next to each entry); all zeros when the sum is not positive."""
    weights = [max(float(w), 0.0) for _, w in entries]
    total = sum(weights)
    return [w / total if total > 0 else 0.0 for w in weights]


def interest_spec(entries, label="A"):
    """[(name, weight), ...] from the panel -> OrderedDict name -> weight summing to 1 (duplicate
    names merged, zero weights dropped): what core Atlas and the api accept as an interest point."""
    entries = [(str(n), float(w)) for n, w in entries]
    if not entries:
        raise InterestError(
            f"interest point {label} is empty: select a material in the list and press 'Add to {label}'"
        )
    unnamed = [i for i, (n, _) in enumerate(entries) if not n.strip()]
    if unnamed:
        raise InterestError(f"interest point {label}, entry {unnamed[0] + 1} has no material: pick one or remove it")
    negative = [n for n, w in entries if not w >= 0]
    if negative:
        raise InterestError(f"interest point {label}: the weight of '{negative[0]}' is negative; weights are >= 0")
    merged = OrderedDict()
    for name, w in entries:
        merged[name] = merged.get(name, 0.0) + w
    total = sum(merged.values())
    if total <= 0:
        raise InterestError(f"interest point {label}: all weights are 0; give at least one entry a weight above 0")
    return OrderedDict((n, w / total) for n, w in merged.items() if w > 0)


MAX_NAME = 63  # Blender's ID names hold 63 bytes


def material_name(a, b, t):
    """A default name for the material at t between interest points a and b ({name: weight}) that
    fits Blender's 63-byte ID names: 'A to B t=0.35', a mix shown as its main material + how many more."""

    def label(point, room):
        names = sorted(point, key=lambda n: (-point[n], n))
        text = names[0] if len(names) == 1 else f"{names[0]}+{len(names) - 1}"
        return text if len(text.encode("utf-8")) <= room else text.encode("utf-8")[:room].decode("utf-8", "ignore")

    tail = f" t={float(t):.2f}"
    room = (MAX_NAME - len(" to ") - len(tail)) // 2
    return f"{label(a, room)} to {label(b, room)}{tail}"


def triangle_weights(u, v):
    """The triangle picker's sliders -> (u, v, w = 1 - u - v): the weights of A, B and C. InterestError
    when u + v exceeds 1 (C's weight would be negative); a rounding error below 1e-9 is C = 0."""
    u, v = float(u), float(v)
    if not (0.0 <= u <= 1.0 and 0.0 <= v <= 1.0):
        raise InterestError(f"the triangle's weights of A ({u:.3f}) and B ({v:.3f}) must be in [0, 1]")
    w = 1.0 - u - v
    if w < -1e-9:
        raise InterestError(
            f"the weights of A ({u:.3f}) and B ({v:.3f}) add up to {u + v:.3f}, more than 1: lower one, "
            f"C gets 1 - A - B"
        )
    return u, v, max(w, 0.0)


def points_name(points, weights):
    """A default name for the material among weighted interest points ({name: weight} each) that fits
    Blender's 63-byte ID names: 'A+B+C 50/30/20' (a mix shown as its main material)."""
    heads = [sorted(p, key=lambda n: (-p[n], n))[0] for p in points]
    tail = " " + "/".join(f"{100.0 * float(w):.0f}" for w in weights)
    room = max(1, (MAX_NAME - len(tail)) // len(heads) - 1)
    text = "+".join(
        h if len(h.encode("utf-8")) <= room else h.encode("utf-8")[:room].decode("utf-8", "ignore") for h in heads
    )
    return text + tail


def matches(name, text):
    """Search filter: every whitespace-separated word of `text` occurs in `name` (case-insensitive);
    an empty filter matches everything. 'gold rough' finds 'gold-rough' and 'rough gold paint'."""
    name = name.lower()
    return all(word in name for word in str(text).lower().split())


def filter_names(names, text):
    return [n for n in names if matches(n, text)]


def cluster_icon(label):
    """Blender icon name of a cluster's colour tag (cluster labels 0, 1, ... cycle through 20
    colours); 'BLANK1' (an empty square) when no atlas is built."""
    if label is None or int(label) < 0:
        return "BLANK1"
    return f"COLORSET_{int(label) % N_COLOR_TAGS + 1:02d}_VEC"


def cluster_labels(atlas):
    """{material name: cluster label} of a fitted core Atlas (empty for None)."""
    if atlas is None:
        return {}
    return {name: int(label) for name, label in zip(atlas.names_, atlas.labels_)}


def atlas_summary(atlas):
    """One line describing a fitted atlas (the panel's status)."""
    p = atlas.chosen_params_()
    neighbours = "" if p["method"] in ("mds", "pca") else f", {p['n_neighbors']} neighbours"
    return (
        f"{len(atlas.names_)} materials, {p['n_clusters']} clusters, {p['method'].upper()} "
        f"{p['n_components']}-D{neighbours}"
    )


def atlas_lines(atlas):
    """atlas_summary in two short lines (the sidebar is narrow)."""
    p = atlas.chosen_params_()
    neighbours = "" if p["method"] in ("mds", "pca") else f", {p['n_neighbors']} neighbours"
    return [
        f"{len(atlas.names_)} materials, {p['n_clusters']} clusters",
        f"{p['method'].upper()} {p['n_components']}-D{neighbours}",
    ]


def weight_lines(weights, limit=8):
    """{name: weight} -> ['name  52.1 %', ...] largest first; the rest summed in one line."""
    items = sorted(((str(n), float(w)) for n, w in dict(weights or {}).items()), key=lambda x: (-x[1], x[0]))
    lines = [f"{n}  {100.0 * w:.1f} %" for n, w in items[:limit]]
    rest = items[limit:]
    if rest:
        lines.append(f"{len(rest)} more  {100.0 * sum(w for _, w in rest):.1f} %")
    return lines


def simplex_text(simplex, n_vertices=None):
    """The simplex read-out: the id of the creation space's Delaunay simplex holding s(t) (the api
    stores it as [id]; an interest point that is a mix has no single simplex: '-'), and how many of
    its vertices (database materials) contribute."""
    if isinstance(simplex, (list, tuple)):
        simplex = simplex[0] if len(simplex) == 1 else None
    if simplex is None:
        text = "-"
    else:
        text = f"#{int(simplex)}"
    if n_vertices is not None:
        text += f" ({int(n_vertices)} {'vertex' if int(n_vertices) == 1 else 'vertices'})"
    return text


def fit_error_text(error):
    if error is None:
        return "-"
    return f"{float(error):.4g}"


def fresnel_text(record):
    """The active material's Fresnel line from its model record: the terms' IOR or off, and the render
    check's two scores (mean dE of the fits without / with the terms) when it chose."""
    ior = float(record.get("fresnel_ior") or 0.0)
    text = f"Fresnel terms: IOR {ior:.2f}" if ior > 0 else "Fresnel terms: off"
    choice = record.get("fresnel_choice")
    if isinstance(choice, dict) and {"ggx", "fresnel"} <= set(choice):
        verdict = "kept" if ior > 0 else "dropped"
        text += f" ({verdict} by the check: dE {float(choice['fresnel']):.2f} with, {float(choice['ggx']):.2f} without)"
    return text


def progress_text(fraction, status, elapsed):
    """Header / status-bar text of a running build."""
    status = f": {status}" if status else ""
    return f"brdfmix: building atlas {100.0 * float(fraction):.0f}%{status} ({elapsed:.0f} s) - Esc to cancel"
