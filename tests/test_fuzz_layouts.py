"""Fuzzing layout documents (``clipwright.layout/1``): load faithfully or refuse, in budget.

The same hostile variants as the session fuzz (:mod:`fuzz_documents`) of a planned layout's
JSON go through :meth:`Layout.load`, the reader of ``clipwright plan --out`` files. It must
return a layout or raise a ClipwrightError, within its work budget; and the layout it returns
must give back every replaced value as it was given (at ca00614 ``Layout.from_dict`` read
``"converged": "false"`` as true; the typed :mod:`core.planning.layout_schema` refuses it).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from fuzz_documents import check_faithful, mutations
from fuzz_support import fuzz_settings, run_within
from hypothesis import given

from core.errors import ClipwrightError
from core.planning.layout import Layout
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures

SHAPE = np.column_stack([np.linspace(0.05, 0.45, 12), 0.2 + 0.04 * np.sin(np.linspace(0, 5, 12))])
BASE = plan_fixtures(SHAPE, PlanParams()).to_dict()
#: Work budget in function calls (a valid load makes ~1e4).
LOAD_CALLS = 300_000
FOLDER = Path(tempfile.mkdtemp(prefix="fuzz_layouts_"))


def _load(mutation) -> Layout | ClipwrightError:
    file = FOLDER / "layout.json"
    file.write_text(mutation.text)
    loaded = run_within(lambda: Layout.load(file), LOAD_CALLS)
    assert isinstance(loaded, (Layout, ClipwrightError))
    assert not isinstance(loaded, ClipwrightError) or "\n" not in str(loaded)
    return loaded


@fuzz_settings()
@given(mutations(BASE))
def test_a_hostile_layout_loads_or_is_refused_within_budget(mutation):
    _load(mutation)


@fuzz_settings()
@given(mutations(BASE))
def test_a_layout_that_loads_is_what_was_given(mutation):
    loaded = _load(mutation)
    if not isinstance(loaded, ClipwrightError):
        check_faithful(BASE, mutation, loaded.to_dict())
