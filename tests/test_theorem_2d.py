"""Paper Prop. 6.1: in the plane, the lex-min filling of the convex hull is Delaunay.

For points in general position, with triangles ordered by the §6.1 order
``(R_B asc, R_C desc)``, the lexicographically minimal 2-chain of the *full*
2-complex (every triangle on the points) whose boundary is the convex-hull
polygon is exactly the Delaunay triangulation.
"""

from itertools import combinations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay

from lexfilter.core._chains import lexicographic_minimal_filling
from lexfilter.geometry import triangle_order

N_SEEDS = 100


def min_incircle(points):
    """Smallest |incircle determinant| over all 4-point subsets (0 = cocircular)."""
    best = np.inf
    for q in combinations(range(len(points)), 4):
        p = points[list(q)]
        d = p[:3] - p[3]
        mat = np.column_stack([d, (d ** 2).sum(axis=1)])
        best = min(best, abs(np.linalg.det(mat)))
    return best


@pytest.mark.parametrize("seed", range(N_SEEDS))
def test_lex_min_filling_of_hull_is_delaunay(seed):
    rng = np.random.default_rng(seed)
    n = 5 + seed % 8  # 5..12 points
    points = rng.random((n, 2))
    if min_incircle(points) < 1e-10:
        pytest.skip("four (nearly) cocircular points: Delaunay is not unique")
    triangles = np.array(list(combinations(range(n), 3)), dtype=np.int64)
    order = triangle_order(points, triangles)
    hull = ConvexHull(points).simplices
    expected = {tuple(t) for t in np.sort(Delaunay(points).simplices, axis=1).tolist()}
    for method in ("fast", "reference"):
        got = lexicographic_minimal_filling(triangles, order, hull, method=method)
        assert {tuple(t) for t in triangles[got].tolist()} == expected


def test_square_with_diagonal_order(square_with_diagonal):
    # the unit square is degenerate (cocircular): all four triangles tie on
    # R_B and R_C, the vertex triple decides (012 < 013 < 023 < 123), so the
    # filling is {012, 023} (ranks 0, 2) rather than {013, 123} (ranks 1, 3):
    # the diagonal 0-2 of the fixture
    s = square_with_diagonal
    triangles = np.array(list(combinations(range(4), 3)), dtype=np.int64)
    order = triangle_order(s.points, triangles)
    assert order.tolist() == [0, 1, 2, 3]
    got = lexicographic_minimal_filling(triangles, order, s.boundary)
    assert triangles[got].tolist() == s.triangles.tolist()
