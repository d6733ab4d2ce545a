"""Argument validation shared by constructors and command-line front ends."""

from __future__ import annotations

import math

import numpy as np

from core.errors import ParameterError


def positive(name: str, value: float) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise ParameterError."""
    value = _finite(name, value)
    if value <= 0.0:
        raise ParameterError(f"{name} must be > 0, got {value:g}")
    return value


def non_negative(name: str, value: float) -> float:
    """Return ``value`` as float if it is finite and >= 0, else raise ParameterError."""
    value = _finite(name, value)
    if value < 0.0:
        raise ParameterError(f"{name} must be >= 0, got {value:g}")
    return value


def at_least(name: str, value: int, minimum: int) -> int:
    """Return ``value`` if it is an integer >= ``minimum``, else raise ParameterError."""
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ParameterError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ParameterError(f"{name} must be an integer >= {minimum}, got {value}")
    return value


def in_range(name: str, value: float, low: float, high: float) -> float:
    """Return ``value`` if it is finite and in the closed interval [low, high]."""
    value = _finite(name, value)
    if not low <= value <= high:
        raise ParameterError(f"{name} must be in [{low:g}, {high:g}], got {value:g}")
    return value


def frozen_array(
    value: object,
    dtype: object = float,
    *,
    name: str = "array",
    shape: tuple[int, ...] | None = None,
    require_finite: bool = False,
) -> np.ndarray:
    """A read-only copy of ``value`` for immutable result types.

    Args:
        value: Anything :func:`numpy.array` accepts.
        dtype: Element type of the copy.
        name: What the value is, for error messages.
        shape: If given, the exact shape required.
        require_finite: Reject NaN and infinity (numeric dtypes only).

    Raises:
        ParameterError: The shape is wrong or a value is not finite.
    """
    out = np.array(value, dtype=dtype)
    if shape is not None and out.shape != shape:
        raise ParameterError(f"{name} must have shape {shape}, got {out.shape}")
    if require_finite and not _all_finite(out):
        raise ParameterError(f"{name} must be finite, got {out}")
    out.setflags(write=False)
    return out


def _all_finite(a: np.ndarray) -> bool:
    """Whether every entry of ``a`` is finite.

    A small float array (a pose, a twist: commands are made at the control rate) is tested on
    its Python floats, several times cheaper there than two numpy calls; others by numpy.
    """
    if a.dtype.kind == "f" and a.size <= 64:
        return all(map(math.isfinite, a.ravel().tolist()))
    return bool(np.all(np.isfinite(a)))


def finite(name: str, value: object) -> float:
    """Return ``value`` as a finite float, else raise ParameterError."""
    return _finite(name, value)


def _finite(name: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite, got {value}")
    return value
