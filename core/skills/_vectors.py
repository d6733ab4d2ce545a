"""Conversion of vector arguments to validated, read-only float arrays."""

from __future__ import annotations

import numpy as np

from core.errors import ParameterError

_UNIT_EPS = 1e-9


def vec3(name: str, value: object) -> np.ndarray:
    """Return ``value`` as a read-only finite float array of shape (3,)."""
    if (
        isinstance(value, np.ndarray)
        and value.shape == (3,)
        and value.dtype == np.float64
        and not value.flags.writeable
        and value.base is None
    ):
        out = value  # a read-only array owning its data cannot change: no copy per tick
    else:
        try:
            out = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"{name} must be a 3-vector of numbers, got {value!r}") from None
        if out.ndim != 1:
            out = out.reshape(-1).copy()  # a copy owns its data, unlike a reshaped view
        if out.shape != (3,):
            raise ParameterError(f"{name} must be a 3-vector, got {out.size} values")
        out.setflags(write=False)
    if not np.isfinite(out).all():
        raise ParameterError(f"{name} must be finite, got {out.tolist()}")
    return out


def unit3(name: str, value: object) -> np.ndarray:
    """Return ``value`` normalised to unit length; a (near) zero vector is an error."""
    out = np.array(vec3(name, value))
    norm = float(np.linalg.norm(out))
    if norm < _UNIT_EPS:
        raise ParameterError(f"{name} must be a non-zero direction, got {out.tolist()}")
    out /= norm
    out.setflags(write=False)
    return out


def points3(name: str, value: object) -> np.ndarray:
    """Return ``value`` as a read-only finite float array of shape (N, 3), N >= 1."""
    try:
        out = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an (N, 3) array of numbers") from None
    if out.ndim != 2 or out.shape[1] != 3 or out.shape[0] < 1:
        raise ParameterError(f"{name} must have shape (N, 3) with N >= 1, got {out.shape}")
    if not np.isfinite(out).all():
        raise ParameterError(f"{name} must be finite")
    out.setflags(write=False)
    return out
