"""Solves with the small symmetric positive definite matrices of a control tick (M, Lambda^-1).

The controller and the wrench observer solve with 7x7 and 6x6 matrices several times per arm
and tick. ``numpy.linalg.solve`` costs about 20 us per call on a 7x7 matrix (checks and
error-state handling around LAPACK), SciPy's ``dposv`` about 3 us, ten times the arithmetic.
Here the solves are numba-compiled loops (a Cholesky factorisation, ``dposv``'s algorithm),
called from the compiled kernels of :mod:`core.control.kernels` without leaving machine code.

A matrix that is not positive definite (a singular Jacobian's ``J J^T`` under rounding) falls
back to Gaussian elimination with partial pivoting, the algorithm of LAPACK's ``dgesv`` behind
``numpy.linalg.solve``, which is what the code used before; a singular one makes the solve
report failure (the Python wrappers raise :class:`numpy.linalg.LinAlgError`, as numpy does).
"""

from __future__ import annotations

import math

import numpy as np

from core.control.jit import IN2, OUT2, helper, kernel


@kernel(IN2, OUT2)
def cholesky_factor(A: np.ndarray, L: np.ndarray) -> bool:
    """Write the lower Cholesky factor of ``A`` (n, n) into ``L`` (n, n); False if not SPD.

    Only ``A``'s upper triangle is read, as ``dposv`` (SciPy's default ``lower=0``) does, so a
    matrix symmetric up to rounding (``J M^-1 J^T``) factors as it did through LAPACK. ``L``'s
    strict upper triangle is left untouched; the solves never read it.
    """
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:  # also catches NaN
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[j, i]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return True


@kernel(IN2, IN2, OUT2)
def cholesky_solve(L: np.ndarray, B: np.ndarray, X: np.ndarray) -> None:
    """Write ``(L L^T)^-1 B`` into ``X`` (n, m) by forward and back substitution.

    Row by row over all ``m`` columns at once (the inner loops run along ``X``'s rows, which
    the compiler vectorises), with the reciprocals of ``L``'s diagonal, as OpenBLAS's ``trsm``.
    """
    n = L.shape[0]
    m = B.shape[1]
    inv = np.empty(n)
    for i in range(n):
        inv[i] = 1.0 / L[i, i]
        for c in range(m):
            X[i, c] = B[i, c]
        for k in range(i):
            lik = L[i, k]
            for c in range(m):
                X[i, c] -= lik * X[k, c]
        for c in range(m):
            X[i, c] *= inv[i]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            lki = L[k, i]
            for c in range(m):
                X[i, c] -= lki * X[k, c]
        for c in range(m):
            X[i, c] *= inv[i]


@helper
def _pivot(U: np.ndarray, X: np.ndarray, j: int) -> bool:
    """Swap into row ``j`` of ``U`` and ``X`` the row of column ``j``'s first largest magnitude.

    False when that magnitude is 0 (``U`` is singular) or NaN.
    """
    p = j
    big = abs(U[j, j])
    for i in range(j + 1, U.shape[0]):
        if abs(U[i, j]) > big:
            p = i
            big = abs(U[i, j])
    if big == 0.0 or math.isnan(big):
        return False
    if p != j:
        for k in range(U.shape[1]):
            U[j, k], U[p, k] = U[p, k], U[j, k]
        for c in range(X.shape[1]):
            X[j, c], X[p, c] = X[p, c], X[j, c]
    return True


@kernel(IN2, IN2, OUT2)
def lu_solve(A: np.ndarray, B: np.ndarray, X: np.ndarray) -> bool:
    """Write ``A^-1 B`` into ``X`` (n, m) by LU with partial pivoting; False if ``A`` is singular.

    The fallback for a matrix that is not positive definite: ``dgesv``'s algorithm (pivot on
    the first largest magnitude of the column), so it agrees with ``numpy.linalg.solve`` to
    rounding.
    """
    n = A.shape[0]
    U = A.copy()
    X[:, :] = B
    for j in range(n):
        if not _pivot(U, X, j):
            return False
        for i in range(j + 1, n):
            f = U[i, j] / U[j, j]
            for k in range(j + 1, n):
                U[i, k] -= f * U[j, k]
            for c in range(X.shape[1]):
                X[i, c] -= f * X[j, c]
    for c in range(X.shape[1]):
        for i in range(n - 1, -1, -1):
            s = X[i, c]
            for k in range(i + 1, n):
                s -= U[i, k] * X[k, c]
            X[i, c] = s / U[i, i]
    return True


@kernel(IN2, IN2, OUT2)
def solve_into(A: np.ndarray, B: np.ndarray, X: np.ndarray) -> bool:
    """Write ``A^-1 B`` into ``X`` (n, m): Cholesky, or LU when ``A`` is not SPD.

    Returns False only when ``A`` is singular (``X`` is then undefined).
    """
    n = A.shape[0]
    L = np.empty((n, n))
    if cholesky_factor(A, L):
        cholesky_solve(L, B, X)
        return True
    return lu_solve(A, B, X)


def spd_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A^-1 B`` for a symmetric positive definite ``A`` (n, n) and ``B`` (n,) or (n, k).

    Raises:
        numpy.linalg.LinAlgError: ``A`` is singular.
    """
    A = np.ascontiguousarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    B2 = np.ascontiguousarray(B.reshape(B.shape[0], -1))
    X = np.empty_like(B2)
    if not solve_into(A, B2, X):
        raise np.linalg.LinAlgError("Singular matrix")
    return X.reshape(B.shape)


def spd_inverse(A: np.ndarray) -> np.ndarray:
    """``A^-1`` (n, n) of a symmetric positive definite ``A`` (n, n)."""
    return spd_solve(A, np.eye(np.shape(A)[0]))
