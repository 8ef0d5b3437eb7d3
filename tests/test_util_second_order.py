"""Counting negative eigenvalues: ``util.band_inertia`` (a symmetric band's ``L D L^T``, native
and numpy) against numpy's eigenvalues, and ``util.second_order`` on KKT matrices whose
inertia numpy counts densely: minima, saddles with one and with two negative curvatures
(which the determinant's sign cannot tell from a minimum), and a border row that removes
the band's negative curvature."""

import numpy as np
import pytest

from twr_opt.util import band_inertia
from twr_opt.util.band_inertia import negative_eigenvalues
from twr_opt.util.bordered_band import BorderedBand
from twr_opt.util.second_order import SecondOrderCheck


def band_storage(a: np.ndarray, width: int) -> np.ndarray:
    n = a.shape[0]
    band = np.zeros((width + 1, n))
    for d in range(width + 1):
        band[d, :n - d] = np.diag(a, -d)
    return band


def symmetric_band(n: int, width: int, negatives: int, rng) -> np.ndarray:
    """A symmetric band of ``width`` with a diagonally dominant core and ``negatives``
    diagonal entries made strongly negative (so many negative eigenvalues)."""
    a = np.zeros((n, n))
    for d in range(1, width + 1):
        off = rng.uniform(-1, 1, n - d)
        a += np.diag(off, d) + np.diag(off, -d)
    diagonal = 2.0 * width + rng.uniform(1, 2, n)
    diagonal[rng.choice(n, negatives, replace=False)] *= -1
    return a + np.diag(diagonal)


@pytest.mark.parametrize("native", [True, False])
@pytest.mark.parametrize("n,width,negatives", [(1, 0, 1), (30, 1, 0), (80, 3, 2), (200, 6, 17)])
def test_the_band_count_is_numpys(n, width, negatives, native, monkeypatch):
    if not native:
        monkeypatch.setattr(band_inertia, "native_function", lambda *args: None)
    rng = np.random.default_rng(n + width)
    a = symmetric_band(n, width, negatives, rng)
    assert negative_eigenvalues(band_storage(a, width)) == np.count_nonzero(np.linalg.eigvalsh(a) < 0)
    assert np.count_nonzero(np.linalg.eigvalsh(a) < 0) == negatives


@pytest.mark.parametrize("native", [True, False])
def test_a_zero_pivot_leaves_the_count_untold(native, monkeypatch):
    """[[0, 1], [1, 0]] has one negative eigenvalue, but its first pivot is zero; [[1, 1], [1, 0]]
    (the same count) has pivots 1 and -1; [[1, 1], [1, 1]] is singular."""
    if not native:
        monkeypatch.setattr(band_inertia, "native_function", lambda *args: None)
    assert negative_eigenvalues(np.array([[0.0, 0.0], [1.0, 0.0]])) is None
    assert negative_eigenvalues(np.array([[1.0, 0.0], [1.0, 0.0]])) == 1
    assert negative_eigenvalues(np.array([[1.0, 1.0], [1.0, 0.0]])) is None


def kkt(hessian: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    m = jacobian.shape[0]
    return np.block([[hessian, jacobian.T], [jacobian, np.zeros((m, m))]])


def checked(k: np.ndarray, n_vars: int) -> tuple[bool, BorderedBand]:
    rows, cols = np.nonzero(k.T)[::-1]
    matrix = BorderedBand(rows, cols, k.shape[0])
    matrix.solve(k[rows, cols], np.ones(k.shape[0]))
    return SecondOrderCheck(matrix, rows, cols, n_vars).check(k[rows, cols]), matrix


def chain(n: int, rng, dense_row: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """A tridiagonal Hessian of ``n`` variables and the held rows ``x_k - x_{k+1} + x_{k+2} = 0``
    at every other k (a band), with ``sum x = 0`` too where ``dense_row`` (a border)."""
    hessian = np.diag(rng.uniform(1, 2, n)) + 0.1 * (np.eye(n, k=1) + np.eye(n, k=-1))
    rows = []
    for k in range(0, n - 2, 3):
        row = np.zeros(n)
        row[k:k + 3] = (1.0, -1.0, 1.0)
        rows.append(row)
    if dense_row:
        rows.append(np.ones(n))
    return hessian, np.array(rows)


def test_a_minimum_and_saddles_of_one_and_of_two_negative_curvatures():
    rng = np.random.default_rng(3)
    hessian, jacobian = chain(60, rng)
    null = np.linalg.svd(jacobian)[2][jacobian.shape[0]:]  # a basis of the null space, by rows
    k = kkt(hessian, jacobian)
    ok, matrix = checked(k, 60)
    assert ok and matrix.banded
    for curvatures in (1, 2):
        # Negative curvature along null-space directions: a band still (they are local).
        bent = hessian.copy()
        for z in range(curvatures):
            e = np.zeros(60)
            e[10 + 20 * z:13 + 20 * z] = (1.0, 1.0, 0.0)  # x_k = x_{k+1} = 1, x_{k+2} = 0: held rows hold
            e -= jacobian.T @ np.linalg.lstsq(jacobian.T, e, rcond=None)[0]
            bent -= 6.0 * np.outer(e, e) * (np.abs(np.outer(e, e)) > 1e-12)
        bent = (bent + bent.T) / 2
        negatives = np.count_nonzero(np.linalg.eigvalsh(null @ bent @ null.T) < 0)
        assert negatives == curvatures
        ok, matrix = checked(kkt(bent, jacobian), 60)
        assert not ok
        sign = matrix.solve(kkt(bent, jacobian)[np.nonzero(kkt(bent, jacobian).T)[::-1]], np.ones(80))[1]
        # The determinant's sign tells one negative curvature, not two.
        assert (sign == (-1.0) ** jacobian.shape[0]) == (curvatures == 2)


def test_a_border_row_that_removes_the_bands_negative_curvature_is_counted():
    """With ``sum x = 0`` held (a dense row: the border), a Hessian negative along ``x_0``
    alone (which the band's rows allow, the sum not) but positive on the sum's null space
    is a minimum's: the band has one negative curvature, its border's Schur complement
    makes up for it. A deeper dent is a saddle."""
    n = 40
    jacobian = [np.r_[np.zeros(k), (1.0, -1.0, 1.0), np.zeros(n - k - 3)] for k in range(1, n - 2, 3)]
    jacobian = np.array([*jacobian, np.ones(n)])
    band_null = np.linalg.svd(jacobian[:-1])[2][jacobian.shape[0] - 1:]
    null = np.linalg.svd(jacobian)[2][jacobian.shape[0]:]
    for dent, minimum in ((0.02, True), (3.0, False)):
        hessian = np.eye(n) + 0.1 * (np.eye(n, k=1) + np.eye(n, k=-1))
        hessian[0, 0] = -dent
        assert np.count_nonzero(np.linalg.eigvalsh(band_null @ hessian @ band_null.T) < 0) == 1
        assert (np.count_nonzero(np.linalg.eigvalsh(null @ hessian @ null.T) < 0) == 0) == minimum
        ok, matrix = checked(kkt(hessian, jacobian), n)
        assert matrix.banded and matrix.border >= 1
        assert ok == minimum


def test_a_matrix_that_is_no_band_is_counted_densely():
    rng = np.random.default_rng(7)
    hessian = rng.standard_normal((12, 12))
    hessian = hessian @ hessian.T + np.eye(12)
    jacobian = rng.standard_normal((4, 12))
    ok, matrix = checked(kkt(hessian, jacobian), 12)
    assert ok and not matrix.banded
    ok, _ = checked(kkt(hessian - 30.0 * np.eye(12), jacobian), 12)
    assert not ok
