"""Fuzzing session documents: load (and plan what loaded) or refuse, faithfully and in budget.

Each example takes a valid ``clipwright.session/2`` document and makes it hostile
(:mod:`fuzz_documents`: one value replaced by a value of another kind, ``"false"``,
``"0.005"``, ``1e9``, a 3-D point list, ...; a key removed or an unknown key added; or JSON
nested up to 120k deep). The loader must then

- return a session or raise a ClipwrightError, within its work budget;
- be faithful: a replaced value it accepted comes back out of the session as given (so
  ``"converged": "false"`` read as true, or 3-D points reshaped into 2-D ones, fail), and an
  unknown key is refused, not dropped;
- hand the planner only what it can plan within budget (``passes`` 1e9 or ``step`` 1e-9 fail).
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
from workbench.session_store import Session, load_session_file

SHAPE = np.column_stack([np.linspace(0.05, 0.45, 12), 0.2 + 0.04 * np.sin(np.linspace(0, 5, 12))])
BASE = Session(shape=SHAPE, layout=plan_fixtures(SHAPE, PlanParams())).to_dict()
#: Work budgets in function calls (a valid load makes ~3e4, a plan of SHAPE ~2e5).
LOAD_CALLS, PLAN_CALLS = 500_000, 3_000_000
FOLDER = Path(tempfile.mkdtemp(prefix="fuzz_sessions_"))


@fuzz_settings()
@given(mutations(BASE))
def test_a_hostile_session_is_loaded_faithfully_or_refused_within_budget(mutation):
    file = FOLDER / "fuzz.json"
    file.write_text(mutation.text)
    loaded = run_within(lambda: load_session_file(file), LOAD_CALLS)
    if isinstance(loaded, ClipwrightError):
        assert "\n" not in str(loaded)
        return
    check_faithful(BASE, mutation, loaded.to_dict(), skip=("recording",))
    planned = run_within(lambda: plan_fixtures(loaded.shape, loaded.params), PLAN_CALLS, 20.0)
    assert isinstance(planned, (ClipwrightError, Layout))
