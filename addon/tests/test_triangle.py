"""The clickable triangle's geometry and picking session (core/triangle.py), checked against
independent computations: barycentric weights by a numpy linear solve, the clamped point by a dense
brute-force search over the triangle, the drawn triangles by their areas."""

import math

import numpy as np
import pytest

from brdfmix.core import triangle

CORNERS = ((10.0, 20.0), (210.0, 30.0), (90.0, 190.0))  # not equilateral, not axis-aligned


def solve_bary(p, corners):
    A = np.array([[c[0] for c in corners], [c[1] for c in corners], [1.0, 1.0, 1.0]])
    return np.linalg.solve(A, [p[0], p[1], 1.0])


def brute_nearest(p, corners, n=400):
    """The nearest of a dense barycentric grid of the triangle's points."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    u, v = i[keep] / n, j[keep] / n
    w = 1 - u - v
    C = np.array(corners)
    pts = np.outer(u, C[0]) + np.outer(v, C[1]) + np.outer(w, C[2])
    d = ((pts - p) ** 2).sum(1)
    return pts[np.argmin(d)]


def test_barycentric_matches_a_linear_solve():
    rng = np.random.default_rng(1)
    for p in rng.uniform(-100, 300, size=(50, 2)):
        np.testing.assert_allclose(triangle.barycentric(p, CORNERS), solve_bary(p, CORNERS), atol=1e-9)


def test_weights_inside_are_the_barycentric_weights_and_reproduce_the_point():
    rng = np.random.default_rng(2)
    for _ in range(50):
        w = rng.dirichlet([1, 1, 1])
        p = np.array(CORNERS).T @ w
        got = triangle.weights_at(p, CORNERS)
        np.testing.assert_allclose(got, w, atol=1e-9)
        np.testing.assert_allclose(triangle.point_at(got, CORNERS), p, atol=1e-9)


def test_outside_clamps_to_the_nearest_point_of_the_triangle():
    rng = np.random.default_rng(3)
    side = 200.0
    for p in rng.uniform(-150, 350, size=(60, 2)):
        q = triangle.clamp(p, CORNERS)
        assert np.linalg.norm(np.array(q) - brute_nearest(p, CORNERS)) < side / 400 * 1.5
        w = triangle.weights_at(p, CORNERS)
        assert min(w) >= 0 and sum(w) == pytest.approx(1.0)
        np.testing.assert_allclose(triangle.point_at(w, CORNERS), q, atol=1e-6)


def test_corners_and_beyond_give_exactly_one_point():
    for k, c in enumerate(CORNERS):
        assert triangle.weights_at(c, CORNERS) == tuple(1.0 if i == k else 0.0 for i in range(3))
    # Far below the edge A-B, past A: A itself (no C weight, no negative weight).
    assert triangle.weights_at((-500.0, -500.0), CORNERS) == (1.0, 0.0, 0.0)
    # Straight below the middle of A-B: halfway on that edge, C = 0.
    mid = ((CORNERS[0][0] + CORNERS[1][0]) / 2, (CORNERS[0][1] + CORNERS[1][1]) / 2)
    ex, ey = CORNERS[1][0] - CORNERS[0][0], CORNERS[1][1] - CORNERS[0][1]
    below = (mid[0] + ey, mid[1] - ex)  # along the outward normal
    u, v, w = triangle.weights_at(below, CORNERS)
    assert (u, v, w) == pytest.approx((0.5, 0.5, 0.0)) and w == 0.0


def test_layout_is_an_equilateral_triangle_inside_the_region():
    for width, height in ((800, 600), (300, 900), (50, 40)):
        a, b, c = triangle.layout(width, height, x0=5, y0=7)
        sides = [math.dist(a, b), math.dist(b, c), math.dist(c, a)]
        assert sides == pytest.approx([sides[0]] * 3)
        if width > 100:  # large enough not to be the minimum size
            for x, y in (a, b, c):
                assert 5 <= x <= 5 + width and 7 <= y <= 7 + height
        assert a[1] == b[1] < c[1] and a[0] < b[0]
    with pytest.raises(ValueError, match="visible region"):
        triangle.layout(0, 100)


def test_bad_input_is_a_readable_error():
    with pytest.raises(ValueError, match="on one line"):
        triangle.barycentric((0, 0), ((0, 0), (1, 1), (2, 2)))
    for bad in ((1, -1, 1), (0, 0, 0), (1, float("nan"), 0), (1, 1)):
        with pytest.raises(ValueError, match="three weights"):
            triangle.point_at(bad, CORNERS)


def area(tris):
    t = np.array(tris).reshape(-1, 3, 2)
    e1, e2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    return 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()


def test_draw_list_fills_the_triangle_outlines_it_and_marks_the_weights():
    weights = (0.2, 0.3, 0.5)
    batches, texts = triangle.draw_list(CORNERS, weights, ["gold", "red +1", "felt"], previous=(1, 0, 0))
    (fill_rgba, fill), (_, edge), (_, previous), (marker_rgba, marker) = batches
    assert area(fill) == pytest.approx(area(CORNERS))
    perimeter = sum(math.dist(CORNERS[i], CORNERS[(i + 1) % 3]) for i in range(3))
    assert area(edge) == pytest.approx(perimeter * triangle.OUTLINE)
    centre = np.array(CORNERS).T @ np.array(weights)
    m = np.array(marker)
    np.testing.assert_allclose(m.mean(0), centre, atol=triangle.MARKER_RADIUS)  # the disc around the point
    assert np.linalg.norm(m - centre, axis=1).max() == pytest.approx(triangle.MARKER_RADIUS)
    assert np.linalg.norm(np.array(previous) - CORNERS[0], axis=1).max() == pytest.approx(0.6 * triangle.MARKER_RADIUS)
    assert len(marker) % 3 == 0 and len(edge) % 3 == 0 and marker_rgba != fill_rgba
    labels = {t: (x, y) for t, x, y, _ in texts}
    for name, c in zip(["gold", "red +1", "felt"], CORNERS):  # each label just outside its corner
        assert math.dist(labels[name], c) == pytest.approx(triangle.LABEL_OFFSET)
        assert math.dist(labels[name], centre) > math.dist(c, centre) - 1
    assert texts[-1][0].startswith("A 20%  B 30%  C 50%") and texts[-1][3] == "left"
    # On the screen's triangle: A's label ends left of A, B's starts right of B, C's is centred.
    _, texts = triangle.draw_list(triangle.layout(400, 300), weights, ["a", "b", "c"])
    assert [t[3] for t in texts[:3]] == ["right", "left", "center"]
    assert triangle.point_label({"a": 0.25, "b": 0.75}) == "b +1" and triangle.point_label({"x": 1.0}) == "x"


def press(session, kind, value, p):
    return session.event(kind, value, p[0], p[1])


def test_session_click_drag_release_keeps_the_last_weights():
    applied = []
    s = triangle.PickSession(CORNERS, (0.2, 0.3, 0.5), applied.append)
    assert press(s, "MOUSEMOVE", "NOTHING", CORNERS[0]) == "RUNNING" and applied == []  # no button: nothing
    assert press(s, "LEFTMOUSE", "PRESS", CORNERS[1]) == "RUNNING" and applied == [(0.0, 1.0, 0.0)]
    assert press(s, "MOUSEMOVE", "NOTHING", (1000.0, -1000.0)) == "RUNNING"  # far out: clamped, still B
    assert applied == [(0.0, 1.0, 0.0)]  # an unchanged weight is not applied again
    mid = np.array(CORNERS).T @ np.array([0.25, 0.25, 0.5])
    press(s, "MOUSEMOVE", "NOTHING", mid)
    np.testing.assert_allclose(applied[-1], (0.25, 0.25, 0.5), atol=1e-9)
    assert press(s, "LEFTMOUSE", "RELEASE", mid) == "FINISHED"
    n = len(applied)
    assert press(s, "LEFTMOUSE", "PRESS", CORNERS[2]) == "FINISHED" and len(applied) == n  # over: ignored


@pytest.mark.parametrize("key", ["ESC", "RIGHTMOUSE"])
def test_session_cancel_restores_the_starting_weights(key):
    applied = []
    s = triangle.PickSession(CORNERS, (2, 3, 5), applied.append)  # normalised
    assert s.start == pytest.approx((0.2, 0.3, 0.5))
    press(s, "LEFTMOUSE", "PRESS", CORNERS[0])
    assert press(s, key, "PRESS", CORNERS[0]) == "CANCELLED"
    assert applied[0] == (1.0, 0.0, 0.0) and applied[-1] == pytest.approx((0.2, 0.3, 0.5))
    # Cancelling without a change applies nothing.
    quiet = []
    assert press(triangle.PickSession(CORNERS, (1, 1, 1), quiet.append), "ESC", "PRESS", (0, 0)) == "CANCELLED"
    assert quiet == []


def test_session_enter_confirms_and_bad_start_is_refused():
    applied = []
    s = triangle.PickSession(CORNERS, (1, 0, 0), applied.append)
    assert press(s, "RET", "PRESS", (0, 0)) == "FINISHED" and applied == []
    with pytest.raises(ValueError, match="three weights"):
        triangle.PickSession(CORNERS, (0, 0, 0), applied.append)
    with pytest.raises(ValueError, match="one line"):
        triangle.PickSession(((0, 0), (1, 0), (2, 0)), (1, 1, 1), applied.append)
