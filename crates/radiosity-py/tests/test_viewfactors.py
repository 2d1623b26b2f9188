"""View factors from arrays against closed forms."""

import numpy as np
import scipy.sparse

import radiosity as rad

# Unit square in z = 0 facing +z, and its partners.
FLOOR = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]


def test_parallel_unit_squares_one_apart():
    """Two directly opposed unit squares one unit apart: F = 0.1998248957 (the closed
    form for parallel equal rectangles), within 1e-8, both ways."""
    v = np.array(FLOOR + [[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 1]], dtype=float)
    f = np.array([[0, 1, 2, 3], [4, 5, 6, 7]])
    F = rad.view_factors(v, f)
    assert isinstance(F, scipy.sparse.csr_array) and F.shape == (2, 2)
    assert abs(F[0, 1] - 0.1998248957) < 1e-8
    assert abs(F[1, 0] - 0.1998248957) < 1e-8
    assert F[0, 0] == 0


def test_perpendicular_unit_squares_sharing_an_edge():
    """Two unit squares at right angles sharing an edge: F = 0.2000437761 within 1e-8;
    with errors=True the error estimates come in the same pattern."""
    v = np.array(FLOOR + [[0, 0, 1], [0, 1, 1]], dtype=float)
    f = np.array([[0, 1, 2, 3], [0, 3, 5, 4]])
    F, E = rad.view_factors(v, f, errors=True)
    assert abs(F[0, 1] - 0.2000437761) < 1e-8
    assert abs(F[1, 0] - 0.2000437761) < 1e-8
    assert E.shape == F.shape and 0 <= E[0, 1] < 1e-8


def test_closed_cube_rows_sum_to_one():
    """Inside a closed unit cube (faces wound to face inwards) every row sums to 1
    within 1e-9, and reciprocity holds (equal areas: F symmetric)."""
    v = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float)
    # Vertex index = x + 2y + 4z; each face counter-clockwise seen from inside.
    f = np.array([
        [0, 1, 3, 2],  # z = 0, normal +z
        [4, 6, 7, 5],  # z = 1, normal -z
        [0, 4, 5, 1],  # y = 0, normal +y
        [2, 3, 7, 6],  # y = 1, normal -y
        [0, 2, 6, 4],  # x = 0, normal +x
        [1, 5, 7, 3],  # x = 1, normal -x
    ])
    # A face wound outwards would make the test wrong, not the engine: check them.
    for face in f:
        p = v[face]
        n = np.cross(p[1] - p[0], p[2] - p[0])
        assert np.dot(v.mean(axis=0) - p.mean(axis=0), n) > 0
    F = rad.view_factors(v, f).toarray()
    assert np.all(np.abs(F.sum(axis=1) - 1) < 1e-9)
    assert np.allclose(F, F.T, atol=1e-12)
    assert np.all(np.diag(F) == 0)
