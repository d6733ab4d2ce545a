"""Solves with the small symmetric positive definite matrices of a control tick (M, Lambda^-1).

``numpy.linalg.inv`` and ``solve`` wrap LAPACK in checks and error-state handling that cost
about 20 us per call on a 7x7 matrix, ten times the arithmetic; the controller and the wrench
observer make several such calls per arm and tick. LAPACK's Cholesky solver ``dposv`` through
SciPy's thin wrapper takes about 3 us. A matrix that is not positive definite (a singular
Jacobian's ``J J^T``) falls back to numpy's LU solve, which is what the code did before.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack


def spd_solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A^-1 B`` for a symmetric positive definite ``A`` (n, n) and ``B`` (n,) or (n, k)."""
    _, x, info = lapack.dposv(A, B)
    if info != 0:
        return np.linalg.solve(A, B)
    return x


_EYES = {n: np.eye(n) for n in range(1, 10)}  # dposv copies its B: never written
for _eye in _EYES.values():
    _eye.setflags(write=False)


def spd_inverse(A: np.ndarray) -> np.ndarray:
    """``A^-1`` (n, n) of a symmetric positive definite ``A`` (n, n)."""
    n = A.shape[0]
    return spd_solve(A, _EYES[n] if n in _EYES else np.eye(n))
