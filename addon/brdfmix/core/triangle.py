"""The clickable triangle of three interest points, without Blender: where it sits in a region, pixel
<-> barycentric weights (clamped into the triangle), what to draw, and the click / drag / confirm /
cancel logic of the picking session. The add-on's modal operator (blender/triangle_ui.py) only turns
events into PickSession.event calls and the draw list into GPU batches.

    corners = layout(region_width, region_height)         # A bottom left, B bottom right, C top
    u, v, w = weights_at((x, y), corners)                  # the nearest point of the triangle's
    x, y = point_at((u, v, w), corners)
    session = PickSession(corners, (0.2, 0.3, 0.5), apply=lambda w: ...)
    session.event("LEFTMOUSE", "PRESS", x, y)              # -> "RUNNING", apply(new weights)

Pure Python (no numpy): it runs inside Blender's draw callback on every redraw."""

import math

SIZE_FRACTION = 0.6  # of the region's smaller side: the triangle's width
MIN_SIDE, MAX_SIDE = 60.0, 480.0  # pixels
MARKER_RADIUS = 7.0
OUTLINE = 2.0  # pixels
LABEL_OFFSET = 14.0
SNAP = 1e-6  # weights this close to 0 are 0 (a corner click gives exactly that point)

# RGBA of the draw list's parts (the viewport's overlay colours are not reachable from a draw callback).
FILL = (0.1, 0.1, 0.1, 0.55)
EDGE = (0.9, 0.9, 0.9, 0.9)
MARKER = (1.0, 0.6, 0.1, 1.0)
PREVIOUS = (0.6, 0.6, 0.6, 0.9)


def layout(width, height, x0=0.0, y0=0.0):
    """Corners (A, B, C) of an equilateral triangle centred in a region of width x height pixels
    (lower left corner at x0, y0): A bottom left, B bottom right, C on top. ValueError for a region
    too small to hold it."""
    width, height = float(width), float(height)
    if not (width > 0 and height > 0):
        raise ValueError(f"the region is {width:g} x {height:g} pixels; the triangle needs a visible region")
    side = min(max(SIZE_FRACTION * min(width, height / (math.sqrt(3) / 2)), MIN_SIDE), MAX_SIDE)
    tall = side * math.sqrt(3) / 2
    cx, cy = x0 + width / 2, y0 + height / 2
    bottom = cy - tall / 2
    return ((cx - side / 2, bottom), (cx + side / 2, bottom), (cx, bottom + tall))


def barycentric(p, corners):
    """(u, v, w) of point p with respect to corners (A, B, C): p = u A + v B + w C, u + v + w = 1;
    negative outside the triangle. ValueError for a degenerate triangle."""
    (ax, ay), (bx, by), (cx, cy) = corners
    px, py = p
    det = (by - cy) * (ax - cx) + (cx - bx) * (ay - cy)
    if abs(det) < 1e-12:
        raise ValueError("the triangle's corners are on one line")
    u = ((by - cy) * (px - cx) + (cx - bx) * (py - cy)) / det
    v = ((cy - ay) * (px - cx) + (ax - cx) * (py - cy)) / det
    return u, v, 1.0 - u - v


def _closest_on_segment(p, a, b):
    ex, ey = b[0] - a[0], b[1] - a[1]
    s = ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / (ex * ex + ey * ey)
    s = min(max(s, 0.0), 1.0)
    return (a[0] + s * ex, a[1] + s * ey)


def clamp(p, corners):
    """The point of the triangle nearest to p (p itself inside): a drag past an edge slides along it,
    past a corner stays at the corner."""
    if min(barycentric(p, corners)) >= 0.0:
        return (float(p[0]), float(p[1]))
    edges = [(corners[i], corners[(i + 1) % 3]) for i in range(3)]
    candidates = [_closest_on_segment(p, a, b) for a, b in edges]
    return min(candidates, key=lambda q: (q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2)


def weights_at(p, corners):
    """The weights (u, v, w) of A, B, C at pixel p, clamped into the triangle (the nearest point of
    it): each >= 0, summing to 1; weights below SNAP are 0."""
    u, v, w = barycentric(clamp(p, corners), corners)
    ws = [0.0 if x < SNAP else x for x in (u, v, w)]
    total = sum(ws)
    return tuple(x / total for x in ws)


def point_at(weights, corners):
    """The pixel of weights (u, v, w) (normalised first; ValueError unless >= 0 with a positive sum)."""
    ws = [float(x) for x in weights]
    if len(ws) != 3 or not all(math.isfinite(x) and x >= 0 for x in ws) or not sum(ws) > 0:
        raise ValueError(f"the triangle needs three weights >= 0 with a positive sum, got {weights!r}")
    total = sum(ws)
    ws = [x / total for x in ws]
    return (
        sum(x * c[0] for x, c in zip(ws, corners)),
        sum(x * c[1] for x, c in zip(ws, corners)),
    )


def _quad(a, b, half):
    """Two triangles covering the segment a-b widened by `half` pixels on each side."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy) or 1.0
    ox, oy = -dy / n * half, dx / n * half
    p = [(a[0] + ox, a[1] + oy), (b[0] + ox, b[1] + oy), (b[0] - ox, b[1] - oy), (a[0] - ox, a[1] - oy)]
    return [p[0], p[1], p[2], p[0], p[2], p[3]]


def _disc(c, radius, segments=16):
    out = []
    for k in range(segments):
        t0, t1 = 2 * math.pi * k / segments, 2 * math.pi * (k + 1) / segments
        out += [c, (c[0] + radius * math.cos(t0), c[1] + radius * math.sin(t0))]
        out.append((c[0] + radius * math.cos(t1), c[1] + radius * math.sin(t1)))
    return out


def point_label(point):
    """A corner's label: an interest point {name: weight} as its main material (+N for a mix)."""
    names = sorted(point, key=lambda n: (-point[n], n))
    return names[0] if len(names) == 1 else f"{names[0]} +{len(names) - 1}"


def draw_list(corners, weights, labels, previous=None):
    """What the callback draws, in region pixels: [(rgba, [triangle vertices])] drawn in order (the
    fill, the outline, the previous weights' marker, the current marker) and [(text, x, y, align)]
    labels, align 'left' / 'center' / 'right' saying where (x, y) is on the text's baseline: each
    corner's label just outside it, away from the centre (A's ends at its left, B's starts at its
    right, C's is centred above it); the weights' read-out starts below A."""
    batches = [(FILL, [tuple(c) for c in corners])]
    edge = []
    for i in range(3):
        edge += _quad(corners[i], corners[(i + 1) % 3], OUTLINE / 2)
    batches.append((EDGE, edge))
    if previous is not None:
        batches.append((PREVIOUS, _disc(point_at(previous, corners), MARKER_RADIUS * 0.6)))
    batches.append((MARKER, _disc(point_at(weights, corners), MARKER_RADIUS)))
    cx = sum(c[0] for c in corners) / 3
    cy = sum(c[1] for c in corners) / 3
    texts = []
    for c, text in zip(corners, labels):
        dx, dy = c[0] - cx, c[1] - cy
        n = math.hypot(dx, dy) or 1.0
        align = "center" if abs(dx) < 0.2 * n else "right" if dx < 0 else "left"
        texts.append((str(text), c[0] + dx / n * LABEL_OFFSET, c[1] + dy / n * LABEL_OFFSET, align))
    low = min(c[1] for c in corners)
    readout = "  ".join(f"{name} {100.0 * float(w):.0f}%" for name, w in zip("ABC", weights))
    hint = "   (release / Enter: keep, Esc / right-click: restore)"
    texts.append((readout + hint, corners[0][0], low - 3 * LABEL_OFFSET, "left"))
    return batches, texts


RUNNING, FINISHED, CANCELLED = "RUNNING", "FINISHED", "CANCELLED"
CONFIRM_KEYS = ("RET", "NUMPAD_ENTER", "SPACE")
CANCEL_KEYS = ("ESC", "RIGHTMOUSE")


class PickSession:
    """One click-and-drag in the triangle. `apply(weights)` is called with each new (u, v, w) (on a
    click, while dragging) and, on cancel, with the weights the session started from. event(type,
    value, x, y) takes Blender's event type / value names and the pointer in the triangle's pixels
    -> RUNNING, FINISHED (kept) or CANCELLED (restored)."""

    def __init__(self, corners, weights, apply):
        barycentric((0.0, 0.0), corners)  # ValueError for a degenerate triangle
        point_at(weights, corners)  # ValueError for bad weights
        total = sum(float(x) for x in weights)
        self.corners = tuple(tuple(float(v) for v in c) for c in corners)
        self.start = tuple(float(x) / total for x in weights)
        self.weights = self.start
        self._apply = apply
        self.dragging = False
        self.state = RUNNING

    def _set(self, x, y):
        w = weights_at((x, y), self.corners)
        if w != self.weights:
            self.weights = w
            self._apply(w)

    def event(self, kind, value, x, y):
        if self.state != RUNNING:
            return self.state
        if kind in CANCEL_KEYS and value == "PRESS":
            self.state = CANCELLED
            if self.weights != self.start:
                self.weights = self.start
                self._apply(self.start)
        elif kind in CONFIRM_KEYS and value == "PRESS":
            self.state = FINISHED
        elif kind == "LEFTMOUSE" and value == "PRESS":
            self.dragging = True
            self._set(x, y)
        elif kind == "LEFTMOUSE" and value == "RELEASE" and self.dragging:
            self._set(x, y)
            self.dragging = False
            self.state = FINISHED
        elif kind in ("MOUSEMOVE", "INBETWEEN_MOUSEMOVE") and self.dragging:
            self._set(x, y)
        return self.state

    def draw_list(self, labels):
        return draw_list(
            self.corners, self.weights, labels, previous=self.start if self.weights != self.start else None
        )
