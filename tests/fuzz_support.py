"""Shared pieces of the fuzz tests: a work budget, hostile values, and the settings profiles.

A loader given hostile input must return a value or raise a :class:`ClipwrightError`, and do
so within a budget. The budget counts work, not only wall time: every Python and C function
call made while the loader runs is counted (:mod:`cProfile`, a deterministic count that fails
the same way on a fast and a slow machine); a wall-time alarm stops a runaway meanwhile.

``make test`` runs each fuzz test with a few dozen derandomized examples (a few seconds);
``pytest tests/test_fuzz_*.py --hypothesis-profile=fuzz`` runs thousands with fresh random
seeds (the ``fuzz`` profile is registered in ``tests/conftest.py``).
"""

from __future__ import annotations

import cProfile
import math
import signal
import time
from collections.abc import Callable

from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st

from core.errors import ClipwrightError

#: Examples per fuzz test in the default run (the ``fuzz`` profile sets its own).
CI_EXAMPLES = 40
#: The long profile's name.
LONG_PROFILE = "fuzz"


class WorkExceeded(BaseException):  # noqa: N818 (not an error of the code under test)
    """Raised into the code under test when its time is up (a BaseException: never caught)."""


def fuzz_settings(examples: int = CI_EXAMPLES) -> settings:
    """Settings of a fuzz test: derandomized and small by default, the long profile if chosen."""
    if settings.get_current_profile_name() == LONG_PROFILE:
        return settings(settings.get_profile(LONG_PROFILE))
    return settings(
        max_examples=examples,
        derandomize=True,
        deadline=None,
        database=None,
        phases=[Phase.explicit, Phase.generate],  # no shrinking: a failure shows what was made
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def run_within(fn: Callable[[], object], calls: int, seconds: float = 5.0) -> object:
    """``fn()``'s value, or the ClipwrightError it raised, checked against the budget.

    Work is counted by :mod:`cProfile` (every Python and C function call); a run still going
    after ``seconds`` is stopped by a SIGALRM (pytest-timeout's own alarm is put back after).

    Raises:
        AssertionError: ``fn`` raised something else, made more than ``calls`` function calls,
            or took more than ``seconds``.
    """
    profiler = cProfile.Profile()

    def stop(signum: int, frame: object) -> None:
        raise WorkExceeded

    start = time.perf_counter()
    previous = signal.signal(signal.SIGALRM, stop)
    outer_s, _ = signal.setitimer(signal.ITIMER_REAL, seconds)
    profiler.enable()
    try:
        result: object = fn()
    except WorkExceeded:
        raise AssertionError(f"still running after {seconds} s") from None
    except ClipwrightError as exc:
        result = exc
    except Exception as exc:
        raise AssertionError(f"not a ClipwrightError: {type(exc).__name__}: {exc}"[:400]) from exc
    finally:
        profiler.disable()
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer_s > 0:
            signal.setitimer(signal.ITIMER_REAL, max(outer_s - (time.perf_counter() - start), 1e-3))
    count = sum(entry.callcount for entry in profiler.getstats())
    assert count <= calls, f"{count} function calls of work (budget {calls})"
    return result


def numbers() -> st.SearchStrategy[float | int]:
    """Numbers a hostile document or file holds: ordinary, tiny, huge, integral floats, big ints."""
    return st.one_of(
        st.floats(-2.0, 2.0),
        st.sampled_from([0.0, -0.0, 1e-12, 1e-9, 3.0, 1e6, 1e9, 1e300, -1e300, math.pi]),
        st.integers(-10, 10),
        st.sampled_from([10**7, 10**9, 2**63, 10**30]),
        st.floats(allow_nan=False, allow_infinity=False),
    )


def hostile_values() -> st.SearchStrategy[object]:
    """JSON values of the wrong kind for almost any field."""
    scalars = st.one_of(
        numbers(), st.booleans(), st.none(),
        st.sampled_from(["false", "true", "0.005", "3", "", "NaN", "../x.npz", "x" * 300]),
    )
    return st.one_of(
        scalars,
        st.lists(scalars, max_size=4),
        st.lists(st.lists(numbers(), min_size=1, max_size=4), max_size=5),
        st.dictionaries(st.sampled_from(["a", "points", "x", "schema"]), scalars, max_size=3),
    )


def confused_with(original: object) -> st.SearchStrategy[object]:
    """Values of a neighbouring kind to ``original``: the type confusions loaders miss.

    A bool gets its name as a string or a number, a number its text, an integral float, a huge
    or tiny value, a point list extra or missing coordinates, a string a number or null.
    """
    if isinstance(original, bool):
        return st.sampled_from(["false", "true", 0, 1, None, "no"])
    if isinstance(original, (int, float)):
        return st.one_of(
            st.builds(str, st.just(original)),
            st.sampled_from([float(original), 10**9, 10**7, -1, 0, 1e-9, 1e300, -1e300, True]),
        )
    if isinstance(original, list) and original and isinstance(original[0], list):
        width = len(original[0])
        return st.lists(
            st.lists(numbers(), min_size=width + 1, max_size=width + 1) | st.lists(
                numbers(), max_size=max(width - 1, 0)),
            min_size=1, max_size=6,
        )
    if isinstance(original, list):
        return st.one_of(st.lists(numbers() | st.text(max_size=3), max_size=6), st.just(None))
    if isinstance(original, str):
        return st.sampled_from([0, None, 1.5, "", "x" * 1000, "../../etc/passwd"])
    return hostile_values()


def deep_json() -> st.SearchStrategy[str]:
    """A JSON text nested very deep (lists or objects)."""
    return st.builds(
        lambda depth, obj: ('{"a":' * depth + "1" + "}" * depth) if obj
        else ("[" * depth + "]" * depth),
        st.integers(1_000, 120_000),
        st.booleans(),
    )
