"""``BorderedBand`` against numpy's dense solve and determinant: bands with and without a
border, in a scrambled order, with a row coupled only to the border, and no band at all."""

import numpy as np
import pytest

from twr_opt.util.bordered_band import BorderedBand


def banded_with_border(n: int, width: int, border: int, rng, symmetric: bool = True) -> np.ndarray:
    """A random band of ``width`` with ``border`` dense rows and columns, rows scrambled."""
    a = np.zeros((n, n))
    for k in range(-width, width + 1):
        a += np.diag(rng.standard_normal(n - abs(k)), k)
    a[:, :border] = rng.standard_normal((n, border))
    a[:border, :] = rng.standard_normal((border, n))
    if symmetric:
        a = a + a.T
    order = rng.permutation(n)
    return a[np.ix_(order, order)]


def as_nonzeros(a: np.ndarray):
    rows, cols = np.nonzero(a.T)[::-1]  # column by column, as CasADi gives them
    return rows, cols, a[rows, cols]


@pytest.mark.parametrize("n,width,border", [(40, 2, 0), (60, 3, 1), (120, 4, 3), (200, 6, 2)])
def test_it_solves_as_numpy_does_and_gives_the_determinants_sign(n, width, border):
    rng = np.random.default_rng(n)
    for _ in range(5):
        a = banded_with_border(n, width, border, rng)
        rows, cols, data = as_nonzeros(a)
        matrix = BorderedBand(rows, cols, n)
        assert matrix.banded and matrix.border <= max(border, 1) + 1
        assert matrix.lower <= 2 * width + 2 * border + 4
        b = rng.standard_normal(n)
        x, sign = matrix.solve(data, b)
        np.testing.assert_allclose(a @ x, b, atol=1e-9 * np.abs(a).max() * np.abs(x).max())
        assert sign == np.linalg.slogdet(a)[0]
        # Sylvester: the sign is (-1) to the number of negative eigenvalues.
        assert sign == (-1.0) ** np.count_nonzero(np.linalg.eigvalsh(a) < 0)


def test_a_row_coupled_only_to_the_border_goes_into_it():
    """As a wait's duration in the KKT matrix: its row and column hold only the duration's
    multiplier (and a zero diagonal), so the band alone would be singular."""
    rng = np.random.default_rng(1)
    n = 50
    a = banded_with_border(n, 2, 0, rng)
    a[0, :] = a[:, 0] = 0.0  # index 0: the wait, coupled to index 1, the border
    a[1, :] = a[:, 1] = rng.standard_normal(n)
    a[0, 0] = 0.0
    a[1, 0] = a[0, 1] = 1.0
    rows, cols, data = as_nonzeros(a)
    matrix = BorderedBand(rows, cols, n)
    assert matrix.banded and matrix.border >= 2
    b = rng.standard_normal(n)
    x, sign = matrix.solve(data, b)
    np.testing.assert_allclose(a @ x, b, atol=1e-9 * np.abs(x).max())
    assert sign == np.linalg.slogdet(a)[0]


def test_a_matrix_without_a_band_goes_to_superlu():
    rng = np.random.default_rng(2)
    n = 30
    a = rng.standard_normal((n, n)) * (rng.random((n, n)) < 0.5) + 5 * np.eye(n)
    rows, cols, data = as_nonzeros(a)
    matrix = BorderedBand(rows, cols, n)
    assert not matrix.banded
    b = rng.standard_normal(n)
    x, sign = matrix.solve(data, b)
    np.testing.assert_allclose(a @ x, b, atol=1e-10)
    assert sign == np.linalg.slogdet(a)[0]


def test_a_singular_matrix_is_refused():
    """A row whose values are all zero at this evaluation (its structure kept): no solution."""
    rng = np.random.default_rng(3)
    a = banded_with_border(40, 2, 1, rng)
    rows, cols, data = as_nonzeros(a)
    matrix = BorderedBand(rows, cols, 40)
    with pytest.raises(np.linalg.LinAlgError):
        matrix.solve(np.where(rows == 5, 0.0, data), np.ones(40))


def test_a_part_of_a_matrix_takes_its_border_from_the_whole():
    """As an active set's KKT matrix keeps some rows of the whole: the whole's border rows
    among them, no search of its own, the same solution and sign as numpy's."""
    rng = np.random.default_rng(4)
    n = 150
    a = banded_with_border(n, 3, 2, rng)
    whole = BorderedBand(*as_nonzeros(a)[:2], n)
    keep = np.sort(rng.choice(n, 110, replace=False))
    part = a[np.ix_(keep, keep)]
    rows, cols, data = as_nonzeros(part)
    matrix = BorderedBand(rows, cols, keep.size, border=whole.in_border[keep])
    assert matrix.banded and matrix.border >= np.count_nonzero(whole.in_border[keep])
    b = rng.standard_normal(keep.size)
    x, sign = matrix.solve(data, b)
    np.testing.assert_allclose(part @ x, b, atol=1e-9 * np.abs(part).max() * np.abs(x).max())
    assert sign == np.linalg.slogdet(part)[0]
