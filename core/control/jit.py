"""How the per-tick kernels are compiled: numba options and the array types of their signatures.

:func:`kernel` compiles a function eagerly for one signature of float64 arrays of any layout
('A'): read-only for inputs, writable for outputs. A single signature matters because numba
otherwise compiles a specialisation per combination of layout and writability it sees, and a
tick's arrays change writability (a snapshot freezes the target pose in place): each new
combination cost a ~50 ms compile (or cache load) in the middle of a run. Any float64 array
converts to these types at the call. ``cache=True`` keeps the machine code in ``__pycache__``,
so only the first process compiles; later ones load it at import (docs/performance.md,
section 13). ``error_model="numpy"`` gives numpy's float semantics (a division by zero is inf,
not an exception) without the checks.
"""

from __future__ import annotations

from collections.abc import Callable

from numba import njit, types

#: Inputs: read-only float64 arrays of any layout.
IN1 = types.Array(types.float64, 1, "A", readonly=True)
IN2 = types.Array(types.float64, 2, "A", readonly=True)
#: Outputs: writable float64 arrays of any layout.
OUT1 = types.Array(types.float64, 1, "A")
OUT2 = types.Array(types.float64, 2, "A")
F64 = types.float64
BOOL = types.boolean

_OPTIONS = {"cache": True, "error_model": "numpy"}


def kernel(*arg_types: types.Type) -> Callable:
    """Decorator: compile now for ``arg_types`` (the return type is inferred)."""
    return njit(arg_types, **_OPTIONS)


def helper(func: Callable) -> Callable:
    """Decorator: a kernel's helper, compiled for the types its caller passes."""
    return njit(**_OPTIONS)(func)
