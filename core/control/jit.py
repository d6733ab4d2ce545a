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

import numpy as np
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


def entry_point(dispatcher: Callable) -> Callable:
    """The machine code of a one-signature kernel, called without numba's type dispatch.

    The dispatcher types each argument and picks the overload on every call, a cost per
    argument that grows several times with the caches cold after ``mj_step``. The entry point
    converts the arguments as the signature says without checking them, so it is only for
    arguments whose types are fixed and checked once (:func:`check_arguments`): arrays the
    caller made itself or views it holds.
    """
    (signature,) = dispatcher.signatures
    return dispatcher.overloads[signature].entry_point


def check_arguments(dispatcher: Callable, *args: object) -> None:
    """Raise TypeError unless each array in ``args`` fits the kernel's signature.

    What :func:`entry_point` relies on: the dtype and dimensions of each array, its layout
    when the signature asks for contiguous ('C') arrays, and writability for outputs. Leading
    arguments only (``args`` may be a prefix); non-array arguments are not checked.
    """
    (signature,) = dispatcher.signatures
    for k, (arg, expected) in enumerate(zip(args, signature, strict=False)):
        if not isinstance(expected, types.Array):
            continue
        ok = (
            isinstance(arg, np.ndarray) and arg.dtype == np.dtype(str(expected.dtype))
            and arg.ndim == expected.ndim
            and (expected.layout != "C" or arg.flags.c_contiguous)
            and (expected.mutable is False or arg.flags.writeable)
        )
        if not ok:
            raise TypeError(f"argument {k} of {dispatcher.__name__} does not fit {expected}")
