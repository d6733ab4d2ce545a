"""Suite-wide pytest setup: the hypothesis profile of the long fuzz run.

``pytest tests/test_fuzz_*.py --hypothesis-profile=fuzz`` runs thousands of fresh random
examples per fuzz test instead of the few dozen derandomized ones of ``make test`` (see
``tests/fuzz_support.py``). Registering a profile changes nothing unless it is chosen.
"""

from __future__ import annotations

from hypothesis import HealthCheck, settings

settings.register_profile(
    "fuzz",
    max_examples=3000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
