"""Small raster plots drawn with numpy (no matplotlib): RMSE per step, the 2-D map of the reduced space.
Images are (H, W, 3) float32 in [0, 1], written with the native write_image; text via native.draw_text."""

import os

import numpy as np

from .native import native
from .pictures import label_font

# Distinguishable colours (Tableau 10), cycled for clusters and simplices.
PALETTE = (
    np.array(
        [
            (31, 119, 180),
            (255, 127, 14),
            (44, 160, 44),
            (214, 39, 40),
            (148, 103, 189),
            (140, 86, 75),
            (227, 119, 194),
            (127, 127, 127),
            (188, 189, 34),
            (23, 190, 207),
        ],
        dtype=np.float32,
    )
    / 255.0
)


def colour(i):
    return PALETTE[int(i) % len(PALETTE)]


class Canvas:
    """A white image with a plotting frame mapping data (x, y) to pixels."""

    def __init__(self, width, height, xlim, ylim, margin=(70, 20, 40, 55)):
        self.img = np.ones((height, width, 3), dtype=np.float32)
        self.w, self.h = width, height
        self.left, self.right, self.top, self.bottom = margin
        self.xlim = _padded(xlim)
        self.ylim = _padded(ylim)
        self.font = label_font()

    def px(self, x, y):
        x0, x1 = self.xlim
        y0, y1 = self.ylim
        u = self.left + (np.asarray(x, dtype=np.float64) - x0) / (x1 - x0) * (self.w - self.left - self.right)
        v = (
            self.h
            - self.bottom
            - (np.asarray(y, dtype=np.float64) - y0) / (y1 - y0) * (self.h - self.top - self.bottom)
        )
        return u, v

    def line_px(self, u0, v0, u1, v1, rgb, width=1):
        n = int(max(abs(u1 - u0), abs(v1 - v0)) * 2) + 2
        us, vs = np.linspace(u0, u1, n), np.linspace(v0, v1, n)
        r = width / 2.0
        for du in np.arange(-r + 0.5, r + 0.5) if width > 1 else (0.0,):
            for dv in np.arange(-r + 0.5, r + 0.5) if width > 1 else (0.0,):
                self._set(us + du, vs + dv, rgb)

    def line(self, xs, ys, rgb, width=1):
        u, v = self.px(xs, ys)
        for k in range(len(u) - 1):
            self.line_px(u[k], v[k], u[k + 1], v[k + 1], rgb, width)

    def disc(self, x, y, radius, rgb, ring=None):
        u, v = self.px(x, y)
        r = int(np.ceil(radius)) + 2
        dv, du = np.mgrid[-r : r + 1, -r : r + 1]
        d = np.sqrt(du**2 + dv**2)
        if ring is not None:
            sel = d <= radius + 1.5
            self._set(u + du[sel], v + dv[sel], ring)
        sel = d <= radius
        self._set(u + du[sel], v + dv[sel], rgb)

    def rect_px(self, u0, v0, u1, v1, rgb):
        u0, u1 = sorted((int(round(u0)), int(round(u1))))
        v0, v1 = sorted((int(round(v0)), int(round(v1))))
        u0, v0 = max(u0, 0), max(v0, 0)
        self.img[v0 : min(v1 + 1, self.h), u0 : min(u1 + 1, self.w)] = rgb

    def text(self, u, v, s, size=12, rgb=(0.1, 0.1, 0.1)):
        native.draw_text(self.img, int(u), int(v), str(s), size, tuple(float(c) for c in rgb), self.font)

    def axes(self, xlabel, ylabel, title=None, xticks=5, yticks=5):
        grey = np.array((0.2, 0.2, 0.2), dtype=np.float32)
        x0, x1 = self.xlim
        y0, y1 = self.ylim
        ub, vb = self.px(x0, y0)
        ue, ve = self.px(x1, y1)
        self.line_px(ub, vb, ue, vb, grey)
        self.line_px(ub, vb, ub, ve, grey)
        for x in np.linspace(x0, x1, xticks):
            u, _ = self.px(x, y0)
            self.line_px(u, vb, u, vb + 4, grey)
            self.text(u - 12, vb + 17, _fmt(x), 11)
        for y in np.linspace(y0, y1, yticks):
            _, v = self.px(x0, y)
            self.line_px(ub - 4, v, ub, v, grey)
            self.text(4, v + 4, _fmt(y), 11)
        self.text((ub + ue) / 2 - 4 * len(xlabel), self.h - 8, xlabel, 13)
        self.text(4, self.top - 4 if self.top > 16 else 14, ylabel, 13)
        if title:
            self.text(self.left, 16, title, 14)

    def save(self, path):
        native.write_image(os.fspath(path), self.img)
        return path

    def _set(self, u, v, rgb):
        u = np.round(np.asarray(u)).astype(np.int64).ravel()
        v = np.round(np.asarray(v)).astype(np.int64).ravel()
        ok = (u >= 0) & (u < self.w) & (v >= 0) & (v < self.h)
        self.img[v[ok], u[ok]] = rgb


def _padded(lim):
    lo, hi = float(lim[0]), float(lim[1])
    if not hi > lo:
        lo, hi = lo - 0.5, hi + 0.5
    pad = 0.04 * (hi - lo)
    return lo - pad, hi + pad


def _fmt(x):
    return f"{x:.3g}"


def rmse_plot(steps, path, title="RMSE between consecutive materials"):
    """Bars of each step's RMSE to the previous one, over t, coloured by the step's simplex."""
    ts = np.array([s["t"] for s in steps[1:]])
    r = np.array([s["rmse"] for s in steps[1:]], dtype=np.float64)
    simplices = [s["simplex"] for s in steps]
    order = {sid: k for k, sid in enumerate(dict.fromkeys(simplices))}
    c = Canvas(900, 420, (0.0, 1.0), (0.0, float(r.max()) if r.size else 1.0), margin=(70, 20, 40, 55))
    c.ylim = (0.0, c.ylim[1])
    half = max(1.5, 0.4 * (c.w - c.left - c.right) / max(len(steps), 2))
    for t, v, step in zip(ts, r, steps[1:]):
        u, top = c.px(t, v)
        _, base = c.px(t, 0.0)
        c.rect_px(u - half, top, u + half, base, colour(order[step["simplex"]]))
    c.axes("t (position along the segment)", "RMSE (1/sr)", title + f" - {len(order)} simplices")
    for k, sid in enumerate(list(order)[:10]):
        u = c.w - c.right - 150
        v = c.top + 8 + 16 * k
        c.rect_px(u, v - 9, u + 10, v, colour(k))
        c.text(u + 14, v, f"simplex {sid}", 11)
    return c.save(path)


def reduced_map(atlas, space, path, title=None, route="segment"):
    """First two reduced coordinates: every material coloured by cluster, the creation space ringed,
    the graph path between the anchors (dark line), the interest segment (red) and, for
    route='path', the route a -> intermediate materials -> b that the sequence follows (blue, its
    corners marked)."""
    Y = atlas.embedding_
    if Y.shape[1] == 1:
        Y = np.column_stack([Y[:, 0], np.zeros(len(Y))])
    x, y = Y[:, 0], Y[:, 1]
    c = Canvas(820, 700, (x.min(), x.max()), (y.min(), y.max()), margin=(70, 30, 40, 55))
    members = set(int(i) for i in space.indices)
    path_idx = list(space.path)
    c.line(x[path_idx], y[path_idx], (0.25, 0.25, 0.25), width=2)
    for i in range(len(Y)):
        ring = (0.0, 0.0, 0.0) if i in members else None
        c.disc(x[i], y[i], 5 if i in members else 3.5, colour(atlas.labels_[i]), ring=ring)
    p, q = space.p, space.q
    c.line([p[0], q[0]], [p[1], q[1] if len(q) > 1 else 0.0], (0.85, 0.05, 0.05), width=3)
    if route == "path":
        W = space.waypoints("path")
        wy = W[:, 1] if W.shape[1] > 1 else np.zeros(len(W))
        c.line(W[:, 0], wy, (0.1, 0.35, 0.9), width=3)
        for k in range(1, len(W) - 1):
            c.disc(W[k, 0], wy[k], 3, (0.1, 0.35, 0.9))  # inside the member ring
    for point, label in ((p, "a"), (q, "b")):
        py_ = point[1] if len(point) > 1 else 0.0
        c.disc(point[0], py_, 6, (0.85, 0.05, 0.05), ring=(1.0, 1.0, 1.0))
        u, v = c.px(point[0], py_)
        c.text(u + 8, v - 6, label, 14, (0.85, 0.05, 0.05))
    for i in path_idx:
        u, v = c.px(x[i], y[i])
        c.text(u + 6, v + 12, atlas.names_[i][:18], 10, (0.2, 0.2, 0.2))
    c.axes(
        "reduced coordinate 1",
        "reduced coordinate 2",
        title
        or f"{atlas.method.upper()} space: {atlas.n_clusters_} clusters (colours), creation space ringed, "
        f"path dark, segment red"
        + (", route blue" if route == "path" else ""),
    )
    return c.save(path)
